"""Split of the estimated external wrench into disturbance and interaction wrenches (thesis 3.8-3.19).

With N active contact sensors S_1..S_N (points P_i, inward unit normals N_i, activation threshold F_sa, in
the body frame B) the estimated external wrench ``r = [F_ext_B; tau_ext_B]`` (3.6, 3.7; the observer's
force rotated into B) is explained as a disturbance ``Lambda_dis = [F_dis; tau_dis]`` at the centre of
mass plus one interaction wrench ``Lambda_int_i = [F_i; tau_i]`` at each P_i (3.4, 3.8):

    r = Lambda_dis + sum_i [F_i; P_i x F_i + tau_i]                        (3.9, constraint 1)

(the torque a force at P_i causes about the centre of mass is ``P_i x F_i``, the shift of a spatial force
from P_i to the CoM). Among all such splits the QP (3.10)-(3.19) picks the one of least
``w |Lambda_dis|^2 + sum_i |Lambda_int_i|^2`` (3.12, w = 50) subject to

* constraint 2 (3.13)-(3.15): F_i lies along N_i (or, with ``force_direction="horizontal"``, along the
  horizontal projection of N_i in W: a push by a person standing on the ground);
* constraint 3 (3.16), as intended: F_i points *into* the vehicle with magnitude >= F_sa. The printed
  component-wise bound (3.17) ``F_i >= F_sa [cos a, cos b, cos g]`` forbids, for a negative direction
  cosine, exactly the forces along N_i it means to allow (docs/deviations.md);
* constraint 4 (3.18): tau_i has no x_B, y_B components for a quadrotor (under-actuated); with
  ``fully_actuated=True`` (chapter 6) all three components are free.

Implementation. Constraints 2-4 are imposed by the parametrisation ``F_i = f_i N_i`` with the bound
``f_i >= F_sa`` and ``tau_i = [0, 0, t_i]`` (quadrotor) or ``tau_i`` free, so that ``|F_i| = f_i`` and the
cost is exactly (3.12). The decision vector is ``[Lambda_dis (6), f_1, tau_1, ..., f_N, tau_N]``; one
``MathematicalProgram`` per number of active sensors N = 1..n is built at construction (the problem's
statement, solved by OSQP or Clarabel with ``solver="osqp"`` / ``"clarabel"``).

The default ``solver="kkt"`` solves the same program exactly through its KKT conditions. With the
multiplier lambda of constraint 1 and mu_i >= 0 of the bounds, stationarity gives
``Lambda_dis = lambda / (2 w)`` and, for every column c_j of sensor i's [f_i, tau_i] in the CoM wrench
(``c = [N_i; P_i x N_i]`` for f_i, unit torque axes for tau_i), ``z_j = c_j . lambda / 2`` when free, so
constraint 1 becomes the 6x6 positive definite system

    (I / (2 w) + 1/2 sum_free c_j c_j^T) lambda = r - F_sa sum_{f_i at its bound} c_i

with the complementarity conditions ``f_i = c_i . lambda / 2 >= F_sa`` for free bounds and
``mu_i = 2 F_sa - c_i . lambda >= 0`` for bounds held. Which bounds are held is a linear
complementarity problem whose matrix is positive definite (the Schur complement of the cost), so Murty's
least-index principal pivoting (flip the lowest-index sensor that violates its condition, re-solve)
terminates at the unique solution; it starts from the previous update's held set, which usually is the
answer already. The result is the QP's unique minimiser up to rounding; tests check it against the
MathematicalProgram's solve. N = 0 returns the whole wrench as disturbance without a solve. A failed
solve (or a non-finite solution) returns the all-disturbance split and increments the
``solver_failures`` output; it never raises or outputs NaN mid-simulation.
"""

from __future__ import annotations

import dataclasses
import math
import time
import typing

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolverOptions
from pydrake.systems.framework import LeafSystem

from drake_hri.plant import STATE_SIZE
from drake_hri.sensors import ContactSensorLayout
from drake_hri.so3 import rotation_zyx_into
from drake_hri.systems_util import declare_published_state, kernel
from drake_hri.validation import positive

SOLVERS = ("kkt", "osqp", "clarabel")
FORCE_DIRECTIONS = ("body_normal", "horizontal")


@dataclasses.dataclass
class WrenchSplitterParams:
    """Settings of :class:`WrenchSplitter` (thesis sec 3.5.2, table 3.1).

    Args:
        period_s: solve period [s], > 0 (the thesis' estimator step t_step = 8 ms).
        disturbance_weight: w of (3.12) [-], > 0 (thesis: 50 >> 1).
        solver: ``"kkt"`` (the exact active-set solve of the module docstring), ``"osqp"`` or
            ``"clarabel"`` (the MathematicalProgram solved by that solver).
        tolerance: absolute and relative tolerance handed to OSQP or Clarabel [-], in (0, 1e-2]; OSQP
            polishes its solution on the detected active set, which makes it exact far below this
            tolerance. The KKT solve is exact and does not use it.
        solve_time_record: how many of the latest solve durations :meth:`WrenchSplitter.solve_times_s`
            keeps, >= 1 (a ring: memory stays bounded however long the simulation runs).
        force_direction: the direction constraint 2 imposes on each interaction force:
            ``"body_normal"`` (the thesis' (3.13)-(3.15): along N_i in B) or ``"horizontal"`` (along the
            horizontal projection of N_i, in W: a person standing on the ground pushes horizontally, and a
            button reports contact, not direction; with the vehicle tilted by theta, the body normal
            would put |F| sin(theta) of the push on the vertical axis). The two coincide when level.
    """

    period_s: float = 0.008
    disturbance_weight: float = 50.0
    solver: str = "kkt"
    tolerance: float = 1e-5
    force_direction: str = "body_normal"
    solve_time_record: int = 100_000

    def __post_init__(self):
        positive(self.period_s, "WrenchSplitterParams.period_s")
        positive(self.disturbance_weight, "WrenchSplitterParams.disturbance_weight")
        if self.solver not in SOLVERS:
            raise ValueError(f"WrenchSplitterParams.solver = {self.solver!r}: must be one of {SOLVERS}")
        if not (np.isfinite(self.tolerance) and 0 < self.tolerance <= 1e-2):
            raise ValueError(f"WrenchSplitterParams.tolerance = {self.tolerance!r}: must lie in (0, 1e-2]")
        if not (isinstance(self.solve_time_record, int) and self.solve_time_record >= 1):
            raise ValueError(f"WrenchSplitterParams.solve_time_record = {self.solve_time_record!r}: must be an "
                             "integer >= 1")
        if self.force_direction not in FORCE_DIRECTIONS:
            raise ValueError(f"WrenchSplitterParams.force_direction = {self.force_direction!r}: must be one "
                             f"of {FORCE_DIRECTIONS}")


def shift_matrix(p_B) -> np.ndarray:
    """6x6 G with ``[f; tau_CoM] = G [f; tau_P]``: a force f and couple tau_P at point p, seen at the CoM."""
    px, py, pz = p_B
    G = np.eye(6)
    G[3:, :3] = [[0.0, -pz, py], [pz, 0.0, -px], [-py, px, 0.0]]
    return G


@kernel
def _project(R, normals, d_B):
    """Writes into d_B the unit horizontal projections of the normals, in B: N_i rotated into W by R_WB,
    its vertical component dropped, normalised and rotated back (N_i itself where the projection
    vanishes)."""
    for i in range(normals.shape[0]):
        n = normals[i]
        x = R[0, 0] * n[0] + R[0, 1] * n[1] + R[0, 2] * n[2]
        y = R[1, 0] * n[0] + R[1, 1] * n[1] + R[1, 2] * n[2]
        norm = math.hypot(x, y)
        if norm > 1e-6:
            x, y = x / norm, y / norm
            for j in range(3):
                d_B[i, j] = R[0, j] * x + R[1, j] * y
        else:
            for j in range(3):
                d_B[i, j] = n[j]


@kernel
def _prepare(r, x, buttons, normals, horizontal, R, d_B, active):
    """Start of an update: the one finiteness check (-1 when r or x has a non-finite entry), R_WB of x into
    R, the force directions into d_B and the active sensors (buttons > 0.5) into ``active``; returns how
    many are active."""
    total = 0.0
    for i in range(6):
        total += r[i]
    for i in range(12):
        total += x[i]
    if not math.isfinite(total):
        return -1
    rotation_zyx_into(x[3:6], R)
    if horizontal:
        _project(R, normals, d_B)
    else:
        for i in range(normals.shape[0]):
            for j in range(3):
                d_B[i, j] = normals[i, j]
    count = 0
    for i in range(buttons.shape[0]):
        active[i] = buttons[i] > 0.5
        count += active[i]
    return count


@kernel
def _force_column(d_B, positions, i):
    """c_i = [N_i; P_i x N_i]: the CoM wrench of a unit force along d_B[i] at P_i."""
    d, p = d_B[i], positions[i]
    return (d[0], d[1], d[2], p[1] * d[2] - p[2] * d[1], p[2] * d[0] - p[0] * d[2], p[0] * d[1] - p[1] * d[0])


@kernel
def _solve_kkt(r, active, d_B, positions, torque_axes, w, F_sa, held, work, out):
    """The split's QP by its KKT conditions and Murty's least-index pivoting (module docstring).

    ``held`` (n bools) is the set of force bounds held: read as the starting guess, left at the solution.
    Writes Lambda_dis into out[0:6] and each sensor's [F_i; tau_i] into out[12 + 6 i: 18 + 6 i]; returns
    False when the pivoting did not terminate within its bound (2^N + 1 flips) or the result is not
    finite. ``work`` is a (6, 8) scratch: the matrix, the right-hand side and lambda."""
    n = active.shape[0]
    count = 0
    for i in range(n):
        if active[i]:
            count += 1
    M, rhs, lam = work[:, :6], work[:, 6], work[:, 7]
    tol = 1e-12 * (1.0 + F_sa)
    flip = -1
    for _ in range(2 ** count + 1):
        M[:, :] = 0.0
        for a in range(6):
            M[a, a] = 0.5 / w
            rhs[a] = r[a]
        for a in torque_axes:
            M[3 + a, 3 + a] += 0.5 * count
        for i in range(n):
            if not active[i]:
                continue
            c = _force_column(d_B, positions, i)
            if held[i]:
                for a in range(6):
                    rhs[a] -= F_sa * c[a]
            else:
                for a in range(6):
                    for b in range(6):
                        M[a, b] += 0.5 * c[a] * c[b]
        _cholesky_solve(M, rhs, lam)
        flip = -1
        for i in range(n):
            if not active[i]:
                continue
            c = _force_column(d_B, positions, i)
            c_lam = c[0] * lam[0] + c[1] * lam[1] + c[2] * lam[2] + c[3] * lam[3] + c[4] * lam[4] + c[5] * lam[5]
            if (held[i] and 2.0 * F_sa - c_lam < -tol) or (not held[i] and 0.5 * c_lam < F_sa - tol):
                flip = i
                break
        if flip < 0:
            break
        held[flip] = not held[flip]
    if flip >= 0:
        return False
    total = 0.0
    for a in range(6):
        out[a] = lam[a] / (2.0 * w)
        total += out[a]
    for i in range(n):
        block = out[12 + 6 * i: 18 + 6 * i]
        block[:] = 0.0
        if not active[i]:
            continue
        c = _force_column(d_B, positions, i)
        f = F_sa if held[i] else 0.5 * (c[0] * lam[0] + c[1] * lam[1] + c[2] * lam[2] + c[3] * lam[3]
                                        + c[4] * lam[4] + c[5] * lam[5])
        for j in range(3):
            block[j] = f * d_B[i, j]
        for a in torque_axes:
            block[3 + a] = 0.5 * lam[3 + a]
        total += f
    return math.isfinite(total)


@kernel
def _cholesky_solve(M, rhs, x):
    """x = M^-1 rhs for a symmetric positive definite M (its lower triangle is overwritten by L)."""
    n = M.shape[0]
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= M[j, k] * M[j, k]
        d = math.sqrt(d)
        M[j, j] = d
        for i in range(j + 1, n):
            v = M[i, j]
            for k in range(j):
                v -= M[i, k] * M[j, k]
            M[i, j] = v / d
    for i in range(n):
        v = rhs[i]
        for k in range(i):
            v -= M[i, k] * x[k]
        x[i] = v / M[i, i]
    for i in range(n - 1, -1, -1):
        v = x[i]
        for k in range(i + 1, n):
            v -= M[k, i] * x[k]
        x[i] = v / M[i, i]


@kernel
def _publish(r, x, R, out, n):
    """End of an update: from Lambda_dis in out[0:6], writes Lambda_dis in H and the interaction resultant
    r - Lambda_dis (constraint 1, (3.9)) in W and H into ``out`` (the state layout)."""
    cr, sr = math.cos(x[3]), math.sin(x[3])
    cp, sp = math.cos(x[4]), math.sin(x[4])
    # R_HB = R_WH^T R_WB = Ry(theta) Rx(phi).
    H = ((cp, sp * sr, sp * cr), (0.0, cr, -sr), (-sp, cp * sr, cp * cr))
    f_int = (r[0] - out[0], r[1] - out[1], r[2] - out[2])
    t_int = (r[3] - out[3], r[4] - out[4], r[5] - out[5])
    W, Hs = 12 + 6 * n, 18 + 6 * n
    for i in range(3):
        out[6 + i] = H[i][0] * out[0] + H[i][1] * out[1] + H[i][2] * out[2]
        out[9 + i] = out[3 + i]
        out[W + i] = R[i, 0] * f_int[0] + R[i, 1] * f_int[1] + R[i, 2] * f_int[2]
        out[W + 3 + i] = R[i, 0] * t_int[0] + R[i, 1] * t_int[1] + R[i, 2] * t_int[2]
        out[Hs + i] = H[i][0] * f_int[0] + H[i][1] * f_int[1] + H[i][2] * f_int[2]
        out[Hs + 3 + i] = t_int[i]


@dataclasses.dataclass
class _Program:
    """One QP of the split for a fixed number N of active sensors."""

    prog: MathematicalProgram
    equality: typing.Any  # Binding[LinearEqualityConstraint] of (3.9)
    active: tuple  # sensors (0-based) whose coefficients are loaded now


class WrenchSplitter(LeafSystem):
    """Splits the estimated external wrench into disturbance and per-sensor interaction wrenches (3.19).

    .. pydrake_system::

        name: WrenchSplitter
        input_ports:
        - wrench_ext_B
        - buttons
        - x_measured
        output_ports:
        - wrench_dis_B
        - wrench_dis_H
        - wrench_int_sensors_B
        - wrench_int_W
        - F_int_W
        - wrench_int_H
        - solver_failures
        - published_state

    Input ports:

    * ``wrench_ext_B`` (6): ``[F_ext_B (N); tau_ext_B (N m)]``, the observer's estimate (3.7) in B, about
      the centre of mass (``MomentumObserver.wrench_ext_B``).
    * ``buttons`` (n): sensor readings s_1..s_n, > 0.5 means active.
    * ``x_measured`` (12): thesis state; its attitude rotates the results into H and W.

    Output ports (copies of the discrete state, updated every ``period_s``: no direct feedthrough):

    * ``wrench_dis_B`` (6): ``[F_dis_B (N); tau_dis_B (N m)]`` (the disturbance Lambda_dis^B, at the CoM).
    * ``wrench_dis_H`` (6): ``[F_dis_H; tau_dis_B]``, (3.1).
    * ``wrench_int_sensors_B`` (6 n): ``[F_1; tau_1; ...; F_n; tau_n]``, each sensor's Lambda_int_i^B at its
      point, B frame; zeros for inactive sensors.
    * ``wrench_int_W`` (6): the resultant ``[F_int_W (N); tau_int_W (N m, about the CoM)]`` of the
      interaction wrenches in W; ``F_int_W`` (3) its force, the input of (3.20).
    * ``wrench_int_H`` (6): ``[F_int_H; tau_int_B]``, the resultant as the thesis plots it.
    * ``solver_failures`` (1): number of failed solves so far.

    Outside the context the system keeps diagnostics and scratch only: the durations of the latest solves
    (:meth:`solve_times_s`, a bounded ring) and the KKT solve's starting guess of held bounds, which changes
    how many pivots a solve takes, never its result (the QP's minimiser is unique).

    Args:
        layout: the contact sensors (points, normals, F_sa).
        params: WrenchSplitterParams.
        fully_actuated: False (quadrotor): interaction torques about x_B, y_B are zero (3.18); True (fully
            actuated vehicle, chapter 6): all interaction torque components are free.
    """

    def __init__(self, layout: ContactSensorLayout, params: WrenchSplitterParams = None, *,
                 fully_actuated: bool = False):
        super().__init__()
        self._layout = layout
        self._params = params or WrenchSplitterParams()
        self.fully_actuated = bool(fully_actuated)
        n = layout.num_sensors
        self._n = n
        self._torque_axes = [0, 1, 2] if self.fully_actuated else [2]
        self._torque_columns = 3 + np.array(self._torque_axes)
        self._per_sensor = 1 + len(self._torque_axes)
        self._normals = layout.normals
        self._shifts = [shift_matrix(p) for p in layout.positions]
        self._columns = self._sensor_columns(layout.normals)
        self._programs = {N: self._make_program(N) for N in range(1, n + 1)}
        self._solver = ClarabelSolver() if self._params.solver == "clarabel" else OsqpSolver()
        self._options = SolverOptions()
        tol = self._params.tolerance
        sid = self._solver.solver_id()
        if self._params.solver == "clarabel":
            for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
                self._options.SetOption(sid, key, tol)
        else:
            for key, value in (("eps_abs", tol), ("eps_rel", tol), ("max_iter", 20000)):
                self._options.SetOption(sid, key, value)
        self._kkt = self._params.solver == "kkt"
        self._horizontal = self._params.force_direction == "horizontal"
        # The KKT solve's data and scratch (no allocation per update).
        self._positions = np.ascontiguousarray(layout.positions, dtype=float)
        self._normals_array = np.ascontiguousarray(layout.normals, dtype=float)
        self._torque_axes_array = np.array(self._torque_axes, dtype=np.int64)
        self._held = np.zeros(n, dtype=bool)
        self._work = np.zeros((6, 8))
        self._R = np.zeros((3, 3))
        self._d_B = np.zeros((n, 3))
        self._active = np.zeros(n, dtype=bool)
        # Bounded record of solve durations: a ring of the latest ones.
        self._solve_times = np.zeros(self._params.solve_time_record)
        self._solves = 0

        # Discrete state layout.
        self._dis_B, self._dis_H = slice(0, 6), slice(6, 12)
        self._int_sensors = slice(12, 12 + 6 * n)
        self._int_W = slice(12 + 6 * n, 18 + 6 * n)
        self._int_H = slice(18 + 6 * n, 24 + 6 * n)
        self._failures = 24 + 6 * n
        self._state_size = 25 + 6 * n
        self.wrench_ext_input = self.DeclareVectorInputPort("wrench_ext_B", 6)
        self.buttons_input = self.DeclareVectorInputPort("buttons", n)
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self._state, ports = declare_published_state(
            self, np.zeros(self._state_size), self._params.period_s, self._update,
            wrench_dis_B=self._dis_B, wrench_dis_H=self._dis_H, wrench_int_sensors_B=self._int_sensors,
            wrench_int_W=self._int_W, F_int_W=slice(self._int_W.start, self._int_W.start + 3),
            wrench_int_H=self._int_H, solver_failures=slice(self._failures, self._failures + 1))
        (self.wrench_dis_B_output, self.wrench_dis_H_output, self.wrench_int_sensors_B_output,
         self.wrench_int_W_output, self.F_int_W_output, self.wrench_int_H_output, self.solver_failures_output) = ports

    # ---------------------------------------------------------------------------------------------
    @property
    def layout(self) -> ContactSensorLayout:
        return self._layout

    @property
    def splitter_params(self) -> WrenchSplitterParams:
        return self._params

    def solve_times_s(self) -> np.ndarray:
        """Wall-clock durations [s] of the latest ``solve_time_record`` solves, oldest first (diagnostics;
        not part of the context)."""
        size = self._solve_times.size
        if self._solves <= size:
            return self._solve_times[:self._solves].copy()
        start = self._solves % size
        return np.concatenate([self._solve_times[start:], self._solve_times[:start]])

    @property
    def num_solves(self) -> int:
        """Solves so far, including those no longer in :meth:`solve_times_s`."""
        return self._solves

    def _record(self, seconds: float) -> None:
        self._solve_times[self._solves % self._solve_times.size] = seconds
        self._solves += 1

    def _make_program(self, N: int) -> _Program:
        prog = MathematicalProgram()
        dis = prog.NewContinuousVariables(6, "Lambda_dis")
        z = prog.NewContinuousVariables(N * self._per_sensor, "Lambda_int")
        w = self._params.disturbance_weight
        # (3.12): w |Lambda_dis|^2 + sum_i (|F_i|^2 + |tau_i|^2), with |F_i| = f_i.
        prog.AddQuadraticCost(2.0 * w * np.eye(6), np.zeros(6), dis, is_convex=True)
        prog.AddQuadraticCost(2.0 * np.eye(z.size), np.zeros(z.size), z, is_convex=True)
        lower = np.full(z.size, -np.inf)
        lower[::self._per_sensor] = self._layout.activation_threshold_N  # f_i >= F_sa (3.16)
        prog.AddBoundingBoxConstraint(lower, np.full(z.size, np.inf), z)
        active = tuple(range(N))
        equality = prog.AddLinearEqualityConstraint(self._A1(active), np.zeros(6), np.concatenate([dis, z]))
        return _Program(prog=prog, equality=equality, active=active)

    def _sensor_columns(self, directions_B) -> list:
        """Per sensor, the columns of its [f_i, tau_i] in the CoM wrench: [d_i; P_i x d_i] and the torque axes."""
        columns = []
        for G, d in zip(self._shifts, directions_B):
            cols = np.zeros((6, self._per_sensor))
            cols[:, 0] = G[:, :3] @ d
            for k, axis in enumerate(self._torque_axes):
                cols[3 + axis, 1 + k] = 1.0
            columns.append(cols)
        return columns

    def force_directions_B(self, R_WB=None) -> np.ndarray:
        """(n, 3) unit directions of the interaction forces in B at attitude R_WB (constraint 2).

        ``"body_normal"``: the normals N_i. ``"horizontal"``: N_i rotated into W, its vertical component
        dropped, normalised and rotated back (N_i itself where the projection vanishes).
        """
        if not self._horizontal or R_WB is None:
            return self._normals
        d_B = np.empty((self._n, 3))
        _project(np.ascontiguousarray(R_WB, dtype=float), self._normals_array, d_B)
        return d_B

    def _A1(self, active: tuple, columns=None) -> np.ndarray:
        """Constraint-1 matrix of (3.9) in B, ``[I_6, columns of S_1, ..., columns of S_N]``."""
        columns = self._columns if columns is None else columns
        return np.hstack([np.eye(6)] + [columns[i] for i in active])

    def split(self, r_B, active, R_WB=None) -> typing.Tuple[np.ndarray, np.ndarray, bool]:
        """(Lambda_dis_B (6), per-sensor Lambda_int_i^B (n, 6), success) for residual r_B and active sensors.

        ``active`` lists 0-based sensor indices; ``R_WB`` (3x3, the attitude) is needed by the
        ``"horizontal"`` force direction only. On solver failure returns the all-disturbance split and
        False.
        """
        r_B = np.asarray(r_B, dtype=float)
        mask = np.zeros(self._n, dtype=bool)
        mask[list(active)] = True
        out = np.zeros(self._state_size)
        ok = self._solve(r_B, mask, int(mask.sum()), self.force_directions_B(R_WB), out)
        return out[self._dis_B].copy(), out[self._int_sensors].reshape(self._n, 6), ok

    def _solve(self, r_B, mask, count, directions, out) -> bool:
        """Writes Lambda_dis and the per-sensor wrenches (the state layout) into ``out`` for the ``count``
        sensors of ``mask``; False (and the all-disturbance split) on failure. Times the solve."""
        if count == 0:
            out[self._dis_B] = r_B
            out[self._int_sensors] = 0.0
            return True
        t0 = time.perf_counter()
        if self._kkt:
            ok = _solve_kkt(r_B, mask, np.ascontiguousarray(directions), self._positions, self._torque_axes_array,
                            self._params.disturbance_weight, self._layout.activation_threshold_N, self._held,
                            self._work, out)
        else:
            ok = self._solve_program(r_B, tuple(np.flatnonzero(mask)), directions, out)
        self._record(time.perf_counter() - t0)
        if not ok:
            out[self._dis_B] = r_B
            out[self._int_sensors] = 0.0
        return ok

    def _solve_program(self, r_B, active, directions, out) -> bool:
        """The MathematicalProgram of N = len(active) sensors, coefficients updated in place, solved by
        OSQP or Clarabel."""
        program = self._programs[len(active)]
        if self._horizontal:
            # The directions follow the attitude: new coefficients every solve (still no new program).
            program.equality.evaluator().UpdateCoefficients(
                self._A1(active, self._sensor_columns(directions)), r_B)
            program.active = None
        elif program.active != active:
            program.equality.evaluator().UpdateCoefficients(self._A1(active), r_B)
            program.active = active
        else:
            program.equality.evaluator().set_bounds(r_B, r_B)
        try:
            result = self._solver.Solve(program.prog, None, self._options)
            ok = result.is_success()
            z = result.get_x_val() if ok else None
        except RuntimeError:
            ok, z = False, None
        if not ok or not np.all(np.isfinite(z)):
            return False
        out[self._dis_B] = z[:6]
        per_sensor = out[self._int_sensors].reshape(self._n, 6)
        per_sensor[:] = 0.0
        k = self._per_sensor
        for m, i in enumerate(active):
            per_sensor[i, :3] = z[6 + m * k] * directions[i]
            per_sensor[i, self._torque_columns] = z[7 + m * k: 6 + (m + 1) * k]
        return True

    def _update(self, context, discrete_state):
        r_B = self.wrench_ext_input.Eval(context)
        x = self.x_measured_input.Eval(context)
        count = _prepare(r_B, x, self.buttons_input.Eval(context), self._normals_array, self._horizontal, self._R,
                         self._d_B, self._active)
        if count < 0:
            raise ValueError(f"WrenchSplitter: non-finite input wrench_ext_B = {r_B} or x_measured = {x}")
        out = discrete_state.get_mutable_value(self._state)
        ok = self._solve(r_B, self._active, count, self._d_B, out)
        _publish(r_B, x, self._R, out, self._n)
        if not ok:  # the count, which the update's output holds on entry (nothing above writes it)
            out[self._failures] += 1.0
