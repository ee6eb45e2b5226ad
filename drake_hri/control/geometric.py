"""Geometric tracking control on SO(3) with integral terms and disturbance-wrench feedforward (3.22-3.27).

Translational part (3.22), (3.23), with z up (the thesis' ``- m g e3`` is its z-down sign convention):

    F_c = m pddot_a - K_d e_v - K_p e_p - K_i int e_p + m g e3 - F_dis_W,   rho = F_c . R e3,
    z_d = F_c / |F_c|

with ``e_p = p - p_a``, ``e_v = pdot - pdot_a``. The desired frame (3.24), read as intended (the printed
pair of formulas defines x_d and y_d through each other): with the heading ``x_c = [cos psi_d, sin psi_d, 0]``,
``y_d = z_d x x_c / |z_d x x_c|`` and ``x_d = y_d x z_d``.

Rotational part (3.25)-(3.27):

    tau = -K_w e_w - K_r e_R - K_ir int e_R + w x I w - I ([w]^ R^T R_d w_d - R^T R_d wdot_d) - tau_dis.

``w_d = vee(R_d^T dR_d/dt)`` and ``wdot_d`` are computed exactly from the derivatives of F_c: ``dF_c/dt =
m jerk_a - K_d (pddot - pddot_a) - K_p e_v - K_i e_p``, with the vehicle's acceleration pddot from the
difference of two consecutive velocity measurements; in ``d^2F_c/dt^2`` the unmeasured vehicle jerk is
replaced by the reference's (the term vanishes when tracking). The disturbance estimate is treated as
constant over a period. With table 3.1's gains the loop needs this w_d: without it (w_d = 0) the cascade
is unstable (linearised about hover, a pair of closed-loop poles at +0.7 +- 3.4j rad/s), with it all poles
are stable (slowest oscillatory pair -1.7 +- 4.0j); see docs/deviations.md.
"""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.so3 import angular_velocity_error, attitude_error, hat
from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE, POSITION_REFERENCE_SIZE, YAW_D, YAWDDOT_D, YAWDOT_D
from drake_hri.validation import positive

_E3 = np.array([0.0, 0.0, 1.0])


@dataclasses.dataclass
class GeometricControllerParams:
    """Gains of (3.22) and (3.27), table 3.1 by default (diagonals, SI units).

    Args:
        period_s: controller period [s], > 0 (table 3.1's estimator step, 8 ms; the thesis sent commands at
            about 120 Hz).
        K_p_Npm, K_d_Nspm, K_i_Npms: position, velocity and integral gains [N/m, N s/m, N/(m s)], 3 each,
            > 0 (K_i >= 0).
        K_r_Nm, K_w_Nms, K_ir_Nmps: attitude, angular-velocity and attitude-integral gains [N m, N m s,
            N m/s], 3 each, > 0 (K_ir >= 0).
        disturbance_feedforward: subtract the estimated disturbance force and torque (True, the thesis'
            controller) or ignore the ``wrench_dis_B`` input (False).
    """

    period_s: float = 0.008
    K_p_Npm: typing.List[float] = dataclasses.field(default_factory=lambda: [25.0] * 3)
    K_d_Nspm: typing.List[float] = dataclasses.field(default_factory=lambda: [5.0] * 3)
    K_i_Npms: typing.List[float] = dataclasses.field(default_factory=lambda: [2.0] * 3)
    K_r_Nm: typing.List[float] = dataclasses.field(default_factory=lambda: [1.2] * 3)
    K_w_Nms: typing.List[float] = dataclasses.field(default_factory=lambda: [0.5] * 3)
    K_ir_Nmps: typing.List[float] = dataclasses.field(default_factory=lambda: [0.2] * 3)
    disturbance_feedforward: bool = True

    def __post_init__(self):
        positive(self.period_s, "GeometricControllerParams.period_s")
        for name, allow_zero in (("K_p_Npm", False), ("K_d_Nspm", False), ("K_i_Npms", True),
                                 ("K_r_Nm", False), ("K_w_Nms", False), ("K_ir_Nmps", True)):
            value = np.asarray(getattr(self, name), dtype=float)
            ok = value.shape == (3,) and np.all(np.isfinite(value)) and (
                np.all(value >= 0) if allow_zero else np.all(value > 0))
            if not ok:
                raise ValueError(f"GeometricControllerParams.{name} = {getattr(self, name)!r}: need 3 finite "
                                 f"values {'>= 0' if allow_zero else '> 0'}")


def _cross(a, b):
    """a x b for 3-vectors (numpy.cross costs ~30x more for this size)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _normalized_derivatives(v, v1, v2):
    """u = v/|v| and its first two time derivatives from v and its derivatives."""
    n = np.linalg.norm(v)
    u = v / n
    n1 = u @ v1
    u1 = (v1 - u * n1) / n
    n2 = u1 @ v1 + u @ v2
    u2 = (v2 - 2.0 * u1 * n1 - u * n2) / n
    return u, u1, u2


def desired_attitude(F, F1, F2, psi, psi1, psi2):
    """(R_d (3x3), w_d (3, in D), wdot_d (3, in D)) from the force direction F (and its derivatives) and
    the heading psi_d (and its derivatives), (3.23)-(3.24)."""
    b3, b3_1, b3_2 = _normalized_derivatives(F, F1, F2)
    c, s = np.cos(psi), np.sin(psi)
    xc = np.array([c, s, 0.0])
    xc1 = psi1 * np.array([-s, c, 0.0])
    xc2 = psi2 * np.array([-s, c, 0.0]) - psi1 ** 2 * xc
    v = _cross(b3, xc)
    v1 = _cross(b3_1, xc) + _cross(b3, xc1)
    v2 = _cross(b3_2, xc) + 2.0 * _cross(b3_1, xc1) + _cross(b3, xc2)
    b2, b2_1, b2_2 = _normalized_derivatives(v, v1, v2)
    b1 = _cross(b2, b3)
    b1_1 = _cross(b2_1, b3) + _cross(b2, b3_1)
    b1_2 = _cross(b2_2, b3) + 2.0 * _cross(b2_1, b3_1) + _cross(b2, b3_2)
    R = np.column_stack([b1, b2, b3])
    R1 = np.column_stack([b1_1, b2_1, b3_1])
    R2 = np.column_stack([b1_2, b2_2, b3_2])
    W = R.T @ R1
    w = 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])
    A = R.T @ R2 - hat(w) @ hat(w)  # R^T R'' = [w]^2 + [wdot]^
    wdot = 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])
    return R, w, wdot


# Discrete state layout.
_WRENCH, _RPY_D, _F_C = slice(0, 4), slice(4, 7), slice(7, 10)
_INT_P, _INT_R, _V_PREV, _STARTED = slice(10, 13), slice(13, 16), slice(16, 19), 19
_STATE_SIZE = 20


class GeometricController(LeafSystem):
    """Trajectory tracking on SO(3) with integral action and disturbance feedforward, (3.22)-(3.27).

    .. pydrake_system::

        name: GeometricController
        input_ports:
        - position_reference
        - attitude_reference
        - x_measured
        - wrench_dis_B
        output_ports:
        - wrench_cmd
        - rpy_d
        - F_cmd_W

    Input ports:

    * ``position_reference`` (15): ``[p_a, pdot_a, pddot_a, jerk_a, snap_a]`` in W (m, s), e.g. the
      :class:`drake_hri.admittance.Admittance` output or a ReferenceSource.
    * ``attitude_reference`` (15): the ReferenceSource layout; only the yaw psi_d and its two rates are used.
    * ``x_measured`` (12): thesis state ``[p_W, rpy ZYX, pdot_W, omega_B]``.
    * ``wrench_dis_B`` (6): estimated disturbance ``[F_dis_B (N); tau_dis_B (N m)]`` in B
      (``WrenchSplitter.wrench_dis_B``).

    Output ports (copies of the discrete state, updated every period: no direct feedthrough):

    * ``wrench_cmd`` (4): ``[rho (N); tau_B (N m)]`` for :class:`~drake_hri.control.allocation.RotorAllocation`.
    * ``rpy_d`` (3): the commanded attitude R_d as roll-pitch-yaw (ZYX) [rad].
    * ``F_cmd_W`` (3): the desired force F_c of (3.22) in W [N].

    Args:
        params: the vehicle (mass, inertia, gravity).
        gains: GeometricControllerParams (table 3.1 by default).
    """

    def __init__(self, params: MultirotorParams, gains: GeometricControllerParams = None):
        super().__init__()
        self._vehicle = params
        self._gains = gains or GeometricControllerParams()
        g = self._gains
        self._T = g.period_s
        self._m = params.mass_kg
        self._g = params.gravity_mps2
        self._I = params.inertia_matrix
        self._Kp, self._Kd, self._Ki = (np.asarray(v, float) for v in (g.K_p_Npm, g.K_d_Nspm, g.K_i_Npms))
        self._Kr, self._Kw, self._Kir = (np.asarray(v, float) for v in (g.K_r_Nm, g.K_w_Nms, g.K_ir_Nmps))
        initial = np.zeros(_STATE_SIZE)
        initial[0] = params.weight_N
        initial[_F_C] = [0.0, 0.0, params.weight_N]
        self._state = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(self._T, 0.0, self._update)
        self.position_reference_input = self.DeclareVectorInputPort("position_reference",
                                                                    POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort("attitude_reference",
                                                                    ATTITUDE_REFERENCE_SIZE)
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.wrench_dis_input = self.DeclareVectorInputPort("wrench_dis_B", 6)
        ticket = {self.discrete_state_ticket(self._state)}

        def output(name, sl):
            return self.DeclareVectorOutputPort(
                name, sl.stop - sl.start,
                lambda context, out: out.SetFromVector(context.get_discrete_state(self._state).value()[sl]),
                prerequisites_of_calc=ticket)

        self.wrench_cmd_output = output("wrench_cmd", _WRENCH)
        self.rpy_d_output = output("rpy_d", _RPY_D)
        self.F_cmd_W_output = output("F_cmd_W", _F_C)

    @property
    def gains(self) -> GeometricControllerParams:
        return self._gains

    def _update(self, context, discrete_state):
        s = context.get_discrete_state(self._state).value()
        new = s.copy()
        x = self.x_measured_input.Eval(context)
        ref = self.position_reference_input.Eval(context).reshape(5, 3)
        att = self.attitude_reference_input.Eval(context)
        dis = (self.wrench_dis_input.Eval(context) if self._gains.disturbance_feedforward else np.zeros(6))
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(ref)) and np.all(np.isfinite(dis))):
            raise ValueError(f"GeometricController: non-finite input x_measured = {x}, reference = {ref}, "
                             f"wrench_dis_B = {dis}")
        R_WB = RollPitchYaw(x[RPY]).ToRotationMatrix()
        R = R_WB.matrix()
        p, v, w = x[P_W], x[V_W], x[W_B]
        p_a, v_a, a_a, j_a, s_a = ref
        T, m = self._T, self._m
        a = (v - s[_V_PREV]) / T if s[_STARTED] else a_a  # vehicle acceleration from two measurements
        e_p, e_v = p - p_a, v - v_a
        new[_INT_P] = s[_INT_P] + e_p * T
        F_dis_W = R @ dis[:3]
        F = (m * a_a - self._Kd * e_v - self._Kp * e_p - self._Ki * new[_INT_P]
             + m * self._g * _E3 - F_dis_W)                                              # (3.22)
        F1 = m * j_a - self._Kd * (a - a_a) - self._Kp * e_v - self._Ki * e_p
        F2 = m * s_a - self._Kp * (a - a_a) - self._Ki * e_v
        if not np.linalg.norm(F) > 1e-6 * m * self._g:
            F = m * self._g * _E3  # a zero force has no direction (3.23): aim z_d up
        R_d, w_d, wdot_d = desired_attitude(F, F1, F2, att[YAW_D], att[YAWDOT_D], att[YAWDDOT_D])
        rho = F @ R[:, 2]                                                                 # (3.22)
        R_WD = RotationMatrix(R_d)
        e_R = attitude_error(R_WB, R_WD)                                                  # (3.25)
        e_w = angular_velocity_error(R_WB, R_WD, w, w_d)                                  # (3.26)
        new[_INT_R] = s[_INT_R] + e_R * T
        RtRd = R.T @ R_d
        I = self._I
        tau = (-self._Kw * e_w - self._Kr * e_R - self._Kir * new[_INT_R] + _cross(w, I @ w)
               - I @ (_cross(w, RtRd @ w_d) - RtRd @ wdot_d) - dis[3:])                # (3.27)
        new[_WRENCH] = np.concatenate([[rho], tau])
        new[_RPY_D] = RollPitchYaw(R_WD).vector()
        new[_F_C] = F
        new[_V_PREV] = v
        new[_STARTED] = 1.0
        discrete_state.get_mutable_vector(self._state).SetFromVector(new)
