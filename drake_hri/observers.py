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
sample, both of x(0), each with its own noise draw); the estimate starts at 2 T.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.params import MultirotorParams
from drake_hri.plant import STATE_SIZE
from drake_hri.systems_util import current_state_into, declare_published_state, kernel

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


# Layout of the observer's discrete state: the estimate, stored so that every output is one block of it
# (tau_ext_B twice), and the memory of the previous sample.
_ESTIMATE_SIZE = 15  # [F_ext_H, tau_ext_B, F_ext_B, tau_ext_B, F_ext_W]
_WRENCH_H, _WRENCH_B, _F_W, _TAU_B = slice(0, 6), slice(6, 12), slice(12, 15), slice(3, 6)
# memory: [Q_prev (6), R_WB_prev row-major (9), gyro_prev (3), wrench_prev (6), updates so far (1)]
_MEMORY_SIZE = 25
# Layout of the kernel's parameter vector: [T, m, m g, paired with the previous wrench, I_B (9, row-major),
# pole a (6), 1 - a (6)].
_P_I, _P_A, _P_B = 4, 13, 19
_PARAMS_SIZE = 25


@kernel
def _residual(Q, R, gyro, f, memory, estimate, k, new_estimate):
    """r_{k+1} = a r_k + (1 - a) ((Q - Q_prev) / T - b) with b of (2.17) averaged over the two samples
    (trapezoid rule for R_WB f_B and the gyroscopic term), written to its slots of ``new_estimate``:
    F_ext_W to [12:15], tau_ext_B to [3:6]."""
    mg = k[2]
    b = (0.5 * ((memory[6] + R[0]) * f[0] + (memory[7] + R[1]) * f[1] + (memory[8] + R[2]) * f[2]),
         0.5 * ((memory[9] + R[3]) * f[0] + (memory[10] + R[4]) * f[1] + (memory[11] + R[5]) * f[2]),
         0.5 * ((memory[12] + R[6]) * f[0] + (memory[13] + R[7]) * f[1] + (memory[14] + R[8]) * f[2]) - mg,
         f[3] - 0.5 * (memory[15] + gyro[0]), f[4] - 0.5 * (memory[16] + gyro[1]),
         f[5] - 0.5 * (memory[17] + gyro[2]))
    previous = (estimate[12], estimate[13], estimate[14], estimate[3], estimate[4], estimate[5])
    for i in range(6):  # i a run-time integer: one compiled _filtered, not one per literal index
        new_estimate[12 + i if i < 3 else i] = _filtered(i, Q, b, previous, memory, k)


@kernel
def _filtered(i, Q, b, previous, memory, k):
    """Component i of the residual update: a r + (1 - a) lambda, lambda = (Q - Q_prev) / T - b."""
    return k[_P_A + i] * previous[i] + k[_P_B + i] * ((Q[i] - memory[i]) / k[0] - b[i])


@kernel
def _step(x, wrench, memory, estimate, k, new_memory, new_estimate):
    """One period of the residual update (module docstring): writes the next memory and, from the third
    update on, the next estimate. Returns False (writing nothing) when x or wrench has a non-finite entry.
    ``memory`` and ``estimate`` (scratch) first receive the current state, which ``new_memory`` and
    ``new_estimate`` hold on entry (:func:`~drake_hri.systems_util.current_state_into`)."""
    current_state_into(new_memory, memory)
    current_state_into(new_estimate, estimate)
    total = 0.0
    for i in range(12):
        total += x[i]
    for i in range(6):
        total += wrench[i]
    if not math.isfinite(total):
        return False
    m = k[1]
    cr, sr = math.cos(x[3]), math.sin(x[3])
    cp, sp = math.cos(x[4]), math.sin(x[4])
    cy, sy = math.cos(x[5]), math.sin(x[5])
    # R_WB = Rz(psi) Ry(theta) Rx(phi) (2.2), row-major.
    R = (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
         sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
         -sp, cp * sr, cp * cr)
    w0, w1, w2 = x[9], x[10], x[11]
    Iw0 = k[_P_I] * w0 + k[_P_I + 1] * w1 + k[_P_I + 2] * w2
    Iw1 = k[_P_I + 3] * w0 + k[_P_I + 4] * w1 + k[_P_I + 5] * w2
    Iw2 = k[_P_I + 6] * w0 + k[_P_I + 7] * w1 + k[_P_I + 8] * w2
    gyro = (w1 * Iw2 - w2 * Iw1, w2 * Iw0 - w0 * Iw2, w0 * Iw1 - w1 * Iw0)
    Q = (m * x[6], m * x[7], m * x[8], Iw0, Iw1, Iw2)
    count = memory[24]
    if count >= 2.0:
        f = memory[18:24] if k[3] != 0.0 else wrench  # the rotor wrench paired with this increment
        _residual(Q, R, gyro, f, memory, estimate, k, new_estimate)
        F0, F1, F2 = new_estimate[12], new_estimate[13], new_estimate[14]
        new_estimate[0] = cy * F0 + sy * F1  # F_ext_H = Rz(psi)^T F_ext_W
        new_estimate[1] = -sy * F0 + cy * F1
        new_estimate[2] = F2
        for j in range(3):
            new_estimate[6 + j] = R[j] * F0 + R[3 + j] * F1 + R[6 + j] * F2  # F_ext_B = R_WB^T F_ext_W
            new_estimate[9 + j] = new_estimate[3 + j]
    for i in range(6):
        new_memory[i] = Q[i]
        new_memory[18 + i] = wrench[i]
    for i in range(9):
        new_memory[6 + i] = R[i]
    for i in range(3):
        new_memory[15 + i] = gyro[i]
    new_memory[24] = min(count + 1.0, 2.0)
    return True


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
        - published_state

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
        k = np.zeros(_PARAMS_SIZE)
        k[0], k[1], k[2] = observer.period_s, params.mass_kg, params.weight_N
        k[3] = observer.x_measured_delay_steps == 1
        k[_P_I:_P_A] = params.inertia_matrix.reshape(9)
        k[_P_A:_P_B] = observer.pole
        k[_P_B:] = 1.0 - observer.pole
        self._k = k
        self._name = params.name
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.produced_wrench_input = self.DeclareVectorInputPort("produced_wrench_B", 6)
        self._estimate, ports = declare_published_state(
            self, np.zeros(_ESTIMATE_SIZE), observer.period_s, self._update,
            wrench_ext_H=_WRENCH_H, wrench_ext_B=_WRENCH_B, F_ext_W=_F_W, tau_ext_B=_TAU_B)
        self.wrench_ext_H_output, self.wrench_ext_B_output, self.F_ext_W_output, self.tau_ext_B_output = ports
        self._memory = int(self.DeclareDiscreteState(_MEMORY_SIZE))  # an int: the faster argument in _update
        self._old_memory, self._old_estimate = np.empty(_MEMORY_SIZE), np.empty(_ESTIMATE_SIZE)  # _step's

    @property
    def observer_params(self) -> MomentumObserverParams:
        return self._observer

    def _update(self, context, discrete_state):
        x = self.x_measured_input.Eval(context)
        wrench = self.produced_wrench_input.Eval(context)
        if not _step(x, wrench, self._old_memory, self._old_estimate, self._k,
                     discrete_state.get_mutable_value(self._memory),
                     discrete_state.get_mutable_value(self._estimate)):
            name, value = ("x_measured", x) if not np.all(np.isfinite(x)) else ("produced_wrench_B", wrench)
            raise ValueError(f"MomentumObserver({self._name}).{name} = {value}: non-finite entry at "
                             f"t = {context.get_time()} s")
