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
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.design import check_invertible
from drake_hri.params import MultirotorParams
from drake_hri.plant import STATE_SIZE
from drake_hri.so3 import rotation_zyx_into
from drake_hri.systems_util import declare_published_state, kernel
from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE, POSITION_REFERENCE_SIZE
from drake_hri.validation import non_finite_error

#: Layout of the ``tracking_error`` output.
E_P = slice(0, 3)
E_R = slice(3, 6)
E_PDOT = slice(6, 9)
E_W = slice(9, 12)
TRACKING_ERROR_SIZE = 12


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


# Layout of the kernel's parameter vector: [m, g, I_B (9, row-major), k_p1, k_p2, k_p3, k_r1, k_r2, k_r3 (3 each)].
_K_I, _K_GAINS = 2, 11
_PARAMS_SIZE = 29


@kernel
def _law(x, pos, att, integral, k, work, out):
    """(5.18)-(5.23): writes [wrench_B (6), tracking_error (12)] into out[0:18]; False when an input has a
    non-finite entry (writing nothing) or the wrench came out non-finite. ``work`` is a (3, 8) scratch: R,
    R_d, v_p, v_R."""
    total = 0.0
    for i in range(12):
        total += x[i]
    for i in range(15):
        total += pos[i] + att[i]
    if not math.isfinite(total):
        return False
    m, g, I = k[0], k[1], k[_K_I:_K_I + 9]
    R, R_d, v_p, v_R = work[:, 0:3], work[:, 3:6], work[:, 6], work[:, 7]
    rotation_zyx_into(x[3:6], R)
    rotation_zyx_into(att[0:3], R_d)
    # R_BD = R^T R_d: (R_BD)_ij = r_i . d_j with r_i, d_j the columns of R and R_d.
    Q = ((R[0, 0] * R_d[0, 0] + R[1, 0] * R_d[1, 0] + R[2, 0] * R_d[2, 0],
          R[0, 0] * R_d[0, 1] + R[1, 0] * R_d[1, 1] + R[2, 0] * R_d[2, 1],
          R[0, 0] * R_d[0, 2] + R[1, 0] * R_d[1, 2] + R[2, 0] * R_d[2, 2]),
         (R[0, 1] * R_d[0, 0] + R[1, 1] * R_d[1, 0] + R[2, 1] * R_d[2, 0],
          R[0, 1] * R_d[0, 1] + R[1, 1] * R_d[1, 1] + R[2, 1] * R_d[2, 1],
          R[0, 1] * R_d[0, 2] + R[1, 1] * R_d[1, 2] + R[2, 1] * R_d[2, 2]),
         (R[0, 2] * R_d[0, 0] + R[1, 2] * R_d[1, 0] + R[2, 2] * R_d[2, 0],
          R[0, 2] * R_d[0, 1] + R[1, 2] * R_d[1, 1] + R[2, 2] * R_d[2, 1],
          R[0, 2] * R_d[0, 2] + R[1, 2] * R_d[1, 2] + R[2, 2] * R_d[2, 2]))
    e_R = (0.5 * (Q[1][2] - Q[2][1]), 0.5 * (Q[2][0] - Q[0][2]), 0.5 * (Q[0][1] - Q[1][0]))  # (5.21)
    w = (x[9], x[10], x[11])
    w_d = (Q[0][0] * att[9] + Q[0][1] * att[10] + Q[0][2] * att[11],
           Q[1][0] * att[9] + Q[1][1] * att[10] + Q[1][2] * att[11],
           Q[2][0] * att[9] + Q[2][1] * att[10] + Q[2][2] * att[11])  # R^T R_d w_d, in B
    cross = (w[1] * w_d[2] - w[2] * w_d[1], w[2] * w_d[0] - w[0] * w_d[2], w[0] * w_d[1] - w[1] * w_d[0])
    Iw = (I[0] * w[0] + I[1] * w[1] + I[2] * w[2], I[3] * w[0] + I[4] * w[1] + I[5] * w[2],
          I[6] * w[0] + I[7] * w[1] + I[8] * w[2])
    gyro = (w[1] * Iw[2] - w[2] * Iw[1], w[2] * Iw[0] - w[0] * Iw[2], w[0] * Iw[1] - w[1] * Iw[0])
    G = _K_GAINS
    for i in range(3):
        e_p, e_pdot, e_w = x[i] - pos[i], x[6 + i] - pos[3 + i], w[i] - w_d[i]  # (5.22)
        v_p[i] = pos[6 + i] - k[G + i] * e_pdot - k[G + 3 + i] * e_p - k[G + 6 + i] * integral[i]  # (5.20)
        feedforward = Q[i][0] * att[12] + Q[i][1] * att[13] + Q[i][2] * att[14] - cross[i]
        v_R[i] = (feedforward - k[G + 9 + i] * e_w - k[G + 12 + i] * e_R[i]
                  - k[G + 15 + i] * integral[3 + i])                                        # (5.23)
        out[6 + i], out[9 + i], out[12 + i], out[15 + i] = e_p, e_R[i], e_pdot, e_w
    v_p[2] += g
    for i in range(3):
        out[i] = (m * R[0, i]) * v_p[0] + (m * R[1, i]) * v_p[1] + (m * R[2, i]) * v_p[2]      # m R^T (v_p + g e3)
        out[3 + i] = I[3 * i] * v_R[0] + I[3 * i + 1] * v_R[1] + I[3 * i + 2] * v_R[2] + gyro[i]  # I v_R + w x I w
    return math.isfinite(out[0] + out[1] + out[2] + out[3] + out[4] + out[5])


@kernel
def _integrate(integral, period, held, out):
    """Forward Euler of the integrals: ``out = integral + period [e_p; e_R]`` (e_p, e_R in held[6:12])."""
    for i in range(6):
        out[i] = integral[i] + period * held[6 + i]


@kernel
def _sampled_step(x, pos, att, integral, k, work, period, integrate, held):
    """One tick of the sampled law: :func:`_law` at ``integral`` into ``held`` and, with ``integrate``, the
    integrals' step (:func:`_integrate`) in place (each integral is read before it is written); False as
    :func:`_law`, writing nothing."""
    if not _law(x, pos, att, integral, k, work, held):
        return False
    if integrate:
        _integrate(integral, period, held, integral)
    return True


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
        - published_state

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

    def __new__(cls, params: MultirotorParams = None, gains: FeedbackLinearizationGains = None, *,
                period_s: float = 1e-3, max_condition_number: float = 1e3):
        # The continuous law is a subclass: only it overrides DoCalcTimeDerivatives, which Drake calls
        # at every integrator stage of every system that overrides it, continuous state or not.
        if cls is FeedbackLinearizationController and period_s == 0:
            cls = _ContinuousFeedbackLinearization
        return super().__new__(cls)

    def __init__(self, params: MultirotorParams, gains: FeedbackLinearizationGains = None, *,
                 period_s: float = 1e-3, max_condition_number: float = 1e3):
        super().__init__()
        if not (np.isfinite(period_s) and period_s >= 0):
            raise ValueError(f"FeedbackLinearizationController.period_s = {period_s!r}: must be >= 0")
        check_invertible(params, max_condition_number=max_condition_number)
        gains = gains or FeedbackLinearizationGains()
        self._params = params
        k = np.zeros(_PARAMS_SIZE)
        k[0], k[1] = params.mass_kg, params.gravity_mps2
        k[_K_I:_K_GAINS] = params.inertia_matrix.reshape(9)
        for n, name in enumerate(("k_p1", "k_p2", "k_p3", "k_r1", "k_r2", "k_r3")):
            k[_K_GAINS + 3 * n:_K_GAINS + 3 * n + 3] = getattr(gains, name)
        self._k = k
        self._work = np.zeros((3, 8))
        self.period_s = period_s
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)
        if period_s > 0:
            self._held, (self.wrench_cmd_output, self.tracking_error_output) = declare_published_state(
                self, np.zeros(6 + TRACKING_ERROR_SIZE), period_s, self._update,
                wrench_cmd=slice(0, 6), tracking_error=slice(6, 6 + TRACKING_ERROR_SIZE))
            self._integral = int(self.DeclareDiscreteState(6))  # an int: the faster argument in _step
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        else:
            self.DeclareContinuousState(6)
            self.wrench_cmd_output = self.DeclareVectorOutputPort(
                "wrench_cmd", 6, lambda c, o: o.SetFromVector(self._continuous_law(c)[:6]))
            self.tracking_error_output = self.DeclareVectorOutputPort(
                "tracking_error", TRACKING_ERROR_SIZE, lambda c, o: o.SetFromVector(self._continuous_law(c)[6:]))

    # ---------------------------------------------------------------------------------------------
    def control_law(self, x, position_reference, attitude_reference, integral):
        """(wrench_B (6), tracking_error (12)) of (5.18)-(5.23) for given inputs and integrals [int e_p; int e_R]."""
        out = self._evaluate(x, position_reference, attitude_reference, integral, np.empty(6 + TRACKING_ERROR_SIZE))
        return out[:6], out[6:]

    def _evaluate(self, x, position_reference, attitude_reference, integral, out, context=None):
        if not _law(np.asarray(x, dtype=float), np.asarray(position_reference, dtype=float),
                    np.asarray(attitude_reference, dtype=float), np.asarray(integral, dtype=float), self._k,
                    self._work, out):
            raise non_finite_error("FeedbackLinearizationController", None if context is None else context.get_time(),
                                   x=x, position_reference=position_reference, attitude_reference=attitude_reference)
        return out

    def _evaluate_ports(self, context, integral, out):
        return self._evaluate(self.x_input.Eval(context), self.position_reference_input.Eval(context),
                              self.attitude_reference_input.Eval(context), integral, out, context)

    def _continuous_law(self, context):
        return self._evaluate_ports(context, context.get_continuous_state_vector().CopyToVector(),
                                    np.empty(6 + TRACKING_ERROR_SIZE))

    def _step(self, context, discrete_state, integrate):
        # The update's output holds the current state on entry (systems_util.current_state_into).
        x = self.x_input.Eval(context)
        position_reference = self.position_reference_input.Eval(context)
        attitude_reference = self.attitude_reference_input.Eval(context)
        if not _sampled_step(x, position_reference, attitude_reference,
                             discrete_state.get_mutable_value(self._integral), self._k, self._work, self.period_s,
                             integrate, discrete_state.get_mutable_value(self._held)):
            raise non_finite_error("FeedbackLinearizationController", context.get_time(), x=x,
                                   position_reference=position_reference, attitude_reference=attitude_reference)

    def _initialize(self, context, discrete_state):
        self._step(context, discrete_state, integrate=False)

    def _update(self, context, discrete_state):
        self._step(context, discrete_state, integrate=True)


class _ContinuousFeedbackLinearization(FeedbackLinearizationController):
    """The ``period_s == 0`` law (what ``FeedbackLinearizationController(period_s=0)`` makes): the
    integrals [int e_p; int e_R] are continuous state."""

    def DoCalcTimeDerivatives(self, context, derivatives):
        error = self._continuous_law(context)[6:]
        derivatives.get_mutable_vector().SetFromVector(np.concatenate([error[E_P], error[E_R]]))
