"""Generalized-momentum residual observer of the external wrench (thesis 2.12-2.22, 3.6, 6.8-6.13).

The vehicle's generalized momentum is ``Q = [m pdot_W; I_B omega_B]``. With the wrench the rotors produce,
``Lambda_B = [f_B; tau_B]`` (body frame), Newton-Euler gives (2.17)

    dQ/dt = b + Lambda_ext,   b = [R_WB f_B - m g e3;  tau_B - omega_B x I_B omega_B],

so the residual ``r = K_I (Q - int (b + r) dt)`` of (2.18) obeys ``dr/dt = K_I (Lambda_ext - r)`` (2.19):
each component is a unit-gain first-order filter of the external wrench (2.20), with time constant
``1 / K_I``. The translational momentum is taken in the world frame W (exact); the thesis writes it in the
yawing frame H and drops the term ``-omega_z x`` that the rotation of H adds (see docs/deviations.md). The
force is then rotated into H (and B) for the outputs. The same class serves the quadrotor of chapters 2
and 3 and the hexarotor of chapter 6 (6.8-6.13): only the allocation that produced ``Lambda_B`` differs.

Discretisation (period T). Over one period the residual of (2.19) integrates exactly to

    r_{k+1} = a r_k + (1 - a) lambda_k,   lambda_k = (Q_{k+1} - Q_k) / T - b_k,    a = exp(-K_I T)

where ``lambda_k`` is the exact mean of Lambda_ext over the period when b_k is the mean of b over it. The
rotor wrench is piecewise constant between controller updates; ``R_WB f_B`` and the gyroscopic term are
averaged with the trapezoid rule over the two attitude samples, so the spurious residual of a manoeuvre
without external wrench scales with T^2 (the quadrature error). ``discretization="forward_euler"``
replaces the pole by ``a = 1 - K_I T``, the Euler step of (2.18): its sampled time constant is
``-T / ln(1 - K_I T)`` (4 % short at K_I T = 0.08) and it diverges for K_I T >= 2. The exponential
update is stable for every K_I T > 0; it is refused at K_I T >= pi, where the residual's bandwidth K_I
would exceed the Nyquist frequency pi / T of the estimator.

Timing. ``x_measured`` is a zero-order-hold sample (:class:`drake_hri.sensors.StateMeasurement`). With
the default ``x_measured_delay_steps = 1`` (a StateMeasurement and a controller at the estimator's period,
all updating together), the value read at update k was sampled one period earlier, so the momentum
increment between the last two samples is paired with the rotor wrench read at the previous update.
With ``0`` (x_measured sampled just before each update) it is paired with the wrench read now. The first
two updates only fill the memory (a StateMeasurement publishes its initialization sample and its t = 0
sample, both x(0)); the estimate starts at 2 T.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_hri.params import MultirotorParams
from drake_hri.plant import RPY, STATE_SIZE, V_W, W_B

DISCRETIZATIONS = ("exponential", "forward_euler")


@dataclasses.dataclass
class MomentumObserverParams:
    """Settings of :class:`MomentumObserver` (thesis table 2.1: K_I = 10; chapter 3: K_I = 5 at 8 ms).

    Args:
        period_s: estimator period T [s], > 0.
        gains_per_s: diagonal of K_I [1/s], 6 entries for ``[F_x, F_y, F_z, tau_x, tau_y, tau_z]``
            (force rows act on the world-frame momentum), each > 0.
        discretization: ``"exponential"`` (exact for (2.19), needs K_I T < pi) or ``"forward_euler"``
            (the Euler step of (2.18), needs K_I T < 2).
        x_measured_delay_steps: 1 or 0, periods by which x_measured lags the rotor wrench (module
            docstring, "Timing").
    """

    period_s: float = 0.008
    gains_per_s: typing.List[float] = dataclasses.field(default_factory=lambda: [10.0] * 6)
    discretization: str = "exponential"
    x_measured_delay_steps: int = 1

    def __post_init__(self):
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ValueError(f"MomentumObserverParams.period_s = {self.period_s!r}: must be finite and > 0")
        gains = np.asarray(self.gains_per_s, dtype=float)
        if gains.shape != (6,):
            raise ValueError(f"MomentumObserverParams.gains_per_s = {self.gains_per_s!r}: needs 6 entries "
                             "[F_x, F_y, F_z, tau_x, tau_y, tau_z]")
        if not np.all(np.isfinite(gains) & (gains > 0)):
            raise ValueError(f"MomentumObserverParams.gains_per_s = {self.gains_per_s!r}: every gain must be "
                             "finite and > 0 (K_I positive definite)")
        if self.discretization not in DISCRETIZATIONS:
            raise ValueError(f"MomentumObserverParams.discretization = {self.discretization!r}: must be one "
                             f"of {DISCRETIZATIONS}")
        limit = math.pi if self.discretization == "exponential" else 2.0
        kt = gains * self.period_s
        if np.any(kt >= limit):
            raise ValueError(
                f"MomentumObserverParams: K_I T = {kt.max():.4g} (gains_per_s = {self.gains_per_s!r}, "
                f"period_s = {self.period_s!r}) must be < {limit:.4g} for the {self.discretization} "
                "update (" + ("bandwidth K_I below the Nyquist frequency pi/T)"
                              if self.discretization == "exponential" else "pole 1 - K_I T inside the unit circle)"))
        if self.x_measured_delay_steps not in (0, 1):
            raise ValueError(f"MomentumObserverParams.x_measured_delay_steps = {self.x_measured_delay_steps!r}: "
                             "must be 0 or 1")

    @property
    def pole(self) -> np.ndarray:
        """Per-axis pole a of the discrete residual update (6)."""
        kt = np.asarray(self.gains_per_s, dtype=float) * self.period_s
        return np.exp(-kt) if self.discretization == "exponential" else 1.0 - kt

    @property
    def sampled_time_constant_s(self) -> np.ndarray:
        """Per-axis time constant -T / ln(a) of the sampled step response [s] (1 / K_I when exact)."""
        return -self.period_s / np.log(self.pole)


# Layout of the observer's discrete state.
_ESTIMATE_SIZE = 12  # [F_ext_W, tau_ext_B, F_ext_H, F_ext_B]
_F_W, _TAU_B, _F_H, _F_B = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)
# memory: [Q_prev (6), R_WB_prev row-major (9), gyro_prev (3), wrench_prev (6), updates so far (1)]
_Q, _R, _GYRO, _WRENCH, _COUNT = slice(0, 6), slice(6, 15), slice(15, 18), slice(18, 24), 24
_MEMORY_SIZE = 25


class MomentumObserver(LeafSystem):
    """Estimates the external wrench on a multirotor from its measured state and produced rotor wrench.

    .. pydrake_system::

        name: MomentumObserver
        input_ports:
        - x_measured
        - produced_wrench_B
        output_ports:
        - wrench_ext_H
        - wrench_ext_B
        - F_ext_W
        - tau_ext_B

    Implements (2.17)-(2.22) (= (6.9)-(6.13)) with the discretisation of the module docstring.

    Input ports:

    * ``x_measured`` (12): thesis state ``[p_W (m), rpy ZYX (rad), pdot_W (m/s), omega_B (rad/s, B)]``.
      A non-finite entry raises ValueError.
    * ``produced_wrench_B`` (6): ``[f_B (N); tau_B (N m)]``, body frame, about the centre of mass: what
      the rotors really produce after saturation (``RotorAllocation.produced_wrench_B``). Feeding the
      *requested* wrench instead makes saturation appear as an external wrench.

    Output ports (copies of the discrete state: no direct feedthrough):

    * ``wrench_ext_H`` (6): ``[F_ext_H (N, horizontal frame H = Rz(psi)); tau_ext_B (N m, B)]``, the
      thesis' Lambda_ext of (2.11)/(2.22).
    * ``wrench_ext_B`` (6): ``[F_ext_B (N, B); tau_ext_B (N m, B)]``, the body-frame wrench (3.6, 6.13).
    * ``F_ext_W`` (3): external force in the world frame W [N].
    * ``tau_ext_B`` (3): external torque about the centre of mass in B [N m].

    The rotations to H and B use the attitude of the latest ``x_measured``.

    Args:
        params: the vehicle (mass, inertia, gravity).
        observer: :class:`MomentumObserverParams` (period, K_I, discretisation, timing).
    """

    def __init__(self, params: MultirotorParams, observer: MomentumObserverParams = None):
        super().__init__()
        self._observer = observer = observer or MomentumObserverParams()
        observer.__post_init__()  # the dataclass is mutable: validate what is used now
        self._m = params.mass_kg
        self._mg = np.array([0.0, 0.0, params.weight_N])
        self._I = params.inertia_matrix
        self._T = observer.period_s
        self._a = observer.pole
        self._one_minus_a = 1.0 - self._a
        self._paired_previous = observer.x_measured_delay_steps == 1
        self._name = params.name
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.produced_wrench_input = self.DeclareVectorInputPort("produced_wrench_B", 6)
        self._estimate = self.DeclareDiscreteState(_ESTIMATE_SIZE)
        self._memory = self.DeclareDiscreteState(_MEMORY_SIZE)
        self.DeclarePeriodicDiscreteUpdateEvent(self._T, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._estimate)}
        self.wrench_ext_H_output = self.DeclareVectorOutputPort(
            "wrench_ext_H", 6, lambda c, o: self._copy(c, o, _F_H), prerequisites_of_calc=ticket)
        self.wrench_ext_B_output = self.DeclareVectorOutputPort(
            "wrench_ext_B", 6, lambda c, o: self._copy(c, o, _F_B), prerequisites_of_calc=ticket)
        self.F_ext_W_output = self.DeclareVectorOutputPort(
            "F_ext_W", 3, lambda c, o: o.SetFromVector(self._state(c)[_F_W]), prerequisites_of_calc=ticket)
        self.tau_ext_B_output = self.DeclareVectorOutputPort(
            "tau_ext_B", 3, lambda c, o: o.SetFromVector(self._state(c)[_TAU_B]),
            prerequisites_of_calc=ticket)

    @property
    def observer_params(self) -> MomentumObserverParams:
        return self._observer

    def _state(self, context) -> np.ndarray:
        return context.get_discrete_state(self._estimate).get_value()

    def _copy(self, context, output, force_slice):
        s = self._state(context)
        output.SetFromVector(np.concatenate([s[force_slice], s[_TAU_B]]))

    def _update(self, context, discrete_state):
        x = self.x_measured_input.Eval(context)
        wrench = self.produced_wrench_input.Eval(context)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"MomentumObserver({self._name}).x_measured = {x}: non-finite entry at "
                             f"t = {context.get_time()} s")
        if not np.all(np.isfinite(wrench)):
            raise ValueError(f"MomentumObserver({self._name}).produced_wrench_B = {wrench}: non-finite "
                             f"entry at t = {context.get_time()} s")
        R_WB = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()
        w = x[W_B]
        Iw = self._I @ w
        Q = np.concatenate([self._m * x[V_W], Iw])
        gyro = np.cross(w, Iw)
        memory = context.get_discrete_state(self._memory).get_value()
        new_memory = np.concatenate([Q, R_WB.reshape(9), gyro, wrench, [min(memory[_COUNT] + 1.0, 2.0)]])
        if memory[_COUNT] >= 2.0:
            f_B, tau_B = (memory[_WRENCH] if self._paired_previous else wrench).reshape(2, 3)
            R_mean = 0.5 * (memory[_R].reshape(3, 3) + R_WB)
            b = np.concatenate([R_mean @ f_B - self._mg, tau_B - 0.5 * (memory[_GYRO] + gyro)])
            lam = (Q - memory[_Q]) / self._T - b
            estimate = context.get_discrete_state(self._estimate).get_value()
            r = self._a * np.concatenate([estimate[_F_W], estimate[_TAU_B]]) + self._one_minus_a * lam
            F_W = r[:3]
            F_H = RotationMatrix.MakeZRotation(x[RPY][2]).inverse().multiply(F_W)
            discrete_state.get_mutable_vector(self._estimate).SetFromVector(
                np.concatenate([F_W, r[3:], F_H, R_WB.T @ F_W]))
        discrete_state.get_mutable_vector(self._memory).SetFromVector(new_memory)
