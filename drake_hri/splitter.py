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
cost is exactly (3.12). The decision vector is ``[Lambda_dis (6), f_1, tau_1, ..., f_N, tau_N]``. One
``MathematicalProgram`` per number of active sensors N = 1..n is built at construction; at each update only
the coefficients of constraint 1 (when the active set changed) and its bounds ``r`` are changed in place,
and a fixed ``OsqpSolver`` (with solution polishing, which returns the exact active set) or
``ClarabelSolver`` solves it. N = 0 returns the whole wrench as disturbance without calling a solver. A
failed solve (or a non-finite solution) returns the all-disturbance split and increments the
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

from drake_hri.plant import RPY, STATE_SIZE
from drake_hri.sensors import ContactSensorLayout
from drake_hri.so3 import euler_matrix
from drake_hri.validation import positive

SOLVERS = ("osqp", "clarabel")
FORCE_DIRECTIONS = ("body_normal", "horizontal")


@dataclasses.dataclass
class WrenchSplitterParams:
    """Settings of :class:`WrenchSplitter` (thesis sec 3.5.2, table 3.1).

    Args:
        period_s: solve period [s], > 0 (the thesis' estimator step t_step = 8 ms).
        disturbance_weight: w of (3.12) [-], > 0 (thesis: 50 >> 1).
        solver: ``"osqp"`` or ``"clarabel"``.
        tolerance: absolute and relative tolerance handed to the solver [-], in (0, 1e-2]; OSQP polishes
            its solution on the detected active set, which makes it exact far below this tolerance.
        force_direction: the direction constraint 2 imposes on each interaction force:
            ``"body_normal"`` (the thesis' (3.13)-(3.15): along N_i in B) or ``"horizontal"`` (along the
            horizontal projection of N_i, in W: a person standing on the ground pushes horizontally, and a
            button reports contact, not direction; with the vehicle tilted by theta, the body normal
            would put |F| sin(theta) of the push on the vertical axis). The two coincide when level.
    """

    period_s: float = 0.008
    disturbance_weight: float = 50.0
    solver: str = "osqp"
    tolerance: float = 1e-5
    force_direction: str = "body_normal"

    def __post_init__(self):
        positive(self.period_s, "WrenchSplitterParams.period_s")
        positive(self.disturbance_weight, "WrenchSplitterParams.disturbance_weight")
        if self.solver not in SOLVERS:
            raise ValueError(f"WrenchSplitterParams.solver = {self.solver!r}: must be one of {SOLVERS}")
        if not (np.isfinite(self.tolerance) and 0 < self.tolerance <= 1e-2):
            raise ValueError(f"WrenchSplitterParams.tolerance = {self.tolerance!r}: must lie in (0, 1e-2]")
        if self.force_direction not in FORCE_DIRECTIONS:
            raise ValueError(f"WrenchSplitterParams.force_direction = {self.force_direction!r}: must be one "
                             f"of {FORCE_DIRECTIONS}")


def shift_matrix(p_B) -> np.ndarray:
    """6x6 G with ``[f; tau_CoM] = G [f; tau_P]``: a force f and couple tau_P at point p, seen at the CoM."""
    px, py, pz = p_B
    G = np.eye(6)
    G[3:, :3] = [[0.0, -pz, py], [pz, 0.0, -px], [-py, px, 0.0]]
    return G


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
        - wrench_int_H
        - solver_failures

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
      interaction wrenches in W (the input of (3.20)).
    * ``wrench_int_H`` (6): ``[F_int_H; tau_int_B]``, the resultant as the thesis plots it.
    * ``solver_failures`` (1): number of failed solves so far.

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
        self._solver = OsqpSolver() if self._params.solver == "osqp" else ClarabelSolver()
        self._options = SolverOptions()
        tol = self._params.tolerance
        sid = self._solver.solver_id()
        if self._params.solver == "osqp":
            for key, value in (("eps_abs", tol), ("eps_rel", tol), ("max_iter", 20000)):
                self._options.SetOption(sid, key, value)
        else:
            for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
                self._options.SetOption(sid, key, tol)
        self._solve_times: typing.List[float] = []

        # Discrete state layout.
        self._dis_B, self._dis_H = slice(0, 6), slice(6, 12)
        self._int_sensors = slice(12, 12 + 6 * n)
        self._int_W = slice(12 + 6 * n, 18 + 6 * n)
        self._int_H = slice(18 + 6 * n, 24 + 6 * n)
        self._failures = 24 + 6 * n
        self._state_size = 25 + 6 * n
        self._state = self.DeclareDiscreteState(self._state_size)
        self.DeclarePeriodicDiscreteUpdateEvent(self._params.period_s, 0.0, self._update)

        self.wrench_ext_input = self.DeclareVectorInputPort("wrench_ext_B", 6)
        self.buttons_input = self.DeclareVectorInputPort("buttons", n)
        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        ticket = {self.discrete_state_ticket(self._state)}

        def output(name, size, sl):
            return self.DeclareVectorOutputPort(
                name, size, lambda context, out: out.SetFromVector(
                    context.get_discrete_state(self._state).value()[sl]),
                prerequisites_of_calc=ticket)

        self.wrench_dis_B_output = output("wrench_dis_B", 6, self._dis_B)
        self.wrench_dis_H_output = output("wrench_dis_H", 6, self._dis_H)
        self.wrench_int_sensors_B_output = output("wrench_int_sensors_B", 6 * n, self._int_sensors)
        self.wrench_int_W_output = output("wrench_int_W", 6, self._int_W)
        self.wrench_int_H_output = output("wrench_int_H", 6, self._int_H)
        self.solver_failures_output = output("solver_failures", 1, slice(self._failures, self._failures + 1))

    # ---------------------------------------------------------------------------------------------
    @property
    def layout(self) -> ContactSensorLayout:
        return self._layout

    @property
    def splitter_params(self) -> WrenchSplitterParams:
        return self._params

    def solve_times_s(self) -> np.ndarray:
        """Wall-clock durations [s] of every solver call so far (diagnostics; not part of the context)."""
        return np.array(self._solve_times)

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
        if self._params.force_direction == "body_normal" or R_WB is None:
            return self._normals
        n_W = self._normals @ R_WB.T
        n_W[:, 2] = 0.0
        norms = np.linalg.norm(n_W, axis=1)
        safe = norms > 1e-6
        d_B = self._normals.copy()
        d_B[safe] = (n_W[safe] / norms[safe, None]) @ R_WB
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
        per_sensor = np.zeros((self._n, 6))
        active = tuple(sorted(active))
        if not active:
            return r_B.copy(), per_sensor, True
        program = self._programs[len(active)]
        directions = self._normals
        if self._params.force_direction == "horizontal" and R_WB is not None:
            # The directions follow the attitude: new coefficients every solve (still no new program).
            directions = self.force_directions_B(R_WB)
            program.equality.evaluator().UpdateCoefficients(
                self._A1(active, self._sensor_columns(directions)), r_B)
            program.active = None
        elif program.active != active:
            program.equality.evaluator().UpdateCoefficients(self._A1(active), r_B)
            program.active = active
        else:
            program.equality.evaluator().set_bounds(r_B, r_B)
        t0 = time.perf_counter()
        try:
            result = self._solver.Solve(program.prog, None, self._options)
            ok = result.is_success()
            z = result.get_x_val() if ok else None
        except RuntimeError:
            ok, z = False, None
        self._solve_times.append(time.perf_counter() - t0)
        if not ok or not np.all(np.isfinite(z)):
            return r_B.copy(), per_sensor, False
        k = self._per_sensor
        for m, i in enumerate(active):
            per_sensor[i, :3] = z[6 + m * k] * directions[i]
            per_sensor[i, self._torque_columns] = z[7 + m * k: 6 + (m + 1) * k]
        return z[:6].copy(), per_sensor, True

    def _update(self, context, discrete_state):
        r_B = self.wrench_ext_input.Eval(context)
        x = self.x_measured_input.Eval(context)
        if not math.isfinite(r_B.sum() + x.sum()):
            raise ValueError(f"WrenchSplitter: non-finite input wrench_ext_B = {r_B} or x_measured = {x}")
        active = np.flatnonzero(self.buttons_input.Eval(context) > 0.5)
        R_WB = euler_matrix(x[RPY])
        dis, per_sensor, ok = self.split(r_B, active, R_WB)
        interaction_B = r_B - dis  # the interaction resultant about the CoM, by constraint 1 (3.9)
        R_HB = euler_matrix(x[RPY] * (1.0, 1.0, 0.0))  # R_WH^T R_WB = Ry(theta) Rx(phi)
        values = np.empty(self._state_size)
        values[self._dis_B] = dis
        values[self._dis_H][:3] = R_HB @ dis[:3]
        values[self._dis_H][3:] = dis[3:]
        values[self._int_sensors] = per_sensor.reshape(-1)
        values[self._int_W][:3] = R_WB @ interaction_B[:3]
        values[self._int_W][3:] = R_WB @ interaction_B[3:]
        values[self._int_H][:3] = R_HB @ interaction_B[:3]
        values[self._int_H][3:] = interaction_B[3:]
        values[self._failures] = context.get_discrete_state(self._state).value()[self._failures] + (not ok)
        discrete_state.get_mutable_vector(self._state).SetFromVector(values)
