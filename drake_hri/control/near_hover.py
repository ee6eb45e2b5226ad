"""Near-hovering quadrotor control (thesis sec 2.4.1) with the disturbance compensation of sec 2.4.2.

Position loop (W frame), PD with feedforward of the reference acceleration:

    a = pddot_d + K_d (pdot_d - pdot) + K_p (p_d - p)
    rho = m (g + a_z) / (cos(phi) cos(theta))                                               (2.26)
    [sin(theta_d); sin(phi_d)] = (m / rho) Delta^-1 [a_x; a_y],
    Delta = [[cos(phi) cos(psi), sin(psi)], [cos(phi) sin(psi), -cos(psi)]]                 (2.27, 2.28)

Attitude loop (2.32), ``Theta_dot = T(Theta) omega_B`` (2.9), ``Theta_dot_d = [0, 0, psidot_d]``:

    tau = T(Theta)^-1 I_B (k_dTheta (Theta_dot_d - Theta_dot) + k_pTheta (Theta_d - Theta))

Compensation (2.34)-(2.44), switchable, fed by the observer's ``wrench_ext_H = [F_ext_H; tau_ext_B]``:
the force to produce in H is ``F = [0, 0, m g] - F_ext_H`` (2.34, F_comp = -F_ext_H), and

    phi_c = -arctan(F_y / F_z),  theta_c = arctan(F_x / F_z)                                 (2.43, 2.44)

are added to phi_d and theta_d; the thrust gets ``-F_ext_z`` (2.34: F_z = F_hover + F_comp_z) inside the
bracket of (2.26), and the torque ``-tau_ext_B`` (the term of (2.31)). The sign of phi_c differs from the
printed (2.43): with R = Rz Ry Rx (2.2) a positive roll tilts the thrust towards -y_H (docs/deviations.md).
The same gains serve with and without compensation; only the feed-forward changes.

Default gains (:class:`NearHoverGains`), every loop critically damped: position omega_n = 2.5 rad/s
(k_p = 6.25 1/s^2, k_d = 5 1/s; a 1.38 N push then costs 0.22 m of steady error uncompensated, the
thesis' order of magnitude), roll and pitch omega_n = 25 rad/s (k_p = 625 1/s^2, k_d = 50 1/s: ten times
the outer loop, so the compensation angles are reached in about 0.1 s), yaw omega_n = 15 rad/s
(225 1/s^2, 30 1/s); omega_n T <= 0.2 at the 8 ms period.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.params import MultirotorParams
from drake_hri.plant import RPY, STATE_SIZE
from drake_hri.so3 import PITCH_SINGULARITY_MARGIN, euler_rate_matrix
from drake_hri.systems_util import declare_published_state, kernel
from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE, POSITION_REFERENCE_SIZE, YAW_D, YAWDOT_D
from drake_hri.validation import non_finite_error

#: Largest commanded roll / pitch [rad] (keeps (2.26) and T(Theta) away from their singularities).
MAX_TILT_RAD = math.radians(35.0)


@dataclasses.dataclass
class NearHoverGains:
    """Gains and rate of :class:`NearHoverController` (sec 2.4.1; the thesis prints no values).

    Args:
        period_s: controller period [s], > 0.
        kp_position: [k_px, k_py, k_pz] [1/s^2], > 0.
        kd_position: [k_dx, k_dy, k_dz] [1/s], > 0.
        kp_attitude: k_pTheta for roll, pitch, yaw [1/s^2], > 0.
        kd_attitude: k_dTheta for roll, pitch, yaw [1/s], > 0.
    """

    period_s: float = 0.008
    kp_position: typing.List[float] = dataclasses.field(default_factory=lambda: [6.25, 6.25, 6.25])
    kd_position: typing.List[float] = dataclasses.field(default_factory=lambda: [5.0, 5.0, 5.0])
    kp_attitude: typing.List[float] = dataclasses.field(default_factory=lambda: [625.0, 625.0, 225.0])
    kd_attitude: typing.List[float] = dataclasses.field(default_factory=lambda: [50.0, 50.0, 30.0])

    def __post_init__(self):
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ValueError(f"NearHoverGains.period_s = {self.period_s!r}: must be finite and > 0")
        for name in ("kp_position", "kd_position", "kp_attitude", "kd_attitude"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v) & (v > 0)):
                raise ValueError(f"NearHoverGains.{name} = {getattr(self, name)!r}: must be 3 finite "
                                 "numbers > 0")


# Discrete state: [wrench_cmd (4: rho, tau_B), attitude_desired (3: phi_d, theta_d, psi_d)]
_CMD, _ATT = slice(0, 4), slice(4, 7)
# Layout of the kernel's parameter vector: [m, g, compensate, max tilt, cos of the singularity margin,
# I_B (9, row-major), kp, kd (position), kp, kd (attitude) (3 each)].
_K_I, _K_KP, _K_KD, _K_KP_ATT, _K_KD_ATT = 5, 14, 17, 20, 23
_PARAMS_SIZE = 26


@kernel
def _remainder(x, y):
    """math.remainder (IEEE remainder, exact), which numba lacks: CPython's algorithm."""
    absx, absy = abs(x), abs(y)
    m = np.fmod(absx, absy)
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * np.fmod(0.5 * (absx - m), absy)
    return math.copysign(1.0, x) * r


@kernel
def _clip(value, low, high):
    return min(max(value, low), high)


@kernel
def _control(x, ref, att, wrench, k, out):
    """The control law into out[0:7] (``NearHoverController.control``); returns 0, 1 for a non-finite x,
    2 for an attitude at the Euler singularity of T(Theta) (2.9), 3 for a non-finite command."""
    total = 0.0
    for i in range(12):
        total += x[i]
    if not math.isfinite(total):
        return 1
    m, g, compensate, max_tilt = k[0], k[1], k[2] != 0.0, k[3]
    phi, theta, psi = x[3], x[4], x[5]
    c_phi, s_phi, c_th, s_th = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    if abs(c_th) < k[4]:
        return 2
    a0 = ref[6] + k[_K_KD] * (ref[3] - x[6]) + k[_K_KP] * (ref[0] - x[0])
    a1 = ref[7] + k[_K_KD + 1] * (ref[4] - x[7]) + k[_K_KP + 1] * (ref[1] - x[1])
    a2 = ref[8] + k[_K_KD + 2] * (ref[5] - x[8]) + k[_K_KP + 2] * (ref[2] - x[2])
    F0, F1, F2 = (wrench[0], wrench[1], wrench[2]) if compensate else (0.0, 0.0, 0.0)
    rho = max(m * (g + a2 - F2 / m) / (c_phi * c_th), 0.0)                                     # (2.26), (2.34)
    # [sin(theta_d); sin(phi_d)] = (m / rho) Delta^-1 [a_x; a_y] (2.28), Delta^-1 by Cramer's rule.
    c_psi, s_psi = math.cos(psi), math.sin(psi)
    d00, d01, d10, d11 = c_phi * c_psi, s_psi, c_phi * s_psi, -c_psi
    det = d00 * d11 - d01 * d10
    scale = m / max(rho, 1e-6 * m * g)
    theta_d = math.asin(_clip(scale * ((d11 * a0 - d01 * a1) / det), -1.0, 1.0))
    phi_d = math.asin(_clip(scale * ((d00 * a1 - d10 * a0) / det), -1.0, 1.0))
    if compensate:
        Fz = m * g - F2                                                                            # (2.34)
        phi_d += -math.atan((0.0 - F1) / Fz)                                                       # (2.43)
        theta_d += math.atan((0.0 - F0) / Fz)                                                      # (2.44)
    phi_d = _clip(phi_d, -max_tilt, max_tilt)
    theta_d = _clip(theta_d, -max_tilt, max_tilt)
    psi_d = att[YAW_D]
    # Theta_dot = T(Theta) w (2.9); tau = T^-1 I (...) with T^-1 = E(Theta) (so3.euler_rate_matrix_inverse).
    p, q, r = x[9], x[10], x[11]
    t_th = s_th / c_th
    rpy_dot = (p + s_phi * t_th * q + c_phi * t_th * r, c_phi * q - s_phi * r, (s_phi * q + c_phi * r) / c_th)
    e = (phi_d - phi, theta_d - theta, _remainder(psi_d - psi, 2 * math.pi))
    e_dot = (0.0 - rpy_dot[0], 0.0 - rpy_dot[1], att[YAWDOT_D] - rpy_dot[2])
    y = (k[_K_KD_ATT] * e_dot[0] + k[_K_KP_ATT] * e[0], k[_K_KD_ATT + 1] * e_dot[1] + k[_K_KP_ATT + 1] * e[1],
         k[_K_KD_ATT + 2] * e_dot[2] + k[_K_KP_ATT + 2] * e[2])
    I = k[_K_I:_K_I + 9]
    Iy = (I[0] * y[0] + I[1] * y[1] + I[2] * y[2], I[3] * y[0] + I[4] * y[1] + I[5] * y[2],
          I[6] * y[0] + I[7] * y[1] + I[8] * y[2])
    tau = (Iy[0] - s_th * Iy[2], c_phi * Iy[1] + s_phi * c_th * Iy[2], -s_phi * Iy[1] + c_phi * c_th * Iy[2])
    out[0] = rho
    for i in range(3):
        out[1 + i] = tau[i] - wrench[3 + i] if compensate else tau[i]                              # (2.31), (2.32)
    out[4], out[5], out[6] = phi_d, theta_d, psi_d
    return 0 if math.isfinite(out[0] + out[1] + out[2] + out[3]) else 3


class NearHoverController(LeafSystem):
    """PD near-hovering control of a quadrotor (2.26, 2.28, 2.32), optionally disturbance compensated.

    .. pydrake_system::

        name: NearHoverController
        input_ports:
        - x_measured
        - position_reference
        - attitude_reference
        - wrench_ext_H
        output_ports:
        - wrench_cmd
        - attitude_desired
        - published_state

    Input ports:

    * ``x_measured`` (12): thesis state ``[p_W (m), rpy ZYX (rad), pdot_W (m/s), omega_B (rad/s, B)]``.
    * ``position_reference`` (15): ``[p_d, pdot_d, pddot_d, jerk, snap]`` in W (ReferenceSource).
    * ``attitude_reference`` (15): only ``psi_d`` and ``psidot_d`` are used (ReferenceSource layout).
    * ``wrench_ext_H`` (6): estimated ``[F_ext_H (N, H frame); tau_ext_B (N m, B)]``
      (MomentumObserver); ignored when ``compensate`` is False (it must still be connected or fixed).

    Output ports (discrete state, updated every ``period_s``: no direct feedthrough):

    * ``wrench_cmd`` (4): ``[rho (N, along z_B); tau_B (N m, B)]`` for RotorAllocation.
    * ``attitude_desired`` (3): ``[phi_d, theta_d, psi_d]`` [rad] including the compensation angles.

    Args:
        params: the vehicle (mass, inertia, gravity).
        gains: :class:`NearHoverGains`.
        compensate: add the feed-forward compensation of sec 2.4.2.
    """

    def __init__(self, params: MultirotorParams, gains: NearHoverGains = None, *, compensate: bool = True):
        super().__init__()
        self._gains = gains = gains or NearHoverGains()
        gains.__post_init__()
        self.compensate = bool(compensate)
        self._name = params.name
        k = np.zeros(_PARAMS_SIZE)
        k[0:5] = (params.mass_kg, params.gravity_mps2, self.compensate, MAX_TILT_RAD,
                  math.sin(PITCH_SINGULARITY_MARGIN))
        k[_K_I:_K_KP] = params.inertia_matrix.reshape(9)
        for start, gain in ((_K_KP, gains.kp_position), (_K_KD, gains.kd_position),
                            (_K_KP_ATT, gains.kp_attitude), (_K_KD_ATT, gains.kd_attitude)):
            k[start:start + 3] = gain
        self._k = k
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)
        self.wrench_ext_H_input = self.DeclareVectorInputPort("wrench_ext_H", 6)
        initial = np.zeros(7)
        initial[0] = params.weight_N
        self._state, (self.wrench_cmd_output, self.attitude_desired_output) = declare_published_state(
            self, initial, gains.period_s, self._update, wrench_cmd=_CMD, attitude_desired=_ATT)

    def control(self, x, position_reference, attitude_reference, wrench_ext_H) -> np.ndarray:
        """The control law: ``[rho, tau_B (3), phi_d, theta_d, psi_d]`` for one sample (7)."""
        out = np.empty(7)
        self._control_into(np.asarray(x, dtype=float), np.asarray(position_reference, dtype=float),
                           np.asarray(attitude_reference, dtype=float), np.asarray(wrench_ext_H, dtype=float), out)
        return out

    def _control_into(self, x, position_reference, attitude_reference, wrench_ext_H, out):
        status = _control(x, position_reference, attitude_reference, wrench_ext_H, self._k, out)
        if status == 1:
            raise ValueError(f"NearHoverController({self._name}).x_measured = {x}: non-finite entry")
        if status == 2:
            euler_rate_matrix(x[RPY])  # raises the singularity's ValueError
        if status == 3:
            raise non_finite_error(f"NearHoverController({self._name})", None, x_measured=x,
                                   position_reference=position_reference, attitude_reference=attitude_reference,
                                   wrench_ext_H=wrench_ext_H)

    def _update(self, context, discrete_state):
        self._control_into(self.x_measured_input.Eval(context), self.position_reference_input.Eval(context),
                           self.attitude_reference_input.Eval(context), self.wrench_ext_H_input.Eval(context),
                           discrete_state.get_mutable_value(self._state))
