"""What a multirotor's rotors can produce, for limiting an interaction admittance (beyond the thesis).

An admittance reference ``p_a`` asks the tracking controller for the world force

    f_W = m (p_a'' + g e3) - F_ext_hat                                       (Newton, the estimate F_ext_hat)

and, for a fully actuated vehicle following an attitude reference ``(R_a, w_a, w_a')``, the body torque

    tau_B = I w_a' + w_a x I w_a - tau_ext_hat.

A set here answers one question in closed form, once per estimator tick: along the segment from a need
``w0`` that is inside the set to a proposed need ``w1``, which fraction ``s in [0, 1]`` stays inside
(:meth:`ray_fraction`). :class:`drake_hri.admittance.Admittance` uses it to blend its own reference
acceleration with the acceleration that needs hover only (the vehicle yielding to the estimated push like a
free body), keeping the largest admissible share of the admittance.

* :class:`RotorWrenchSet` (fully actuated, n = 6 rotors, rank Jbar = 6): the body wrenches
  ``Jbar u`` with ``u`` in ``[u_min + margin (u_max - u_min), u_max - margin (u_max - u_min)]^6`` -- the
  polytope ``Jbar [u_min, u_max]^n`` shrunk by the margin left to the feedback. With Jbar square, ``u =
  Jbar^-1 w`` is affine along the segment and each of the 12 rotor bounds gives one bound on s.
* :class:`ThrustTiltSet` (any multirotor flown through thrust and attitude, e.g. a quadrotor): the world
  forces whose magnitude lies in ``[n k_f u_lo, n k_f u_hi]`` (the same margin on the rotor range; it also
  leaves the torque share of the rotors to the attitude loop) and whose tilt from e3 is at most
  ``max_tilt_rad``. Along a segment, each of the three constraints is a quadratic in s.
"""

from __future__ import annotations

import math

import numpy as np

from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams
from drake_hri.so3 import euler_matrix


def _margin(value) -> float:
    value = float(value)
    if not (math.isfinite(value) and 0.0 <= value < 0.5):
        raise ValueError(f"margin = {value!r}: must lie in [0, 0.5) (the fraction of the rotor range "
                         "u_max - u_min kept free at each end)")
    return value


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
    roots = [r for r in ((q / a), (c / q if q != 0.0 else math.inf)) if r > 0.0]
    return min([1.0] + roots)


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
        """Largest s in [0, 1] with ``w0 + s (w1 - w0)`` inside; 0 if ``w0`` itself is outside."""
        u0 = self._J_inv @ w0
        du = self._J_inv @ w1 - u0
        if np.any(u0 < self.u_lo) or np.any(u0 > self.u_hi):
            return 0.0
        s = 1.0
        for k in range(6):  # 12 bounds, each linear in s
            if du[k] > 0.0:
                s = min(s, (self.u_hi[k] - u0[k]) / du[k])
            elif du[k] < 0.0:
                s = min(s, (self.u_lo[k] - u0[k]) / du[k])
        return max(s, 0.0)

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

    def segment(self, accel0_W, accel1_W, F_ext_W, attitude_reference, tau_ext_B):
        """The body wrenches (6,), (6,) that following reference accelerations ``accel0_W`` and
        ``accel1_W`` (3, W) at the attitude reference (15: rpy, rpy', rpy'', w, w') need against the
        estimated external wrench (module doc); the torque need is the same for both."""
        R_T = euler_matrix(attitude_reference[0:3]).T
        m = self.mass_kg
        f_W = m * accel0_W - F_ext_W
        f_W[2] += m * self.gravity_mps2
        w, w_dot = attitude_reference[9:12], attitude_reference[12:15]
        tau = self.inertia @ w_dot + np.cross(w, self.inertia @ w) - tau_ext_B
        w0 = np.concatenate([R_T @ f_W, tau])
        w1 = w0.copy()
        w1[:3] += R_T @ (m * (accel1_W - accel0_W))
        return w0, w1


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
        """Largest s in [0, 1] with ``f0 + s (f1 - f0)`` inside; 0 if ``f0`` itself is outside."""
        if not self.contains(f0):
            return 0.0
        d = f1 - f0
        dd, fd, ff = float(d @ d), float(f0 @ d), float(f0 @ f0)
        s = _first_exit(-dd, -2.0 * fd, self.thrust_max_N ** 2 - ff)          # |f| <= thrust_max
        if self.thrust_min_N > 0.0:
            s = min(s, _first_exit(dd, 2.0 * fd, ff - self.thrust_min_N ** 2))  # |f| >= thrust_min
        c2 = self._cos2                                                       # f_z^2 >= cos^2 |f|^2
        s = min(s, _first_exit(d[2] * d[2] - c2 * dd, 2.0 * (f0[2] * d[2] - c2 * fd),
                               f0[2] * f0[2] - c2 * ff))
        return s

    def segment(self, accel0_W, accel1_W, F_ext_W, attitude_reference=None, tau_ext_B=None):
        """The world forces (3,), (3,) that following reference accelerations ``accel0_W`` and
        ``accel1_W`` (3, W) need against the estimated external force (module doc)."""
        m = self.mass_kg
        f0 = m * accel0_W - F_ext_W
        f0[2] += m * self.gravity_mps2
        return f0, f0 + m * (accel1_W - accel0_W)
