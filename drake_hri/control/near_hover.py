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
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.so3 import euler_rate_matrix
from drake_hri.trajectories import (ATTITUDE_REFERENCE_SIZE, P_D, PDDOT_D, PDOT_D, POSITION_REFERENCE_SIZE,
                                    YAW_D, YAWDOT_D)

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
        self._m = params.mass_kg
        self._g = params.gravity_mps2
        self._I = params.inertia_matrix
        self._kp = np.asarray(gains.kp_position, float)
        self._kd = np.asarray(gains.kd_position, float)
        self._kp_att = np.asarray(gains.kp_attitude, float)
        self._kd_att = np.asarray(gains.kd_attitude, float)
        self.compensate = bool(compensate)
        self._name = params.name
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)
        self.wrench_ext_H_input = self.DeclareVectorInputPort("wrench_ext_H", 6)
        initial = np.zeros(7)
        initial[0] = params.weight_N
        self._state = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(gains.period_s, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.wrench_cmd_output = self.DeclareVectorOutputPort(
            "wrench_cmd", 4, lambda c, o: o.SetFromVector(self._value(c)[_CMD]), prerequisites_of_calc=ticket)
        self.attitude_desired_output = self.DeclareVectorOutputPort(
            "attitude_desired", 3, lambda c, o: o.SetFromVector(self._value(c)[_ATT]),
            prerequisites_of_calc=ticket)

    def _value(self, context):
        return context.get_discrete_state(self._state).get_value()

    def control(self, x, position_reference, attitude_reference, wrench_ext_H) -> np.ndarray:
        """The control law: ``[rho, tau_B (3), phi_d, theta_d, psi_d]`` for one sample (7)."""
        if not np.all(np.isfinite(x)):
            raise ValueError(f"NearHoverController({self._name}).x_measured = {x}: non-finite entry")
        phi, theta, psi = x[RPY]
        ref = position_reference
        a = ref[PDDOT_D] + self._kd * (ref[PDOT_D] - x[V_W]) + self._kp * (ref[P_D] - x[P_W])
        m, g = self._m, self._g
        F_ext = wrench_ext_H[:3] if self.compensate else np.zeros(3)
        tilt = math.cos(phi) * math.cos(theta)
        rho = m * (g + a[2] - F_ext[2] / m) / tilt                                     # (2.26), (2.34)
        rho = max(rho, 0.0)
        c_phi, c_psi, s_psi = math.cos(phi), math.cos(psi), math.sin(psi)
        delta = np.array([[c_phi * c_psi, s_psi], [c_phi * s_psi, -c_psi]])
        s_theta_d, s_phi_d = (m / max(rho, 1e-6 * m * g)) * np.linalg.solve(delta, a[:2])  # (2.28)
        theta_d = math.asin(float(np.clip(s_theta_d, -1.0, 1.0)))
        phi_d = math.asin(float(np.clip(s_phi_d, -1.0, 1.0)))
        if self.compensate:
            F = np.array([0.0, 0.0, m * g]) - F_ext                                       # (2.34)
            phi_d += -math.atan(F[1] / F[2])                                              # (2.43)
            theta_d += math.atan(F[0] / F[2])                                             # (2.44)
        phi_d = float(np.clip(phi_d, -MAX_TILT_RAD, MAX_TILT_RAD))
        theta_d = float(np.clip(theta_d, -MAX_TILT_RAD, MAX_TILT_RAD))
        psi_d = attitude_reference[YAW_D]
        T = euler_rate_matrix(x[RPY])
        rpy_dot = T @ x[W_B]
        e = np.array([phi_d - phi, theta_d - theta, math.remainder(psi_d - psi, 2 * math.pi)])
        e_dot = np.array([0.0, 0.0, attitude_reference[YAWDOT_D]]) - rpy_dot
        tau = np.linalg.solve(T, self._I @ (self._kd_att * e_dot + self._kp_att * e))     # (2.32)
        if self.compensate:
            tau = tau - wrench_ext_H[3:]                                                  # (2.31)
        return np.concatenate([[rho], tau, [phi_d, theta_d, psi_d]])

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._state).SetFromVector(self.control(
            self.x_measured_input.Eval(context), self.position_reference_input.Eval(context),
            self.attitude_reference_input.Eval(context), self.wrench_ext_H_input.Eval(context)))
