"""Design tools for the tilted-propeller hexarotor: invertibility maps and tilt-angle optimisation (sec 5.4).

* :func:`tilted_allocation_matrix` -- Jbar(alpha_h, beta_h) of (5.17) for the common tilts of (5.24),
  (5.25) and a :class:`SignPattern`, written once for float and ``AutoDiffXd``;
  :func:`tilted_allocation_matrix_with_gradient` -- its closed-form derivatives (the optimiser's inner loop).
* :func:`determinant_map` -- det Jbar and the condition number over an (alpha_h, beta_h) grid (Fig. 5.6);
  :func:`check_invertible` refuses singular or near-singular tilts before a simulation starts.
* :func:`required_wrenches` -- the body wrench a trajectory needs under exact tracking (the feedforward of
  (5.18) at the reference), :class:`TrajectoryWrenches`; :func:`check_trajectory_feasible` says where and
  why a trajectory needs negative rotor speeds.
* :func:`optimize_tilts` -- (5.26) to (5.29) as a Drake ``MathematicalProgram`` solved with SNOPT (IPOPT as
  fallback or on request), analytic gradients from the closed-form dJbar; :func:`rank_sign_patterns`
  (table 5.1), :func:`objective_landscape` (Fig. 5.8), :class:`RollPitchSinusoidReference` (Fig. 5.7).

Objective: ``int_0^tf ||u(t)|| dt`` with ``u = Jbar^-1 w(t)`` (2-norm of u = omega^2, (rad/s)^2 s),
trapezoidal rule on the trajectory samples. The constraint (5.29) ``omega_i > 0`` is imposed as
``u_i(t_k) >= u_lower`` at every sample (``u_lower = 0`` reproduces (5.29); a positive margin keeps the
rotors away from zero speed so that disturbances and transients remain producible).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
import typing

import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions

from drake_hri.geometry import allocation_matrix, allocation_properties, rotor_positions
from drake_hri.params import MultirotorParams
from drake_hri.trajectories import Reference

#: Default tilt bounds (5.27), (5.28): the open interval (0, pi/2) closed by this margin [rad].
TILT_MARGIN_RAD = 1e-3


# --------------------------------------------------------------------------------------------------
# Sign patterns (5.24), (5.25)
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SignPattern:
    """Per-rotor signs of alpha_i = s_i alpha_h (5.24) and beta_i = t_i beta_h (5.25).

    Args:
        alpha_signs, beta_signs: n entries, each +1 or -1.
    """

    alpha_signs: typing.Tuple[int, ...]
    beta_signs: typing.Tuple[int, ...]

    def __post_init__(self):
        for name in ("alpha_signs", "beta_signs"):
            signs = tuple(int(s) for s in getattr(self, name))
            if len(signs) < 4 or any(s not in (-1, 1) for s in signs):
                raise ValueError(f"SignPattern.{name} = {getattr(self, name)!r}: need >= 4 entries, "
                                 "each +1 or -1")
            object.__setattr__(self, name, signs)
        if len(self.alpha_signs) != len(self.beta_signs):
            raise ValueError(f"SignPattern: {len(self.alpha_signs)} alpha signs but "
                             f"{len(self.beta_signs)} beta signs")

    @property
    def name(self) -> str:
        """``a_<signs>_b_<signs>`` with p = +1, m = -1 for rotors 1 and 2 (the pattern repeats with period 2)."""
        def code(signs):
            return "".join("p" if s > 0 else "m" for s in signs[:2])
        return f"a_{code(self.alpha_signs)}_b_{code(self.beta_signs)}"

    @classmethod
    def configuration_b(cls) -> "SignPattern":
        """The thesis' configuration (b): alpha and beta both alternating, +, -, +, ... (sec 5.4.2)."""
        return cls((1, -1) * 3, (1, -1) * 3)

    @classmethod
    def from_params(cls, params: MultirotorParams) -> "SignPattern":
        """The signs of a vehicle's tilts (zero tilts count as +)."""
        return cls(tuple(1 if r.alpha_rad >= 0 else -1 for r in params.rotors),
                   tuple(1 if r.beta_rad >= 0 else -1 for r in params.rotors))


def symmetric_sign_patterns(num_rotors: int = 6) -> typing.List[SignPattern]:
    """The sign patterns of a hexarotor that keep its 120-degree symmetry (i -> i + 2): period-2 patterns.

    Rotors 1, 3, 5 share one alpha sign and one beta sign, rotors 2, 4, 6 another: 4 x 4 = 16 patterns,
    among them the thesis' configuration (b) ``a_pm_b_pm``.
    """
    if num_rotors != 6:
        raise ValueError(f"num_rotors = {num_rotors}: symmetric sign patterns are defined for 6 rotors")
    pairs = list(itertools.product((1, -1), repeat=2))
    return [SignPattern(a * 3, b * 3) for a in pairs for b in pairs]


def with_pattern(params: MultirotorParams, alpha_h: float, beta_h: float,
                 pattern: SignPattern) -> MultirotorParams:
    """A copy of ``params`` with alpha_i = s_i alpha_h, beta_i = t_i beta_h."""
    _check_pattern(params, pattern)
    return params.with_tilts(np.multiply(pattern.alpha_signs, alpha_h),
                             np.multiply(pattern.beta_signs, beta_h))


def _check_pattern(params, pattern):
    if len(pattern.alpha_signs) != params.num_rotors:
        raise ValueError(f"pattern {pattern.name} has {len(pattern.alpha_signs)} signs, "
                         f"{params.name} has {params.num_rotors} rotors")


# --------------------------------------------------------------------------------------------------
# Jbar(alpha_h, beta_h) for float and AutoDiffXd
# --------------------------------------------------------------------------------------------------
def tilted_allocation_matrix(params: MultirotorParams, alpha_h, beta_h, pattern: SignPattern) -> np.ndarray:
    """Jbar = [F; H] (6 x n) of (5.10), (5.13) for alpha_i = s_i alpha_h, beta_i = t_i beta_h.

    Works for float (returns a float array) and ``AutoDiffXd`` tilts (returns an object array): it is
    :func:`drake_hri.geometry.allocation_matrix` with the pattern's tilts.
    """
    _check_pattern(params, pattern)
    alpha = [sa * alpha_h for sa in pattern.alpha_signs]
    beta = [sb * beta_h for sb in pattern.beta_signs]
    return allocation_matrix(params, alpha, beta)


def tilted_allocation_matrix_with_gradient(params, alpha_h: float, beta_h: float, pattern: SignPattern):
    """(Jbar, dJbar/dalpha_h, dJbar/dbeta_h), each 6 x n, exact (closed-form derivatives, see
    :class:`_TiltedJbar`)."""
    return _TiltedJbar(params, pattern)(float(alpha_h), float(beta_h), with_gradient=True)


class _TiltedJbar:
    """Jbar(alpha_h, beta_h) of one vehicle and sign pattern and its exact partial derivatives, vectorised
    over the rotors (the optimiser's inner loop).

    The rotor axis of (5.2) / (A.9) is ``z_i = Rz(lambda_i) [sin b_i, -sin a_i cos b_i, cos a_i cos b_i]``
    with ``a_i = s_i alpha_h``, ``b_i = t_i beta_h``, and Jbar is linear in the axes: ``F = k_f z_i``
    (5.13), ``H = k_f p_i x z_i + spin_i k_m z_i`` (5.10). The derivative of Jbar is therefore the same
    linear map applied to ``dz_i/dalpha_h = s_i Rz(lambda_i) [0, -cos a cos b, -sin a cos b]`` and
    ``dz_i/dbeta_h = t_i Rz(lambda_i) [cos b, sin a sin b, -cos a sin b]``. Every operation is the one
    :func:`drake_hri.geometry.allocation_matrix` performs on ``AutoDiffXd`` tilts, in the same order, so
    value and derivatives equal forward-mode autodiff to the last bit (tested) at a fraction of its cost.
    """

    def __init__(self, params: MultirotorParams, pattern: SignPattern):
        _check_pattern(params, pattern)
        rotors = params.rotors
        self.cos_l = np.array([math.cos(r.arm_angle_rad) for r in rotors])
        self.sin_l = np.array([math.sin(r.arm_angle_rad) for r in rotors])
        self.p = rotor_positions(params).T  # 3 x n
        self.k_f = np.array([r.k_f for r in rotors])
        self.drag = np.array([r.spin * r.k_m for r in rotors])
        self.s = np.array(pattern.alpha_signs, dtype=float)
        self.t = np.array(pattern.beta_signs, dtype=float)

    def _linear_map(self, lx, ly, lz):
        """Jbar of the axes Rz(lambda_i) [lx, ly, lz] (each (..., n)): (5.13) over (5.10), as 6 x (..., n)."""
        x = self.cos_l * lx - self.sin_l * ly
        y = self.sin_l * lx + self.cos_l * ly
        p0, p1, p2 = self.p
        return np.stack([x * self.k_f, y * self.k_f, lz * self.k_f,
                         (p1 * lz - p2 * y) * self.k_f + x * self.drag,
                         (p2 * x - p0 * lz) * self.k_f + y * self.drag,
                         (p0 * y - p1 * x) * self.k_f + lz * self.drag])

    def __call__(self, alpha_h: float, beta_h: float, with_gradient: bool = False):
        """Jbar (6 x n), or (Jbar, dJbar/dalpha_h, dJbar/dbeta_h) with ``with_gradient``."""
        a, b = self.s * alpha_h, self.t * beta_h
        sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
        if not with_gradient:
            return self._linear_map(sb, -sa * cb, ca * cb)
        dsb = self.t * -sb  # d cos(b_i) / d beta_h
        lx = np.stack([sb, 0.0 * sb, self.t * cb])
        ly = np.stack([-sa * cb, -(self.s * ca) * cb, -sa * dsb])
        lz = np.stack([ca * cb, (self.s * -sa) * cb, ca * dsb])
        J = self._linear_map(lx, ly, lz)  # 6 x 3 x n
        return J[:, 0], J[:, 1], J[:, 2]


# --------------------------------------------------------------------------------------------------
# Invertibility (sec 5.4.1, Fig. 5.6)
# --------------------------------------------------------------------------------------------------
def determinant_map(params: MultirotorParams, pattern: SignPattern, alphas_rad, betas_rad):
    """det Jbar and the condition number over a grid (Fig. 5.6).

    Returns:
        (det, cond): arrays of shape (len(alphas), len(betas)); det in the units of Jbar's entries
        ((N)^3 (N m)^3 per ((rad/s)^2)^6), cond of Jbar with the torque rows divided by the mean arm length
        (as :func:`drake_hri.geometry.allocation_properties`), inf where singular.
    """
    alphas = np.asarray(alphas_rad, dtype=float)
    betas = np.asarray(betas_rad, dtype=float)
    arm = np.mean([r.arm_length_m for r in params.rotors])
    det = np.empty((len(alphas), len(betas)))
    cond = np.empty_like(det)
    for i, a in enumerate(alphas):
        for j, b in enumerate(betas):
            J = tilted_allocation_matrix(params, a, b, pattern)
            det[i, j] = np.linalg.det(J)
            s = np.linalg.svd(np.vstack([J[:3], J[3:] / arm]), compute_uv=False)
            cond[i, j] = s[0] / s[-1] if s[-1] > 1e-12 * s[0] else np.inf
    return det, cond


def check_invertible(params: MultirotorParams, *, max_condition_number: float = 1e3) -> None:
    """Refuses tilts whose Jbar is singular (rank < 6) or near-singular (condition number too large).

    Raises:
        ValueError naming the vehicle, the rank and the condition number.
    """
    if not max_condition_number > 1:
        raise ValueError(f"max_condition_number = {max_condition_number!r}: must be > 1")
    props = allocation_properties(params)
    tilts = [(round(math.degrees(r.alpha_rad), 3), round(math.degrees(r.beta_rad), 3)) for r in params.rotors]
    if props.rank < 6:
        raise ValueError(
            f"{params.name}: Jbar has rank {props.rank} < 6 with (alpha_i, beta_i) = {tilts} deg; the "
            "vehicle is not fully actuated and (5.18) has no inverse. Choose tilts away from the zeros of "
            "det Jbar (design.determinant_map)")
    if props.condition_number > max_condition_number:
        raise ValueError(
            f"{params.name}: Jbar is near-singular (rank {props.rank}, condition number "
            f"{props.condition_number:.3g} > {max_condition_number:.3g}) with (alpha_i, beta_i) = {tilts} "
            "deg")


# --------------------------------------------------------------------------------------------------
# Trajectory -> required wrench
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class TrajectoryWrenches:
    """Body wrenches ``w_k = [f_B; tau_B]`` (N, N m, frame B) a vehicle needs at times ``t_s`` (N,) [s]."""

    t_s: np.ndarray
    wrench_B: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.t_s, dtype=float)
        w = np.asarray(self.wrench_B, dtype=float)
        if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
            raise ValueError(f"TrajectoryWrenches.t_s: need >= 2 strictly increasing times, got {t}")
        if w.shape != (len(t), 6) or not np.all(np.isfinite(w)):
            raise ValueError(f"TrajectoryWrenches.wrench_B: need a finite ({len(t)}, 6) array, "
                             f"got shape {w.shape}")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "wrench_B", w)

    @property
    def weights(self) -> np.ndarray:
        """Trapezoidal quadrature weights [s]."""
        dt = np.diff(self.t_s)
        return np.concatenate([[dt[0]], dt[:-1] + dt[1:], [dt[-1]]]) / 2


def required_wrenches(params: MultirotorParams, reference: Reference, t_samples,
                      external_wrench=None) -> TrajectoryWrenches:
    """The body wrench of (5.18) at the reference (zero tracking error), sampled at ``t_samples``.

    ``f_B = m R_d^T (pddot_d + g e3) - R_d^T f_ext_W`` and ``tau_B = I wdot_d + w_d x I w_d - tau_ext_B``
    (the rotors must also cancel a known external wrench). ``external_wrench(t)`` returns ``[f_W; tau_B]``
    (6) or is None.
    """
    t_samples = np.asarray(t_samples, dtype=float)
    I = params.inertia_matrix
    g = np.array([0.0, 0.0, params.gravity_mps2])
    rows = []
    for t in t_samples:
        R_T = reference.rotation(t).inverse()
        att = reference.attitude(t)
        w_d, wdot_d = att[3], att[4]
        f_W = params.mass_kg * (reference.position(t)[2] + g)
        tau_B = I @ wdot_d + np.cross(w_d, I @ w_d)
        if external_wrench is not None:
            ext = np.asarray(external_wrench(t), dtype=float)
            f_W, tau_B = f_W - ext[:3], tau_B - ext[3:]
        rows.append(np.concatenate([R_T.multiply(f_W), tau_B]))
    return TrajectoryWrenches(t_samples, np.array(rows))


def rotor_commands_along(params: MultirotorParams, samples: TrajectoryWrenches) -> np.ndarray:
    """u(t_k) = Jbar^-1 w_k (N x n) [(rad/s)^2] for a fully actuated ``params``."""
    check_invertible(params)
    return np.linalg.solve(allocation_matrix(params), samples.wrench_B.T).T


def check_trajectory_feasible(params: MultirotorParams, samples: TrajectoryWrenches,
                              u_lower: float = 0.0) -> np.ndarray:
    """u along the trajectory, or ValueError saying which rotors need u < u_lower, when, and by how much."""
    U = rotor_commands_along(params, samples)
    bad = U < u_lower
    if np.any(bad):
        lines = []
        for i in np.flatnonzero(bad.any(axis=0)):
            k = int(np.argmin(U[:, i]))
            times = samples.t_s[bad[:, i]]
            lines.append(f"rotor {i + 1} needs u = {U[k, i]:.4g} (rad/s)^2 at t = {samples.t_s[k]:.3f} s "
                         f"(u < {u_lower:g} during {times[0]:.3f}..{times[-1]:.3f} s)")
        raise ValueError(
            f"{params.name}: trajectory infeasible with non-negative rotor speeds (5.29): "
            + "; ".join(lines) + ". The body wrench there lies outside the cone Jbar u >= 0 spans: "
            "choose other tilts (design.optimize_tilts) or a gentler trajectory")
    return U


# --------------------------------------------------------------------------------------------------
# The effort objective and its exact gradient
# --------------------------------------------------------------------------------------------------
class _Effort:
    """u_k(alpha_h, beta_h) = Jbar^-1 w_k and int ||u|| dt, with gradients, for one sign pattern.

    The last point evaluated with gradients is kept: SNOPT asks for the cost and the constraints (5.29) at
    the same point, and both need the same U and dU.
    """

    def __init__(self, params, samples: TrajectoryWrenches, pattern: SignPattern):
        self.params, self.samples, self.pattern = params, samples, pattern
        self.jbar = _TiltedJbar(params, pattern)
        self.weights = samples.weights
        self.W = samples.wrench_B.T  # 6 x N
        self._last = (None, None)

    def commands(self, alpha_h, beta_h, with_gradient=False):
        """U (n x N), and dU/dalpha, dU/dbeta when asked; None if Jbar is singular there."""
        key = (float(alpha_h), float(beta_h), with_gradient)
        if self._last[0] == key:
            return self._last[1]
        out = self.jbar(key[0], key[1], with_gradient)
        J = out[0] if with_gradient else out
        if np.linalg.cond(J) > 1e12:
            result = None
        else:
            U = np.linalg.solve(J, self.W)
            if with_gradient:
                dU = -np.linalg.solve(J, np.stack([out[1] @ U, out[2] @ U]))
                result = (U, dU[0], dU[1])
            else:
                result = U
        self._last = (key, result)
        return result

    def value(self, U) -> float:
        """int ||u|| dt (trapezoidal) of the commands U (n x N)."""
        return float(self.weights @ np.linalg.norm(U, axis=0))

    def objective(self, alpha_h, beta_h, with_gradient=False):
        out = self.commands(alpha_h, beta_h, with_gradient)
        if out is None:
            return (np.inf, np.zeros(2)) if with_gradient else np.inf
        U = out[0] if with_gradient else out
        norms = np.linalg.norm(U, axis=0)
        value = float(self.weights @ norms)
        if not with_gradient:
            return value
        grad = np.array([self.weights @ (np.sum(U * dU, axis=0) / norms) for dU in out[1:]])
        return value, grad

    def grid_commands(self, alphas, betas):
        """U at every (alpha, beta) of the grid alphas x betas, alpha-major: a list, None where singular.

        One batched Jbar, condition number and solve over the grid (numpy's stacked linalg runs the same
        LAPACK routine per matrix, so every U equals :meth:`commands` at that point).
        """
        A, B = np.meshgrid(np.asarray(alphas, float), np.asarray(betas, float), indexing="ij")
        J = np.moveaxis(self.jbar(A.reshape(-1, 1), B.reshape(-1, 1)), 0, 1)  # G x 6 x n
        regular = np.linalg.cond(J) <= 1e12
        out = [None] * len(J)
        for g, U in zip(np.flatnonzero(regular), np.linalg.solve(J[regular], self.W)):
            out[g] = U
        return out


def _autodiff_wrap(x, value_and_gradient):
    """Evaluate f(x) for float or AutoDiffXd x, chaining df/dx into x's derivatives."""
    if x.dtype != object:
        return np.atleast_1d(value_and_gradient(x[0], x[1])[0])
    value, grad = value_and_gradient(x[0].value(), x[1].value())  # grad: (m, 2)
    dx = ExtractGradient(x)  # (2, k)
    return InitializeAutoDiff(np.atleast_1d(value).reshape(-1, 1),
                              np.atleast_2d(grad) @ dx).reshape(-1)


@dataclasses.dataclass(frozen=True)
class TiltOptimizationResult:
    """Optimal common tilts of one sign pattern (5.26)-(5.29).

    Attributes:
        pattern: the sign pattern.
        alpha_rad, beta_rad: alpha_h*, beta_h* (nan when infeasible).
        objective: int ||u|| dt [(rad/s)^2 s] at the optimum (inf when infeasible).
        feasible: a point meeting (5.27)-(5.29) was found.
        solver: name of the solver that returned the result.
        min_rotor_command, max_rotor_command: min / max over samples and rotors of u at the optimum
            [(rad/s)^2].
        wall_time_s: wall time of the solve.
        message: the solver's status, or why the pattern is infeasible.
    """

    pattern: SignPattern
    alpha_rad: float
    beta_rad: float
    objective: float
    feasible: bool
    solver: str
    min_rotor_command: float
    max_rotor_command: float
    wall_time_s: float
    message: str = ""


def optimize_tilts(params: MultirotorParams, samples: TrajectoryWrenches,
                   pattern: typing.Optional[SignPattern] = None, *, solver: str = "snopt",
                   initial_guess: typing.Optional[typing.Tuple[float, float]] = None,
                   u_lower: float = 0.0, u_upper: typing.Optional[float] = None,
                   tilt_bounds_rad=(TILT_MARGIN_RAD, math.pi / 2 - TILT_MARGIN_RAD),
                   grid_size: int = 12) -> TiltOptimizationResult:
    """Minimise int ||u|| dt over (alpha_h, beta_h) subject to (5.27)-(5.29) with MathematicalProgram.

    The program has two decision variables, the bounds (5.27), (5.28) as a bounding box, the cost (5.26) and
    the constraints ``u_i(t_k) / u_ref >= u_lower / u_ref`` (5.29) as generic autodiff-evaluated functions
    with analytic gradients (``du/dalpha = -Jbar^-1 (dJbar/dalpha) u``). Both are scaled by the hover
    command ``u_ref`` of the vertical vehicle so that the solver sees numbers of order one.

    Without ``initial_guess`` the solver starts from the best feasible point of a ``grid_size`` x
    ``grid_size`` grid; when no grid point is feasible it starts from the point of least violation and the
    pattern is reported infeasible unless the solver finds a feasible point.

    Args:
        solver: "snopt" (falls back to IPOPT when SNOPT is unavailable or fails) or "ipopt".
        u_lower: lower bound of every u_i(t_k) [(rad/s)^2] ((5.29): 0).
        u_upper: upper bound [(rad/s)^2]; None (default) uses the vehicle's smallest rotor ``u_max`` (a
            real rotor's top speed, which the thesis does not state but a feasible design must respect);
            ``math.inf`` drops it.
    """
    pattern = pattern or SignPattern.from_params(params)
    _check_pattern(params, pattern)
    if solver not in ("snopt", "ipopt"):
        raise ValueError(f"solver = {solver!r}: must be 'snopt' or 'ipopt'")
    lo, hi = (float(v) for v in tilt_bounds_rad)
    if not 0 <= lo < hi <= math.pi / 2:
        raise ValueError(f"tilt_bounds_rad = {tilt_bounds_rad!r}: need 0 <= lo < hi <= pi/2")
    u_upper = float(np.min(params.u_max)) if u_upper is None else float(u_upper)
    if not u_upper > u_lower:
        raise ValueError(f"u_upper = {u_upper!r}: must be > u_lower = {u_lower!r}")
    effort = _Effort(params, samples, pattern)
    u_ref = params.weight_N / sum(r.k_f for r in params.rotors)
    t_ref = samples.t_s[-1] - samples.t_s[0]
    cost_scale = 1.0 / (u_ref * math.sqrt(params.num_rotors) * t_ref)
    start_time = time.perf_counter()

    if initial_guess is None:
        grid = np.linspace(lo, hi, grid_size + 2)[1:-1]
        best = None
        points = itertools.product(grid, grid)
        for (a, b), U in zip(points, effort.grid_commands(grid, grid)):
            if U is None:
                continue
            violation = max(0.0, u_lower - U.min(), U.max() - u_upper)
            key = (violation, effort.value(U))
            if best is None or key < best[0]:
                best = (key, (a, b))
        initial_guess = best[1]
        grid_feasible = best[0][0] == 0.0
    else:
        grid_feasible = True

    def cost(a, b):
        value, grad = effort.objective(a, b, with_gradient=True)
        return value * cost_scale, grad * cost_scale

    def constraint(a, b):
        out = effort.commands(a, b, with_gradient=True)
        if out is None:
            m = params.num_rotors * len(samples.t_s)
            return np.full(m, -1e3), np.zeros((m, 2))
        U, dUa, dUb = out
        return U.reshape(-1) / u_ref, np.column_stack([dUa.reshape(-1), dUb.reshape(-1)]) / u_ref

    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "tilt")
    prog.AddBoundingBoxConstraint([lo, lo], [hi, hi], x)
    prog.AddCost(lambda v: _autodiff_wrap(v, cost)[0], vars=x)
    m = params.num_rotors * len(samples.t_s)
    prog.AddConstraint(lambda v: _autodiff_wrap(v, constraint), lb=np.full(m, u_lower / u_ref),
                       ub=np.full(m, u_upper / u_ref), vars=x, description="rotor_speed_bounds")
    order = [SnoptSolver(), IpoptSolver()] if solver == "snopt" else [IpoptSolver()]
    result = None
    for s in order:
        if not s.available() or not s.enabled():
            continue
        options = SolverOptions()
        if s.solver_id() == IpoptSolver.id():
            options.SetOption(IpoptSolver.id(), "tol", 1e-10)
            options.SetOption(IpoptSolver.id(), "print_level", 0)
        else:
            options.SetOption(SnoptSolver.id(), "Major optimality tolerance", 1e-9)
            options.SetOption(SnoptSolver.id(), "Major feasibility tolerance", 1e-9)
        result = s.Solve(prog, np.asarray(initial_guess, dtype=float), options)
        if result.is_success():
            break
    wall = time.perf_counter() - start_time
    name = result.get_solver_id().name() if result is not None else "none"
    if result is None or not result.is_success():
        status = "no solver available" if result is None else str(result.get_solution_result())
        if not grid_feasible:
            status += (f"; no point of a {grid_size}x{grid_size} grid has all u in "
                       f"[{u_lower:g}, {u_upper:g}]")
        return TiltOptimizationResult(pattern, math.nan, math.nan, math.inf, False, name, math.nan, math.nan,
                                      wall,
                                      f"infeasible: {status}")
    a, b = (float(v) for v in result.GetSolution(x))
    U = effort.commands(a, b)
    return TiltOptimizationResult(pattern, a, b, effort.objective(a, b), True, name, float(U.min()),
                                  float(U.max()), wall,
                                  str(result.get_solution_result()))


def rank_sign_patterns(params: MultirotorParams, samples: TrajectoryWrenches,
                       patterns: typing.Optional[typing.Sequence[SignPattern]] = None,
                       **kwargs) -> typing.List[TiltOptimizationResult]:
    """Optimises every pattern (default: :func:`symmetric_sign_patterns`); feasible ones first, by objective."""
    patterns = symmetric_sign_patterns(params.num_rotors) if patterns is None else patterns
    results = [optimize_tilts(params, samples, p, **kwargs) for p in patterns]
    return sorted(results, key=lambda r: (not r.feasible, r.objective))


def objective_landscape(params: MultirotorParams, samples: TrajectoryWrenches, pattern: SignPattern,
                        alphas_rad, betas_rad, u_lower: float = 0.0):
    """int ||u|| dt over a grid (Fig. 5.8): (objective, feasible) arrays of shape (len(alphas), len(betas)).

    ``feasible[i, j]`` is False where some rotor needs u < u_lower (or Jbar is singular).
    """
    effort = _Effort(params, samples, pattern)
    obj = np.full((len(alphas_rad), len(betas_rad)), np.inf)
    feasible = np.zeros(obj.shape, dtype=bool)
    for g, U in enumerate(effort.grid_commands(alphas_rad, betas_rad)):
        if U is not None:
            obj.flat[g] = effort.value(U)
            feasible.flat[g] = U.min() >= u_lower
    return obj, feasible


# --------------------------------------------------------------------------------------------------
# The Fig. 5.7 trajectory
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class RollPitchSinusoidReference(Reference):
    """Hover at ``p`` with roll = pitch = A sin(2 pi t / T), yaw 0 (ZYX), the trajectory of Fig. 5.7(a).

    Args:
        amplitude_rad: A [rad] (>= 0, < pi/2).
        period_s: T [s] (> 0).
        p: hover position [m, W].
    """

    amplitude_rad: float
    period_s: float
    p: typing.Tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not 0 <= self.amplitude_rad < math.pi / 2:
            raise ValueError(f"RollPitchSinusoidReference.amplitude_rad = {self.amplitude_rad!r}: "
                             "must lie in [0, pi/2)")
        if not self.period_s > 0:
            raise ValueError(f"RollPitchSinusoidReference.period_s = {self.period_s!r}: must be > 0")

    def position(self, t):
        return np.vstack([np.asarray(self.p, dtype=float), np.zeros((4, 3))])

    def euler_angles(self, t):
        w = 2 * math.pi / self.period_s
        A = self.amplitude_rad
        rows = [A * math.sin(w * t), A * w * math.cos(w * t), -A * w * w * math.sin(w * t)]
        return np.array([[r, r, 0.0] for r in rows])
