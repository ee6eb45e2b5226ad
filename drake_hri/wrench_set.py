"""What a multirotor's rotors can produce, for limiting an interaction admittance (beyond the thesis).

An admittance reference ``p_a`` asks the tracking controller for the world force

    f_W = m (p_a'' + g e3) - F_ext_hat                                       (Newton, the estimate F_ext_hat)

and, for a fully actuated vehicle following an attitude reference ``(R_a, w_a, w_a')``, the body torque

    tau_B = I w_a' + w_a x I w_a - tau_ext_hat.

A set here answers one question in closed form, once per estimator tick: along the segment from a need
``w0`` that is inside the set to a proposed need ``w1``, which fraction ``s in [0, 1]`` stays inside
(:meth:`ray_fraction`). :meth:`limited_force` uses it for :class:`drake_hri.admittance.Admittance`: with
``A_adm = p_d'' + (F - D e' - S e) / M`` the admittance's reference acceleration and ``A_free = F / m``
the one that needs hover only (the vehicle yielding to the estimated push F like a free body), the
reference takes ``A = A_free + s (A_adm - A_free)`` with the largest admissible s, and the admittance is
driven by the force that gives it, ``F_lim = M (A - p_d'') + D e' + S e`` (= F when s = 1). The whole
tick is one compiled kernel (:func:`drake_hri.systems_util.kernel`).

* :class:`RotorWrenchSet` (fully actuated, n = 6 rotors, rank Jbar = 6): the body wrenches
  ``Jbar u`` with ``u`` in ``[u_min + margin (u_max - u_min), u_max - margin (u_max - u_min)]^6`` -- the
  polytope ``Jbar [u_min, u_max]^n`` shrunk by the margin left to the feedback. With Jbar square, ``u =
  Jbar^-1 w`` is affine along the segment and each of the 12 rotor bounds gives one bound on s.
* :class:`ThrustTiltSet` (any multirotor flown through thrust and attitude, e.g. a quadrotor): the world
  forces whose magnitude lies in ``[n k_f u_lo, n k_f u_hi]`` (the same margin on the rotor range; it also
  leaves the torque share of the rotors to the attitude loop) and whose tilt from e3 is at most
  ``max_tilt_rad``. Along a segment, each of the three constraints is a quadratic in s.

:class:`TorquePriorityAllocation` uses the same segment fraction for the allocation itself: a request
outside the rotor box gives up force before torque, instead of clipping each rotor.

For the workbench's hand (:class:`drake_hri.interact.MeshcatHand`) a set also answers how much of a body
push ``(f_B, tau_B)`` the hovering vehicle resists (:meth:`push_fraction`): :class:`RotorWrenchSet` hovering
level, :class:`TiltedHoverSet` (a quadrotor) tilted to the attitude at which its thrust balances weight and
push.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import MatrixGain

from drake_hri.control.allocation import AllocationSystems, export_allocation
from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams
from drake_hri.systems_util import kernel, prefixed


def _margin(value) -> float:
    value = float(value)
    if not (math.isfinite(value) and 0.0 <= value < 0.5):
        raise ValueError(f"margin = {value!r}: must lie in [0, 0.5) (the fraction of the rotor range "
                         "u_max - u_min kept free at each end)")
    return value


@kernel
def _first_exit(a: float, b: float, c: float) -> float:
    """Smallest s in (0, 1] at which ``a s^2 + b s + c`` reaches 0 from ``c > 0`` (1 if it does not)."""
    if c <= 0.0 and (b < 0.0 or (b == 0.0 and a < 0.0)):
        return 0.0  # on the boundary and leaving at once
    if abs(a) < 1e-300:
        return -c / b if b < 0.0 and -c / b < 1.0 else 1.0
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return 1.0  # no real root: the sign of c holds everywhere
    sq = math.sqrt(disc)
    # Numerically stable roots; the first positive one is where the sign first changes.
    q = -0.5 * (b + math.copysign(sq, b))
    s = 1.0
    r1 = q / a
    if r1 > 0.0:
        s = min(s, r1)
    if q != 0.0 and c / q > 0.0:
        s = min(s, c / q)
    return s


@kernel
def _thrust_tilt_fraction(f0, d, thrust_min, thrust_max, cos2):
    """Largest s in [0, 1] keeping f0 + s d in the thrust-tilt set (f0 inside)."""
    dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    fd = f0[0] * d[0] + f0[1] * d[1] + f0[2] * d[2]
    ff = f0[0] * f0[0] + f0[1] * f0[1] + f0[2] * f0[2]
    s = _first_exit(-dd, -2.0 * fd, thrust_max * thrust_max - ff)                   # |f| <= thrust_max
    if thrust_min > 0.0:
        s = min(s, _first_exit(dd, 2.0 * fd, ff - thrust_min * thrust_min))       # |f| >= thrust_min
    return min(s, _first_exit(d[2] * d[2] - cos2 * dd, 2.0 * (f0[2] * d[2] - cos2 * fd),
                              f0[2] * f0[2] - cos2 * ff))                         # f_z^2 >= cos^2 |f|^2


@kernel
def _thrust_tilt_limited_force(e, edot, F, pddot_d, M, D, S, m, g, thrust_min, thrust_max, cos2, out):
    """F_lim into out[0:3], s into out[3] (module doc), for ThrustTiltSet."""
    A_free = np.empty(3)
    A_adm = np.empty(3)
    sd = np.empty(3)
    _blend(e, edot, F, pddot_d, M, D, S, m, A_free, A_adm, sd)
    f0 = np.empty(3)
    d = np.empty(3)
    for i in range(3):
        f0[i] = m * A_free[i] - F[i]
        d[i] = m * (A_adm[i] - A_free[i])
    f0[2] += m * g
    n2 = f0[0] * f0[0] + f0[1] * f0[1] + f0[2] * f0[2]
    inside = thrust_min * thrust_min <= n2 <= thrust_max * thrust_max and f0[2] >= 0.0 and f0[2] * f0[2] >= cos2 * n2
    s = _thrust_tilt_fraction(f0, d, thrust_min, thrust_max, cos2) if inside else 0.0
    _finish(s, A_free, A_adm, pddot_d, M, sd, F, out)


@kernel
def _box_fraction(J_inv, u_lo, u_hi, w0, dw):
    """Largest s in [0, 1] with u_lo <= J_inv (w0 + s dw) <= u_hi; 0 if w0 is outside."""
    s = 1.0
    for k in range(J_inv.shape[0]):
        u0 = 0.0
        du = 0.0
        for j in range(J_inv.shape[1]):
            u0 += J_inv[k, j] * w0[j]
            du += J_inv[k, j] * dw[j]
        if u0 < u_lo[k] or u0 > u_hi[k]:
            return 0.0
        if du > 0.0:
            s = min(s, (u_hi[k] - u0) / du)
        elif du < 0.0:
            s = min(s, (u_lo[k] - u0) / du)
    return max(s, 0.0)


@kernel
def _blend(e, edot, F, pddot_d, M, D, S, m, A_free, A_adm, spring_damper):
    """Fills A_free, A_adm, spring_damper (3 each) of the module doc's blend."""
    for i in range(3):
        spring_damper[i] = D[i] * edot[i] + S[i] * e[i]
        A_adm[i] = pddot_d[i] + (F[i] - spring_damper[i]) / M[i]
        A_free[i] = F[i] / m


@kernel
def _rotor_box_limited_force(e, edot, F, pddot_d, M, D, S, attitude, tau_ext, m, g, inertia, J_inv, u_lo, u_hi,
                             out):
    """F_lim into out[0:3], s into out[3] (module doc), for RotorWrenchSet."""
    A_free = np.empty(3)
    A_adm = np.empty(3)
    sd = np.empty(3)
    _blend(e, edot, F, pddot_d, M, D, S, m, A_free, A_adm, sd)
    # R = Rz(psi) Ry(theta) Rx(phi); the force need in B is R^T f_W.
    cr, sr = math.cos(attitude[0]), math.sin(attitude[0])
    cp, sp = math.cos(attitude[1]), math.sin(attitude[1])
    cy, sy = math.cos(attitude[2]), math.sin(attitude[2])
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
    f0 = np.empty(3)
    df = np.empty(3)
    for i in range(3):
        f0[i] = m * A_free[i] - F[i]
        df[i] = m * (A_adm[i] - A_free[i])
    f0[2] += m * g
    w0 = np.zeros(6)
    dw = np.zeros(6)
    for i in range(3):
        for j in range(3):
            w0[i] += R[j, i] * f0[j]
            dw[i] += R[j, i] * df[j]
    # tau = I w' + w x I w - tau_ext
    w = attitude[9:12]
    Iw = np.zeros(3)
    Iwd = np.zeros(3)
    for i in range(3):
        for j in range(3):
            Iw[i] += inertia[i, j] * w[j]
            Iwd[i] += inertia[i, j] * attitude[12 + j]
    w0[3] = Iwd[0] + w[1] * Iw[2] - w[2] * Iw[1] - tau_ext[0]
    w0[4] = Iwd[1] + w[2] * Iw[0] - w[0] * Iw[2] - tau_ext[1]
    w0[5] = Iwd[2] + w[0] * Iw[1] - w[1] * Iw[0] - tau_ext[2]
    s = _box_fraction(J_inv, u_lo, u_hi, w0, dw)
    _finish(s, A_free, A_adm, pddot_d, M, sd, F, out)


@kernel
def _finish(s, A_free, A_adm, pddot_d, M, spring_damper, F, out):
    for i in range(3):
        out[i] = F[i] if s >= 1.0 else M[i] * (A_free[i] + s * (A_adm[i] - A_free[i]) - pddot_d[i]) + spring_damper[i]
    out[3] = s


class RotorWrenchSet:
    """The body wrenches ``[f_B; tau_B]`` a fully actuated six-rotor vehicle makes with margin (module doc).

    Args:
        params: the vehicle (allocation Jbar, rotor bounds, mass, inertia, gravity); Jbar must be 6 x 6
            and invertible.
        margin: fraction of each rotor's range u_max - u_min kept free at both ends, in [0, 0.5).
    """

    needs_attitude = True

    def __init__(self, params: MultirotorParams, margin: float = 0.1):
        J = allocation_matrix(params)
        if J.shape != (6, 6) or np.linalg.matrix_rank(J) < 6:
            raise ValueError(f"RotorWrenchSet({params.name}): allocation matrix Jbar of shape {J.shape} and "
                             f"rank {np.linalg.matrix_rank(J)}; needs 6 rotors and rank 6 (fully actuated)")
        self.margin = _margin(margin)
        span = params.u_max - params.u_min
        self.u_lo = params.u_min + self.margin * span
        self.u_hi = params.u_max - self.margin * span
        self._J_inv = np.linalg.inv(J)
        self.mass_kg = params.mass_kg
        self.gravity_mps2 = params.gravity_mps2
        self.inertia = params.inertia_matrix

    def rotor_commands(self, wrench_B) -> np.ndarray:
        """``u = Jbar^-1 w`` for one wrench (6,) or a stack (k, 6) [(rad/s)^2]."""
        return np.asarray(wrench_B, dtype=float) @ self._J_inv.T

    def contains(self, wrench_B) -> bool:
        u = self.rotor_commands(wrench_B)
        return bool(np.all(u >= self.u_lo) and np.all(u <= self.u_hi))

    def ray_fraction(self, w0, w1) -> float:
        """Largest s in [0, 1] with ``w0 + s (w1 - w0)`` inside; 0 if ``w0`` itself is outside (each of the
        12 rotor bounds is linear in s)."""
        w0 = np.asarray(w0, dtype=float)
        return float(_box_fraction(self._J_inv, self.u_lo, self.u_hi, w0, np.asarray(w1, dtype=float) - w0))

    def push_fraction(self, f_B, tau_B) -> float:
        """Largest s in [0, 1] such that hovering level against the body push ``s (f_B, tau_B)`` (about the
        centre of mass) needs a wrench ``[m g e3 - s f_B; -s tau_B]`` inside."""
        hover = np.array([0.0, 0.0, self.mass_kg * self.gravity_mps2, 0.0, 0.0, 0.0])
        return self.ray_fraction(hover, hover - np.concatenate([f_B, tau_B]))

    def limited_force(self, e, edot, F, pddot_d, M, D, S, attitude_reference, tau_ext_B) -> np.ndarray:
        """``[F_lim (3), s]`` of the admittance blend (module doc) at the attitude reference (15)."""
        out = np.empty(4)
        _rotor_box_limited_force(e, edot, F, pddot_d, M, D, S, attitude_reference, tau_ext_B, self.mass_kg,
                                 self.gravity_mps2, self.inertia, self._J_inv, self.u_lo, self.u_hi, out)
        return out

    def hover_feasible(self, roll, pitch) -> np.ndarray:
        """Whether hovering at each (roll, pitch) [rad] (arrays of one shape) is inside the set.

        The hover need ``R^T m g e3`` in B does not depend on yaw (R = Rz Ry Rx)."""
        roll, pitch = np.broadcast_arrays(np.asarray(roll, dtype=float), np.asarray(pitch, dtype=float))
        cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
        mg = self.mass_kg * self.gravity_mps2
        w = np.zeros(roll.shape + (6,))
        w[..., 0], w[..., 1], w[..., 2] = -sp * mg, sr * cp * mg, cr * cp * mg
        u = self.rotor_commands(w)
        return np.all((u >= self.u_lo) & (u <= self.u_hi), axis=-1)

    def max_hover_tilt_rad(self, grid: int = 41, iterations: int = 40) -> float:
        """Largest b such that hover is inside the set at every (roll, pitch) of the square [-b, b]^2
        (checked on a ``grid`` x ``grid`` lattice of the square, bisection on b in [0, pi/2)).

        ValueError if hover at zero tilt is already outside (the margin leaves no room for the weight)."""
        if not self.hover_feasible(0.0, 0.0):
            raise ValueError(f"RotorWrenchSet: hovering level needs rotor commands outside "
                             f"[{self.u_lo.min():.4g}, {self.u_hi.max():.4g}] (margin = {self.margin})")
        unit = np.linspace(-1.0, 1.0, grid)
        roll, pitch = np.meshgrid(unit, unit)
        lo, hi = 0.0, 0.5 * math.pi - 1e-3
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.all(self.hover_feasible(mid * roll, mid * pitch)) else (lo, mid)
        return lo


class TiltedHoverSet:
    """The body pushes a parallel-axis vehicle (a quadrotor) resists while hovering, rotor bounds and tilt kept.

    Against a push ``(f_B, tau_B)`` fixed in B (about the centre of mass) the hovering vehicle is in
    equilibrium when its thrust balances weight and push in B, ``|T e3 + f_B| = m g``, so
    ``T = -f_z + sqrt((m g)^2 - f_x^2 - f_y^2)`` at the tilt ``asin(|f_xy| / (m g))``, and its rotors cancel
    the torque: ``u = A^+ [T; -tau_B]`` (A the thrust and torque rows of Jbar, as
    :class:`~drake_hri.control.allocation.RotorAllocation` allocates). A push is inside if that ``u`` lies
    in the rotor box shrunk by ``margin`` and the tilt is at most ``max_tilt_rad``.

    Args:
        params: the vehicle; rank Jbar = 4 with every rotor axis along z_B.
        margin: fraction of each rotor's range kept free at both ends, in [0, 0.5).
        max_tilt_rad: largest equilibrium tilt, in (0, pi/2).
    """

    #: s grid of :meth:`push_fraction`'s scan for the first exit, before its bisection.
    SCAN = 64

    def __init__(self, params: MultirotorParams, margin: float = 0.1, max_tilt_rad: float = 0.35):
        J = allocation_matrix(params)
        if np.linalg.matrix_rank(J) != 4 or not np.allclose(J[:2], 0.0, atol=1e-12 * np.abs(J).max()):
            raise ValueError(f"TiltedHoverSet({params.name}): needs rank Jbar = 4 with every rotor axis along "
                             f"z_B (a quadrotor), got rank {np.linalg.matrix_rank(J)}")
        self.margin = _margin(margin)
        max_tilt_rad = float(max_tilt_rad)
        if not (math.isfinite(max_tilt_rad) and 0.0 < max_tilt_rad < 0.5 * math.pi):
            raise ValueError(f"TiltedHoverSet max_tilt_rad = {max_tilt_rad!r}: must lie in (0, pi/2)")
        self.max_tilt_rad = max_tilt_rad
        span = params.u_max - params.u_min
        self.u_lo = params.u_min + self.margin * span
        self.u_hi = params.u_max - self.margin * span
        self._A_pinv = np.linalg.pinv(J[2:6])
        self.mass_kg = params.mass_kg
        self.gravity_mps2 = params.gravity_mps2
        if not self.contains(np.zeros(3), np.zeros(3)):
            raise ValueError(f"TiltedHoverSet({params.name}): hovering needs rotor commands outside "
                             f"[{self.u_lo.min():.4g}, {self.u_hi.max():.4g}] (margin = {self.margin})")

    def equilibrium(self, f_B, tau_B):
        """(thrust T [N], tilt [rad], rotor commands u [(rad/s)^2]) of hovering against the push; for a
        stack of pushes (k, 3) each a stack; T and u nan where the push's in-plane part is >= m g."""
        f_B, tau_B = np.asarray(f_B, dtype=float), np.asarray(tau_B, dtype=float)
        weight = self.mass_kg * self.gravity_mps2
        in_plane = np.hypot(f_B[..., 0], f_B[..., 1])
        with np.errstate(invalid="ignore"):
            thrust = -f_B[..., 2] + np.sqrt(weight ** 2 - in_plane ** 2)
            tilt = np.arcsin(np.minimum(in_plane / weight, 1.0))
        need = np.concatenate([thrust[..., None], -tau_B], axis=-1)
        return thrust, tilt, need @ self._A_pinv.T

    def _inside(self, f_B, tau_B) -> np.ndarray:
        _, tilt, u = self.equilibrium(f_B, tau_B)
        with np.errstate(invalid="ignore"):
            return (tilt <= self.max_tilt_rad) & np.all((u >= self.u_lo) & (u <= self.u_hi), axis=-1)

    def contains(self, f_B, tau_B) -> bool:
        return bool(self._inside(f_B, tau_B))

    def push_fraction(self, f_B, tau_B, iterations: int = 40) -> float:
        """Largest s in [0, 1] such that every push ``s' (f_B, tau_B)`` with s' <= s is inside: the first
        exit along the ray, from a scan of ``SCAN`` steps and a bisection of the step that leaves (the
        thrust is concave in s, so a rotor's upper bound can hold again beyond its first exit)."""
        f_B, tau_B = np.asarray(f_B, dtype=float), np.asarray(tau_B, dtype=float)
        grid = np.linspace(0.0, 1.0, self.SCAN + 1)
        inside = self._inside(grid[:, None] * f_B, grid[:, None] * tau_B)
        if inside.all():
            return 1.0
        k = int(np.argmin(inside))  # the first s outside; grid[0] = 0 is inside (checked at construction)
        lo, hi = grid[k - 1], grid[k]
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.contains(mid * f_B, mid * tau_B) else (lo, mid)
        return float(lo)


class ThrustTiltSet:
    """World forces with thrust in the rotors' range (with margin) and tilt at most ``max_tilt_rad``.

    Args:
        params: the vehicle (rotor bounds and k_f of every rotor, mass, gravity); the rotor axes are
            taken parallel (thrust = sum k_f u).
        margin: fraction of each rotor's range kept free at both ends, in [0, 0.5).
        max_tilt_rad: largest angle between the force and e3, in (0, pi/2).
    """

    needs_attitude = False

    def __init__(self, params: MultirotorParams, margin: float = 0.1, max_tilt_rad: float = 0.5):
        self.margin = _margin(margin)
        max_tilt_rad = float(max_tilt_rad)
        if not (math.isfinite(max_tilt_rad) and 0.0 < max_tilt_rad < 0.5 * math.pi):
            raise ValueError(f"ThrustTiltSet max_tilt_rad = {max_tilt_rad!r}: must lie in (0, pi/2)")
        k_f = np.array([r.k_f for r in params.rotors])
        span = params.u_max - params.u_min
        self.thrust_min_N = float(k_f @ (params.u_min + self.margin * span))
        self.thrust_max_N = float(k_f @ (params.u_max - self.margin * span))
        self.max_tilt_rad = max_tilt_rad
        self._cos2 = math.cos(max_tilt_rad) ** 2
        self.mass_kg = params.mass_kg
        self.gravity_mps2 = params.gravity_mps2
        if not self.contains(np.array([0.0, 0.0, params.weight_N])):
            raise ValueError(f"ThrustTiltSet({params.name}): hover thrust {params.weight_N:.4g} N is outside "
                             f"[{self.thrust_min_N:.4g}, {self.thrust_max_N:.4g}] N (margin = {self.margin})")

    def contains(self, f_W) -> bool:
        f = np.asarray(f_W, dtype=float)
        n2 = float(f @ f)
        return (self.thrust_min_N ** 2 <= n2 <= self.thrust_max_N ** 2 and f[2] >= 0.0
                and f[2] * f[2] >= self._cos2 * n2)

    def ray_fraction(self, f0, f1) -> float:
        """Largest s in [0, 1] with ``f0 + s (f1 - f0)`` inside; 0 if ``f0`` itself is outside (each
        constraint is a quadratic in s: its first root in (0, 1] bounds s)."""
        f0 = np.asarray(f0, dtype=float)
        if not self.contains(f0):
            return 0.0
        return float(_thrust_tilt_fraction(f0, np.asarray(f1, dtype=float) - f0, self.thrust_min_N,
                                           self.thrust_max_N, self._cos2))

    def limited_force(self, e, edot, F, pddot_d, M, D, S, attitude_reference=None, tau_ext_B=None) -> np.ndarray:
        """``[F_lim (3), s]`` of the admittance blend (module doc)."""
        out = np.empty(4)
        _thrust_tilt_limited_force(e, edot, F, pddot_d, M, D, S, self.mass_kg, self.gravity_mps2,
                                   self.thrust_min_N, self.thrust_max_N, self._cos2, out)
        return out


@kernel
def _torque_first_command(J, J_inv, u_min, u_max, w_center, wrench, u):
    """u (n) of TorquePriorityAllocation (class doc); returns 1.0 if the request was scaled, 0.0 if not,
    -1.0 (writing nothing) for a non-finite request."""
    total = 0.0
    for j in range(6):
        total += wrench[j]
    if not math.isfinite(total):
        return -1.0
    n = J_inv.shape[0]
    inside = True
    for k in range(n):
        acc = 0.0
        for j in range(6):
            acc += J_inv[k, j] * wrench[j]
        u[k] = acc
        if acc < u_min[k] or acc > u_max[k]:
            inside = False
    if inside:
        return 0.0
    torque_kept = np.empty(6)
    for j in range(3):
        torque_kept[j], torque_kept[3 + j] = w_center[j], wrench[3 + j]
    d = np.empty(6)
    if _inside(J_inv, u_min, u_max, torque_kept):
        for j in range(6):
            d[j] = wrench[j] - torque_kept[j]
        s = _box_fraction(J_inv, u_min, u_max, torque_kept, d)
        start = torque_kept
    else:
        for j in range(6):
            d[j] = torque_kept[j] - w_center[j]
        s = _box_fraction(J_inv, u_min, u_max, w_center, d)
        start = w_center
    for k in range(n):
        acc = 0.0
        for j in range(6):
            acc += J_inv[k, j] * (start[j] + s * d[j])
        u[k] = min(max(acc, u_min[k]), u_max[k])
    return 1.0


@kernel
def _inside(J_inv, u_min, u_max, w):
    for k in range(J_inv.shape[0]):
        acc = 0.0
        for j in range(6):
            acc += J_inv[k, j] * w[j]
        if acc < u_min[k] or acc > u_max[k]:
            return False
    return True


class _TorquePriorityCommand(LeafSystem):
    """``rotor_command`` (n) of :class:`TorquePriorityAllocation` from ``wrench_cmd`` (6)."""

    def __init__(self, J, J_inv, u_min, u_max, w_center, name: str):
        super().__init__()
        self._args = (J, J_inv, u_min, u_max, w_center)
        self._name = name
        self.wrench_cmd_input = self.DeclareVectorInputPort("wrench_cmd", 6)
        self.DeclareVectorOutputPort("rotor_command", J.shape[1], self._calc,
                                     prerequisites_of_calc={self.wrench_cmd_input.ticket()})

    def allocate(self, w, u):
        if _torque_first_command(*self._args, w, u) < 0.0:
            raise ValueError(f"TorquePriorityAllocation({self._name}).wrench_cmd = {w}: non-finite entry")

    def _calc(self, context, output):
        self.allocate(self.wrench_cmd_input.Eval(context), output.get_mutable_value())


def add_torque_priority_allocation(builder, prefix: str, params: MultirotorParams) -> AllocationSystems:
    """The systems of :class:`TorquePriorityAllocation` for ``params``, added to ``builder`` (named
    ``<prefix>/<role>``); its ``command`` is the rotor-command system."""
    box = RotorWrenchSet(params, margin=0.0)  # validates Jbar
    J = allocation_matrix(params)
    w_center = J @ (0.5 * (params.u_min + params.u_max))
    name = prefixed(prefix)
    command = builder.AddNamedSystem(name("command"), _TorquePriorityCommand(
        J, box._J_inv, params.u_min, params.u_max, w_center, params.name))
    unclipped = builder.AddNamedSystem(name("unclipped"), MatrixGain(box._J_inv))
    return AllocationSystems(builder, name, [command.wrench_cmd_input, unclipped.get_input_port()],
                             command.get_output_port(), unclipped, J, f"TorquePriorityAllocation({params.name})",
                             params.u_min, params.u_max, box._J_inv, command=command)


class TorquePriorityAllocation(Diagram):
    """Allocation of a fully actuated six-rotor vehicle that saturates the wrench, not each rotor.

    .. pydrake_system::

        name: TorquePriorityAllocation
        input_ports:
        - wrench_cmd
        output_ports:
        - rotor_command
        - produced_wrench_B
        - saturation
        - unclipped_command

    Same ports as :class:`drake_hri.control.allocation.RotorAllocation` (``wrench_cmd`` (6): ``[f_B;
    tau_B]``; ``rotor_command`` (6) [(rad/s)^2]; ``produced_wrench_B`` (6) = Jbar u; ``saturation`` (6):
    +1 / -1 where the request ``Jbar^-1 w`` is above u_max / below u_min, 0 otherwise;
    ``unclipped_command`` (6): the request ``Jbar^-1 w``). A request inside
    the rotor box is allocated exactly, ``u = Jbar^-1 w``. Outside, instead of clipping each rotor (which
    turns a saturated force into a torque error the attitude loop must fight), the force is given up
    first: with ``w_c = Jbar u_c`` the wrench of the box centre, the produced wrench is the point of the
    segment from ``[f_c; tau]`` to the request that is furthest along it inside the box; if even
    ``[f_c; tau]`` is outside, the torque is scaled too, along the segment from ``w_c`` to it
    (:meth:`RotorWrenchSet.ray_fraction`, closed form). All outputs have direct feedthrough and depend
    on the command only: the rotor command is one compiled kernel, ``produced_wrench_B`` Drake's
    ``MatrixGain`` Jbar on it and ``saturation`` the flags of Drake's ``MatrixGain`` Jbar^-1 on the
    request.

    Args:
        params: the vehicle; Jbar 6 x 6 and invertible.
    """

    def __init__(self, params: MultirotorParams):
        super().__init__()
        builder = DiagramBuilder()
        self._systems = add_torque_priority_allocation(builder, "", params)
        export_allocation(self, builder, self._systems)

    def unclipped_command(self, wrench_cmd) -> np.ndarray:
        """``Jbar^-1 w``, the request before saturation."""
        return self._systems.unclipped_command(wrench_cmd)

    def rotor_commands(self, wrench_cmd) -> np.ndarray:
        """The saturated rotor command of one wrench request (class doc)."""
        u = np.empty(6)
        self._systems.command.allocate(np.asarray(wrench_cmd, dtype=float), u)
        return u
