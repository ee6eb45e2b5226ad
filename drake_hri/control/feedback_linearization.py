"""Exact feedback linearisation and decoupling control of a fully actuated multirotor (thesis sec 5.3.1).

With the model (5.14)-(5.16) written as ``[pddot; wdot] = f + J_R Jbar u`` (5.17), the input
``u = Jbar^-1 J_R^-1 (-f + v)`` (5.18) gives ``[pddot; wdot] = v`` (5.19). This system outputs the body
wrench ``Jbar u = [m R^T (v_p + g e3); I v_R + w x I w]`` and leaves the inversion of Jbar and the rotor
limits to :class:`drake_hri.control.allocation.RotorAllocation` (same u whenever no rotor saturates).

* Position (5.20): ``v_p = pddot_d - K_p1 (pdot - pdot_d) - K_p2 e_p - K_p3 int e_p``, ``e_p = p - p_d``.
* Attitude on SO(3): ``e_R = 1/2 vee(R_d^T R - R^T R_d)`` (5.21), ``e_w = w - R^T R_d w_d`` (5.22),
  ``v_R = d/dt(R^T R_d w_d) - K_R1 e_w - K_R2 e_R - K_R3 int e_R`` (5.23) with the exact feedforward
  ``d/dt(R^T R_d w_d) = R^T R_d wdot_d - w x (R^T R_d w_d)``; (5.23) prints ``wdot_d``, the value of this
  term at R = R_d (see docs/deviations.md).

With zero disturbance each error obeys ``e''' + K1 e'' + K2 e' + K3 e = 0`` (position exactly, attitude to
first order), Hurwitz iff ``K1, K3 > 0`` and ``K1 K2 > K3`` (checked per axis).
"""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import LeafSystem

from drake_hri.design import check_invertible
from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.trajectories import (ATTITUDE_REFERENCE_SIZE, PDDOT_D, PDOT_D, POSITION_REFERENCE_SIZE, P_D,
                                    RPY_D, W_D, WDOT_D)

#: Layout of the ``tracking_error`` output.
E_P = slice(0, 3)
E_R = slice(3, 6)
E_PDOT = slice(6, 9)
E_W = slice(9, 12)
TRACKING_ERROR_SIZE = 12


def _cross(a, b):
    """a x b for 3-vectors (np.cross costs ~20 us per call, too much at 1 kHz in Python)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@dataclasses.dataclass
class FeedbackLinearizationGains:
    """Diagonal gains of (5.20) and (5.23), per axis (x, y, z).

    Args:
        k_p1, k_p2, k_p3: derivative [1/s], proportional [1/s^2], integral [1/s^3] position gains.
        k_r1, k_r2, k_r3: the same for the attitude errors e_w, e_R, int e_R.

    Presets: :meth:`thesis_sec_5_5` (10, 29, 30 on every axis; poles -6 and -2 +- 1j) and
    :meth:`thesis_table_5_2` (the prototype's gains).
    """

    k_p1: typing.List[float] = dataclasses.field(default_factory=lambda: [10.0, 10.0, 10.0])
    k_p2: typing.List[float] = dataclasses.field(default_factory=lambda: [29.0, 29.0, 29.0])
    k_p3: typing.List[float] = dataclasses.field(default_factory=lambda: [30.0, 30.0, 30.0])
    k_r1: typing.List[float] = dataclasses.field(default_factory=lambda: [10.0, 10.0, 10.0])
    k_r2: typing.List[float] = dataclasses.field(default_factory=lambda: [29.0, 29.0, 29.0])
    k_r3: typing.List[float] = dataclasses.field(default_factory=lambda: [30.0, 30.0, 30.0])

    def __post_init__(self):
        for name in ("k_p1", "k_p2", "k_p3", "k_r1", "k_r2", "k_r3"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or not np.all(v >= 0):
                raise ValueError(f"FeedbackLinearizationGains.{name} = {getattr(self, name)!r}: must be 3 "
                                 "finite numbers >= 0")
        for block in ("p", "r"):
            k1, k2, k3 = (np.asarray(getattr(self, f"k_{block}{i}"), float) for i in (1, 2, 3))
            for axis in range(3):
                if not (k1[axis] > 0 and k2[axis] > 0 and k1[axis] * k2[axis] > k3[axis]):
                    raise ValueError(
                        f"FeedbackLinearizationGains.k_{block}1..3 on axis {axis} = "
                        f"({k1[axis]}, {k2[axis]}, {k3[axis]}): s^3 + k1 s^2 + k2 s + k3 must be Hurwitz "
                        "(k1 > 0, k2 > 0, k3 >= 0, k1 k2 > k3)")

    @classmethod
    def thesis_sec_5_5(cls) -> "FeedbackLinearizationGains":
        """Sec 5.5.1: K_p1 = K_R1 = 10 I, K_p2 = K_R2 = 29 I, K_p3 = K_R3 = 30 I."""
        return cls()

    @classmethod
    def thesis_table_5_2(cls) -> "FeedbackLinearizationGains":
        """Table 5.2 (the prototype of sec 5.7)."""
        return cls(k_p1=[8.0, 8.0, 5.0], k_p2=[10.0, 10.0, 10.0], k_p3=[1.0, 1.0, 2.0],
                   k_r1=[14.0, 16.0, 12.0], k_r2=[30.0, 37.0, 20.0], k_r3=[4.0, 8.0, 5.0])


class FeedbackLinearizationController(LeafSystem):
    """Exact feedback linearisation (5.17)-(5.23) with PID position and SO(3) attitude laws.

    .. pydrake_system::

        name: FeedbackLinearizationController
        input_ports:
        - x
        - position_reference
        - attitude_reference
        output_ports:
        - wrench_cmd
        - tracking_error

    Ports:

    * ``x`` (12): thesis state ``[p_W (m), rpy (rad, ZYX), pdot_W (m/s), w_B (rad/s, body frame)]``.
    * ``position_reference`` (15): ``[p_d, pdot_d, pddot_d, jerk, snap]`` in W (m, s); see
      :mod:`drake_hri.trajectories`.
    * ``attitude_reference`` (15): ``[rpy_d (ZYX), rates, accelerations, w_d (rad/s, in D),
      wdot_d (rad/s^2, in D)]``.
    * ``wrench_cmd`` (6): ``[f_B (N); tau_B (N m)]`` in the body frame about the centre of mass, the
      wrench ``Jbar u`` of (5.18); feed it to ``RotorAllocation``.
    * ``tracking_error`` (12): ``[e_p (m, W), e_R (-, B, (5.21)), e_pdot (m/s, W), e_w (rad/s, B, (5.22))]``.

    With ``period_s > 0`` the law runs in a periodic discrete update (zero-order hold; the integrals are
    discrete state, forward Euler) and both outputs copy discrete state: no direct feedthrough. With
    ``period_s == 0`` the law is evaluated continuously (the integrals are continuous state) and the
    outputs have direct feedthrough from every input.

    Args:
        params: the vehicle (m, I, g and, for the invertibility check, the rotor geometry).
        gains: :class:`FeedbackLinearizationGains`.
        period_s: controller period [s] (>= 0; 0 = continuous).
        max_condition_number: tilts with a worse-conditioned Jbar are refused (design.check_invertible).
    """

    def __init__(self, params: MultirotorParams, gains: FeedbackLinearizationGains = None, *,
                 period_s: float = 1e-3, max_condition_number: float = 1e3):
        super().__init__()
        if not (np.isfinite(period_s) and period_s >= 0):
            raise ValueError(f"FeedbackLinearizationController.period_s = {period_s!r}: must be >= 0")
        check_invertible(params, max_condition_number=max_condition_number)
        gains = gains or FeedbackLinearizationGains()
        self._params = params
        self._m = params.mass_kg
        self._I = params.inertia_matrix
        self._g = np.array([0.0, 0.0, params.gravity_mps2])
        self._K = {k: np.asarray(getattr(gains, k), dtype=float)
                   for k in ("k_p1", "k_p2", "k_p3", "k_r1", "k_r2", "k_r3")}
        self.period_s = period_s
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)
        if period_s > 0:
            self._integral = self.DeclareDiscreteState(6)
            self._held = self.DeclareDiscreteState(6 + TRACKING_ERROR_SIZE)
            self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
            ticket = {self.discrete_state_ticket(self._held)}
            self.wrench_cmd_output = self.DeclareVectorOutputPort(
                "wrench_cmd", 6, lambda c, o: o.SetFromVector(c.get_discrete_state(self._held).value()[:6]),
                prerequisites_of_calc=ticket)
            self.tracking_error_output = self.DeclareVectorOutputPort(
                "tracking_error", TRACKING_ERROR_SIZE,
                lambda c, o: o.SetFromVector(c.get_discrete_state(self._held).value()[6:]),
                prerequisites_of_calc=ticket)
        else:
            self.DeclareContinuousState(6)
            self.wrench_cmd_output = self.DeclareVectorOutputPort(
                "wrench_cmd", 6, lambda c, o: o.SetFromVector(self._law(c, self._continuous(c))[0]))
            self.tracking_error_output = self.DeclareVectorOutputPort(
                "tracking_error", TRACKING_ERROR_SIZE,
                lambda c, o: o.SetFromVector(self._law(c, self._continuous(c))[1]))

    # ---------------------------------------------------------------------------------------------
    def control_law(self, x, position_reference, attitude_reference, integral):
        """(wrench_B (6), tracking_error (12)) of (5.18)-(5.23) for given inputs and integrals [int e_p; int e_R]."""
        x = np.asarray(x, dtype=float)
        pos = np.asarray(position_reference, dtype=float)
        att = np.asarray(attitude_reference, dtype=float)
        K = self._K
        R = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()
        R_d = RollPitchYaw(att[RPY_D]).ToRotationMatrix().matrix()
        w = x[W_B]
        e_p = x[P_W] - pos[P_D]
        e_pdot = x[V_W] - pos[PDOT_D]
        v_p = pos[PDDOT_D] - K["k_p1"] * e_pdot - K["k_p2"] * e_p - K["k_p3"] * integral[:3]
        R_BD = R.T @ R_d
        S = R_BD.T - R_BD  # R_d^T R - R^T R_d, skew-symmetric
        e_R = 0.5 * np.array([S[2, 1], S[0, 2], S[1, 0]])  # (5.21)
        w_d_B = R_BD @ att[W_D]
        e_w = w - w_d_B  # (5.22)
        feedforward = R_BD @ att[WDOT_D] - _cross(w, w_d_B)
        v_R = feedforward - K["k_r1"] * e_w - K["k_r2"] * e_R - K["k_r3"] * integral[3:]
        f_B = self._m * R.T @ (v_p + self._g)
        Iw = self._I @ w
        tau_B = self._I @ v_R + _cross(w, Iw)
        return np.concatenate([f_B, tau_B]), np.concatenate([e_p, e_R, e_pdot, e_w])

    def _law(self, context, integral):
        return self.control_law(self.x_input.Eval(context), self.position_reference_input.Eval(context),
                                self.attitude_reference_input.Eval(context), integral)

    def _continuous(self, context):
        return context.get_continuous_state_vector().CopyToVector()

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.period_s > 0:
            return  # discrete law: no continuous state
        error = self._law(context, self._continuous(context))[1]
        derivatives.get_mutable_vector().SetFromVector(np.concatenate([error[E_P], error[E_R]]))

    def _step(self, context, discrete_state, integrate):
        integral = context.get_discrete_state(self._integral).value()
        wrench, error = self._law(context, integral)
        discrete_state.get_mutable_vector(self._held).SetFromVector(np.concatenate([wrench, error]))
        if integrate:
            discrete_state.get_mutable_vector(self._integral).SetFromVector(
                integral + self.period_s * np.concatenate([error[E_P], error[E_R]]))

    def _initialize(self, context, discrete_state):
        self._step(context, discrete_state, integrate=False)

    def _update(self, context, discrete_state):
        self._step(context, discrete_state, integrate=True)
