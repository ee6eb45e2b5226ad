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
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.params import MultirotorParams
from drake_hri.plant import STATE_SIZE
from drake_hri.so3 import rpy_from_entries
from drake_hri.systems_util import current_state_into, declare_published_state, kernel
from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE, POSITION_REFERENCE_SIZE, YAW_D, YAWDDOT_D, YAWDOT_D
from drake_hri.validation import non_finite_error, positive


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


@kernel
def _cross(a, b):
    """a x b for 3-tuples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@kernel
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def _normalized_derivatives(v, v1, v2):
    """u = v/|v| and its first two time derivatives from v and its derivatives (3-tuples)."""
    n = math.sqrt(_dot(v, v))
    u = (v[0] / n, v[1] / n, v[2] / n)
    n1 = _dot(u, v1)
    u1 = ((v1[0] - u[0] * n1) / n, (v1[1] - u[1] * n1) / n, (v1[2] - u[2] * n1) / n)
    n2 = _dot(u1, v1) + _dot(u, v2)
    u2 = ((v2[0] - 2.0 * u1[0] * n1 - u[0] * n2) / n, (v2[1] - 2.0 * u1[1] * n1 - u[1] * n2) / n,
          (v2[2] - 2.0 * u1[2] * n1 - u[2] * n2) / n)
    return u, u1, u2


@kernel
def _desired_frame(F, F1, F2, psi, psi1, psi2):
    """(b1, b2, b3, w_d, wdot_d): the columns of R_d and its rates (in D), (3.23)-(3.24), all 3-tuples.

    With R_d = [b1 b2 b3], (R_d^T R_d')_ij = b_i . b_j' and (R_d^T R_d'')_ij = b_i . b_j''; w_d is the vee
    of the skew part of the first, wdot_d of the second (R^T R'' = [w]^2 + [wdot]^, [w]^2 symmetric)."""
    b3, b3_1, b3_2 = _normalized_derivatives(F, F1, F2)
    c, s = math.cos(psi), math.sin(psi)
    xc = (c, s, 0.0)
    xc1 = (-s * psi1, c * psi1, 0.0)
    xc2 = (-s * psi2 - psi1 * psi1 * c, c * psi2 - psi1 * psi1 * s, 0.0)
    v = _cross(b3, xc)
    p, q = _cross(b3_1, xc), _cross(b3, xc1)
    v1 = (p[0] + q[0], p[1] + q[1], p[2] + q[2])
    p, q, r = _cross(b3_2, xc), _cross(b3_1, xc1), _cross(b3, xc2)
    v2 = (p[0] + 2.0 * q[0] + r[0], p[1] + 2.0 * q[1] + r[1], p[2] + 2.0 * q[2] + r[2])
    b2, b2_1, b2_2 = _normalized_derivatives(v, v1, v2)
    b1 = _cross(b2, b3)
    p, q = _cross(b2_1, b3), _cross(b2, b3_1)
    b1_1 = (p[0] + q[0], p[1] + q[1], p[2] + q[2])
    p, q, r = _cross(b2_2, b3), _cross(b2_1, b3_1), _cross(b2, b3_2)
    b1_2 = (p[0] + 2.0 * q[0] + r[0], p[1] + 2.0 * q[1] + r[1], p[2] + 2.0 * q[2] + r[2])
    w = (0.5 * (_dot(b3, b2_1) - _dot(b2, b3_1)), 0.5 * (_dot(b1, b3_1) - _dot(b3, b1_1)),
         0.5 * (_dot(b2, b1_1) - _dot(b1, b2_1)))
    wdot = (0.5 * (_dot(b3, b2_2) - _dot(b2, b3_2)), 0.5 * (_dot(b1, b3_2) - _dot(b3, b1_2)),
            0.5 * (_dot(b2, b1_2) - _dot(b1, b2_2)))
    return b1, b2, b3, w, wdot


def desired_attitude(F, F1, F2, psi, psi1, psi2):
    """(R_d (3x3), w_d (3, in D), wdot_d (3, in D)) from the force direction F (and its derivatives) and
    the heading psi_d (and its derivatives), (3.23)-(3.24)."""
    b1, b2, b3, w, wdot = _desired_frame(tuple(map(float, F)), tuple(map(float, F1)), tuple(map(float, F2)),
                                         float(psi), float(psi1), float(psi2))
    return np.column_stack([b1, b2, b3]), np.array(w), np.array(wdot)


# Discrete state layout.
_WRENCH, _RPY_D, _F_C = slice(0, 4), slice(4, 7), slice(7, 10)
_INT_P, _INT_R, _V_PREV, _STARTED = slice(10, 13), slice(13, 16), slice(16, 19), 19
_STATE_SIZE = 20
# Layout of the kernel's parameter vector.
_P_T, _P_M, _P_G, _P_KP, _P_KD, _P_KI, _P_KR, _P_KW, _P_KIR, _P_I = 0, 1, 2, 3, 6, 9, 12, 15, 18, 21
_PARAMS_SIZE = 30


@kernel
def _force_axis(i, x, ref, s, k, started, dis_W_i, out):
    """Axis i of F_c - m g e3 (3.22) and of its first two derivatives; writes int e_p into ``out``."""
    T, m = k[_P_T], k[_P_M]
    v, a_a = x[6 + i], ref[6 + i]
    a = (v - s[16 + i]) / T if started else a_a  # vehicle acceleration from two measurements
    e_p = x[i] - ref[i]
    e_v = v - ref[3 + i]
    int_p = s[10 + i] + e_p * T
    out[10 + i] = int_p
    Kp, Kd, Ki = k[_P_KP + i], k[_P_KD + i], k[_P_KI + i]
    F = m * a_a - Kd * e_v - Kp * e_p - Ki * int_p - dis_W_i
    F1 = m * ref[9 + i] - Kd * (a - a_a) - Kp * e_v - Ki * e_p
    F2 = m * ref[12 + i] - Kp * (a - a_a) - Ki * e_v
    return F, F1, F2


@kernel
def _step(x, ref, att, dis, s, k, out):
    """One period of (3.22)-(3.27): writes the next state (the layout above) into ``out``; returns False
    when x, ref or dis has a non-finite entry (writing nothing) or the wrench command came out non-finite.
    ``s`` (scratch) first receives the current state, which ``out`` holds on entry
    (:func:`~drake_hri.systems_util.current_state_into`)."""
    current_state_into(out, s)
    total = 0.0
    for i in range(12):
        total += x[i]
    for i in range(15):
        total += ref[i]
    for i in range(6):
        total += dis[i]
    if not math.isfinite(total):
        return False
    T, m, g = k[_P_T], k[_P_M], k[_P_G]
    cr, sr = math.cos(x[3]), math.sin(x[3])
    cp, sp = math.cos(x[4]), math.sin(x[4])
    cy, sy = math.cos(x[5]), math.sin(x[5])
    # Columns of R_WB = Rz(psi) Ry(theta) Rx(phi) (2.2).
    r1 = (cy * cp, sy * cp, -sp)
    r2 = (cy * sp * sr - sy * cr, sy * sp * sr + cy * cr, cp * sr)
    r3 = (cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr)
    started = s[_STARTED] != 0.0
    dis_W = (r1[0] * dis[0] + r2[0] * dis[1] + r3[0] * dis[2], r1[1] * dis[0] + r2[1] * dis[1] + r3[1] * dis[2],
             r1[2] * dis[0] + r2[2] * dis[1] + r3[2] * dis[2])
    # The axes as int64, not literals: each literal would compile _force_axis once more.
    Fx, Fx1, Fx2 = _force_axis(np.int64(0), x, ref, s, k, started, dis_W[0], out)
    Fy, Fy1, Fy2 = _force_axis(np.int64(1), x, ref, s, k, started, dis_W[1], out)
    Fz, Fz1, Fz2 = _force_axis(np.int64(2), x, ref, s, k, started, dis_W[2], out)
    Fz += m * g
    if not math.sqrt(Fx * Fx + Fy * Fy + Fz * Fz) > 1e-6 * m * g:
        Fx, Fy, Fz = 0.0, 0.0, m * g  # a zero force has no direction (3.23): aim z_d up
    F = (Fx, Fy, Fz)
    b1, b2, b3, w_d, wdot_d = _desired_frame(F, (Fx1, Fy1, Fz1), (Fx2, Fy2, Fz2),
                                             att[YAW_D], att[YAWDOT_D], att[YAWDDOT_D])
    out[0] = F[0] * r3[0] + F[1] * r3[1] + F[2] * r3[2]                                  # rho (3.22)
    # e_R = 1/2 vee(R_d^T R - R^T R_d) (3.25): (R_d^T R)_ij = b_i . r_j.
    e_R = (0.5 * (_dot(b3, r2) - _dot(b2, r3)), 0.5 * (_dot(b1, r3) - _dot(b3, r1)),
           0.5 * (_dot(b2, r1) - _dot(b1, r2)))
    # R^T R_d w_d and R^T R_d wdot_d: (R^T R_d)_ij = r_i . b_j.
    Rd_w = (b1[0] * w_d[0] + b2[0] * w_d[1] + b3[0] * w_d[2], b1[1] * w_d[0] + b2[1] * w_d[1] + b3[1] * w_d[2],
            b1[2] * w_d[0] + b2[2] * w_d[1] + b3[2] * w_d[2])
    Rd_wdot = (b1[0] * wdot_d[0] + b2[0] * wdot_d[1] + b3[0] * wdot_d[2],
               b1[1] * wdot_d[0] + b2[1] * wdot_d[1] + b3[1] * wdot_d[2],
               b1[2] * wdot_d[0] + b2[2] * wdot_d[1] + b3[2] * wdot_d[2])
    w_dB = (_dot(r1, Rd_w), _dot(r2, Rd_w), _dot(r3, Rd_w))
    wdot_dB = (_dot(r1, Rd_wdot), _dot(r2, Rd_wdot), _dot(r3, Rd_wdot))
    w = (x[9], x[10], x[11])
    I = k[_P_I:_P_I + 9]
    Iw = (I[0] * w[0] + I[1] * w[1] + I[2] * w[2], I[3] * w[0] + I[4] * w[1] + I[5] * w[2],
          I[6] * w[0] + I[7] * w[1] + I[8] * w[2])
    gyro = _cross(w, Iw)
    c = _cross(w, w_dB)
    d = (c[0] - wdot_dB[0], c[1] - wdot_dB[1], c[2] - wdot_dB[2])
    for i in range(3):
        int_R = s[13 + i] + e_R[i] * T
        out[13 + i] = int_R
        out[1 + i] = (-k[_P_KW + i] * (w[i] - w_dB[i]) - k[_P_KR + i] * e_R[i] - k[_P_KIR + i] * int_R
                      + gyro[i] - (I[3 * i] * d[0] + I[3 * i + 1] * d[1] + I[3 * i + 2] * d[2])
                      - dis[3 + i])                                                    # (3.27)
        out[7 + i] = F[i]
        out[16 + i] = x[6 + i]
    out[4], out[5], out[6] = rpy_from_entries(b1[0], b1[1], b1[2], b2[2], b3[2])  # ZYX roll-pitch-yaw of R_d
    out[_STARTED] = 1.0
    return math.isfinite(out[0] + out[1] + out[2] + out[3])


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
        - published_state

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
        k = np.zeros(_PARAMS_SIZE)
        k[_P_T], k[_P_M], k[_P_G] = self._T, self._m, self._g
        for start, gain in ((_P_KP, g.K_p_Npm), (_P_KD, g.K_d_Nspm), (_P_KI, g.K_i_Npms), (_P_KR, g.K_r_Nm),
                            (_P_KW, g.K_w_Nms), (_P_KIR, g.K_ir_Nmps)):
            k[start:start + 3] = gain
        k[_P_I:] = self._I.reshape(9)
        self._k = k
        self._no_disturbance = np.zeros(6)
        self.position_reference_input = self.DeclareVectorInputPort("position_reference",
                                                                    POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort("attitude_reference",
                                                                    ATTITUDE_REFERENCE_SIZE)
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.wrench_dis_input = self.DeclareVectorInputPort("wrench_dis_B", 6)
        initial = np.zeros(_STATE_SIZE)
        initial[0] = params.weight_N
        initial[_F_C] = [0.0, 0.0, params.weight_N]
        self._state, (self.wrench_cmd_output, self.rpy_d_output, self.F_cmd_W_output) = declare_published_state(
            self, initial, self._T, self._update, wrench_cmd=_WRENCH, rpy_d=_RPY_D, F_cmd_W=_F_C)
        self._old_state = np.empty(_STATE_SIZE)  # _step's

    @property
    def gains(self) -> GeometricControllerParams:
        return self._gains

    def _update(self, context, discrete_state):
        x = self.x_measured_input.Eval(context)
        ref = self.position_reference_input.Eval(context)
        dis = self.wrench_dis_input.Eval(context) if self._gains.disturbance_feedforward else self._no_disturbance
        if not _step(x, ref, self.attitude_reference_input.Eval(context), dis,
                     self._old_state, self._k, discrete_state.get_mutable_value(self._state)):
            raise non_finite_error("GeometricController", context.get_time(), x_measured=x, position_reference=ref,
                                   attitude_reference=self.attitude_reference_input.Eval(context), wrench_dis_B=dis)
