"""WrenchSplitter (3.8-3.19): the QP's solution against an independent KKT oracle on random problems, the
thesis' HIL cases in closed form, torques against Drake's SpatialForce.Shift, the fully actuated switch,
N = 0, solver failure handling, ports, and bad input."""

import itertools

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.systems.analysis import Simulator

from drake_hri.sensors import ContactSensorLayout
from drake_hri.splitter import SOLVERS, WrenchSplitter, WrenchSplitterParams

W = 50.0
F_SA = 0.1
LAYOUT = ContactSensorLayout.ring(radius_m=0.34, activation_threshold_N=F_SA)


def kkt_split(layout, active, r, *, w=W, fully_actuated=False):
    """Independent oracle: min w|dis|^2 + sum |F_i|^2 + |tau_i|^2 s.t. r = dis + sum shift(F_i, tau_i),
    F_i = f_i N_i, f_i >= F_sa, tau_i restricted, by eliminating dis and enumerating active sets of the
    bounds f_i >= F_sa (KKT: stationarity on the free variables, multipliers >= 0 on the bound ones)."""
    axes = [0, 1, 2] if fully_actuated else [2]
    cols = []
    for i in active:
        p, n = layout.positions[i], layout.normals[i]
        cols.append(np.concatenate([n, np.cross(p, n)]))
        for a in axes:
            cols.append(np.eye(6)[3 + a])
    B = np.array(cols).T
    k = 1 + len(axes)
    H = w * B.T @ B + np.eye(B.shape[1])
    g = w * B.T @ r
    bounded = list(range(0, B.shape[1], k))
    for size in range(len(bounded) + 1):
        for at_bound in itertools.combinations(bounded, size):
            free = [j for j in range(B.shape[1]) if j not in at_bound]
            z = np.zeros(B.shape[1])
            z[list(at_bound)] = F_SA
            z[free] = np.linalg.solve(H[np.ix_(free, free)], g[free] - H[np.ix_(free, list(at_bound))] @ z[list(at_bound)])
            multipliers = H @ z - g
            if np.all(z[bounded] >= F_SA - 1e-12) and np.all(multipliers[list(at_bound)] >= -1e-12):
                per_sensor = np.zeros((layout.num_sensors, 6))
                for m, i in enumerate(active):
                    per_sensor[i, :3] = z[m * k] * layout.normals[i]
                    per_sensor[i, 3 + np.array(axes)] = z[m * k + 1:(m + 1) * k]
                return r - B @ z, per_sensor
    raise AssertionError("no KKT point found")


@pytest.mark.parametrize("solver", ["kkt", "osqp"])
@pytest.mark.parametrize("fully_actuated", [False, True])
def test_matches_kkt_oracle_on_random_problems(fully_actuated, solver):
    rng = np.random.default_rng(1234)
    splitter = WrenchSplitter(LAYOUT, WrenchSplitterParams(solver=solver), fully_actuated=fully_actuated)
    for trial in range(120):
        N = 1 + trial % 8
        active = tuple(sorted(rng.choice(8, N, replace=False)))
        r = rng.normal(size=6) * [3, 3, 3, 0.3, 0.3, 0.3]
        dis, per_sensor, ok = splitter.split(r, active)
        dis_ref, per_ref = kkt_split(LAYOUT, active, r, fully_actuated=fully_actuated)
        assert ok
        np.testing.assert_allclose(dis, dis_ref, atol=1e-6)
        np.testing.assert_allclose(per_sensor, per_ref, atol=1e-6)


def test_thesis_hil_cases_in_closed_form():
    splitter = WrenchSplitter(LAYOUT)
    r = np.array([2.0, -2.0, 0.0, 0.0, 0.0, 0.0])
    share = W / (W + 1)  # one sensor along n: min w|r - f n|^2 + f^2 gives f = w (n.r) / (w + 1)
    for sensor, expected in ((3, [0, -2, 0]), (4, [2, -2, 0]), (5, [2, 0, 0])):
        dis, per, ok = splitter.split(r, [sensor - 1])
        np.testing.assert_allclose(per[sensor - 1, :3], share * np.array(expected), atol=1e-9)
        np.testing.assert_allclose(dis[:3] + per[sensor - 1, :3], r[:3], atol=1e-9)
    # s4 + s5: the normal equations f = (w N'N + I)^-1 w N' r (N = [n4, n5]) give f5 = 0.074 N < F_sa, so
    # the bound holds s5 at F_sa and s4 takes f4 = w n4.(r - F_sa n5) / (w + 1).
    n4, n5 = np.array([1.0, -1.0, 0.0]) / np.sqrt(2), np.array([1.0, 0.0, 0.0])
    N = np.column_stack([n4, n5])
    assert np.linalg.solve(W * N.T @ N + np.eye(2), W * N.T @ r[:3])[1] < F_SA
    dis, per, ok = splitter.split(r, [3, 4])
    f4 = share * n4 @ (r[:3] - F_SA * n5)
    np.testing.assert_allclose(per[3, :3], f4 * n4, atol=1e-9)
    np.testing.assert_allclose(per[4, :3], F_SA * n5, atol=1e-9)
    np.testing.assert_allclose(per[3, :3] + per[4, :3], r[:3], atol=0.15)  # the HIL check's tolerance
    # s7 faces +Y, the force pushes -Y: only the activation force F_sa along +Y (the bound is active).
    dis, per, ok = splitter.split(r, [6])
    np.testing.assert_allclose(per[6, :3], [0, F_SA, 0], atol=1e-9)
    np.testing.assert_allclose(dis[:3], [2, -2 - F_SA, 0], atol=1e-9)


@pytest.mark.parametrize("force_direction", ["body_normal", "horizontal"])
@pytest.mark.parametrize("fully_actuated", [False, True])
def test_kkt_solve_is_the_mathematical_program_solution(fully_actuated, force_direction):
    """The default active-set solve of the KKT system against the same MathematicalProgram solved by OSQP
    (polished) and Clarabel, from whatever set of held bounds the previous solve left (a warm start changes
    the number of pivots, never the answer)."""
    from pydrake.math import RollPitchYaw
    rng = np.random.default_rng(99)
    made = {solver: WrenchSplitter(LAYOUT, WrenchSplitterParams(solver=solver, tolerance=1e-9,
                                                                force_direction=force_direction),
                                   fully_actuated=fully_actuated) for solver in SOLVERS}
    for trial in range(60):
        active = tuple(sorted(rng.choice(8, 1 + trial % 8, replace=False)))
        r = rng.normal(size=6) * [3, 3, 3, 0.3, 0.3, 0.3]
        R_WB = RollPitchYaw(*rng.normal(scale=0.2, size=3)).ToRotationMatrix().matrix()
        made["kkt"]._held[:] = rng.random(8) > 0.5  # an arbitrary starting guess
        dis, per, ok = made["kkt"].split(r, active, R_WB)
        assert ok
        for solver, tol in (("osqp", 1e-9), ("clarabel", 1e-4)):  # Clarabel: interior point, looser
            dis_ref, per_ref, ok_ref = made[solver].split(r, active, R_WB)
            assert ok_ref
            np.testing.assert_allclose(dis, dis_ref, atol=tol)
            np.testing.assert_allclose(per, per_ref, atol=tol)


def test_solve_time_record_is_a_bounded_ring():
    """A long run keeps the latest solve_time_record durations (oldest first) and counts every solve."""
    splitter = WrenchSplitter(LAYOUT, WrenchSplitterParams(solve_time_record=5))
    r = np.array([2.0, -2.0, 0.0, 0.0, 0.0, 0.0])
    for k in range(12):
        splitter.split(r, [3])
    assert splitter.num_solves == 12 and splitter.solve_times_s().size == 5
    splitter._solve_times[:] = [10.0, 11.0, 7.0, 8.0, 9.0]  # slots of solves 10, 11, 7, 8, 9
    np.testing.assert_array_equal(splitter.solve_times_s(), [7.0, 8.0, 9.0, 10.0, 11.0])
    for bad in (0, 2.5):
        with pytest.raises(ValueError, match="solve_time_record"):
            WrenchSplitterParams(solve_time_record=bad)


def test_torques_are_the_shift_of_the_contact_wrenches():
    rng = np.random.default_rng(7)
    splitter = WrenchSplitter(LAYOUT, fully_actuated=True)
    for _ in range(10):
        active = tuple(sorted(rng.choice(8, 3, replace=False)))
        r = rng.normal(size=6)
        dis, per, ok = splitter.split(r, active)
        total = SpatialForce(tau=dis[3:], f=dis[:3])
        for i in active:
            # Lambda_int_i acts at P_i; shift it to the centre of mass (vector P_i -> CoM = -P_i).
            total += SpatialForce(tau=per[i, 3:], f=per[i, :3]).Shift(-LAYOUT.positions[i])
        np.testing.assert_allclose(total.translational(), r[:3], atol=1e-8)
        np.testing.assert_allclose(total.rotational(), r[3:], atol=1e-8)


def test_quadrotor_interaction_torques_only_about_z():
    r = np.array([0.0, 0.0, 0.0, 0.3, -0.2, 0.1])
    dis, per, _ = WrenchSplitter(LAYOUT).split(r, [0])
    np.testing.assert_allclose(per[0, 3:5], 0.0, atol=1e-12)  # (3.18)
    np.testing.assert_allclose(per[0, 5], W / (W + 1) * 0.1, atol=1e-9)  # Remark 3: yaw torque is shared
    np.testing.assert_allclose(dis[3:5], [0.3, -0.2], atol=1e-9)
    dis, per, _ = WrenchSplitter(LAYOUT, fully_actuated=True).split(r, [0])
    np.testing.assert_allclose(per[0, 3:], W / (W + 1) * r[3:], atol=1e-9)  # chapter 6: all free


def test_no_active_sensor_is_all_disturbance_without_a_solve():
    splitter = WrenchSplitter(LAYOUT)
    r = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    dis, per, ok = splitter.split(r, [])
    assert ok and splitter.solve_times_s().size == 0
    np.testing.assert_array_equal(dis, r)
    assert not per.any()


def make_context(splitter, r, buttons, rpy=(0.0, 0.0, 0.0)):
    context = splitter.CreateDefaultContext()
    splitter.wrench_ext_input.FixValue(context, r)
    splitter.buttons_input.FixValue(context, buttons)
    x = np.zeros(12)
    x[3:6] = rpy
    splitter.x_measured_input.FixValue(context, x)
    return context


def test_system_outputs_and_frames():
    splitter = WrenchSplitter(LAYOUT)
    assert [splitter.get_output_port(i).get_name() for i in range(splitter.num_output_ports())] == [
        "wrench_dis_B", "wrench_dis_H", "wrench_int_sensors_B", "wrench_int_W", "F_int_W", "wrench_int_H",
        "solver_failures", "published_state"]
    assert splitter.wrench_int_sensors_B_output.size() == 48
    for i in range(splitter.num_input_ports()):
        for o in range(splitter.num_output_ports()):
            assert not splitter.HasDirectFeedthrough(i, o)
    buttons = np.zeros(8)
    buttons[2] = 1.0
    r = np.array([2.0, -2.0, 0.0, 0.0, 0.0, 0.0])
    rpy = (0.0, 0.0, np.pi / 2)  # yawed by 90 deg: B = H, W is rotated
    simulator = Simulator(splitter, make_context(splitter, r, buttons, rpy))
    simulator.AdvanceTo(0.0)  # the t = 0 update
    context = simulator.get_context()
    F_s3 = W / (W + 1) * np.array([0.0, -2.0, 0.0])
    np.testing.assert_allclose(splitter.wrench_int_H_output.Eval(context)[:3], F_s3, atol=1e-9)
    np.testing.assert_allclose(splitter.wrench_int_W_output.Eval(context)[:3], [-F_s3[1], 0, 0], atol=1e-9)
    np.testing.assert_array_equal(splitter.F_int_W_output.Eval(context), splitter.wrench_int_W_output.Eval(context)[:3])
    np.testing.assert_allclose(splitter.wrench_dis_B_output.Eval(context)[:3], r[:3] - F_s3, atol=1e-9)
    np.testing.assert_allclose(splitter.wrench_int_sensors_B_output.Eval(context)[12:15], F_s3, atol=1e-9)
    assert splitter.solver_failures_output.Eval(context)[0] == 0.0


class _FailingSolver:
    """Stands in for a solver that fails (returns no solution) or throws."""

    def __init__(self, throw):
        self.throw = throw

    def Solve(self, *args):
        if self.throw:
            raise RuntimeError("solver crashed")

        class Result:
            def is_success(self):
                return False

        return Result()


@pytest.mark.parametrize("throw", [False, True])
def test_solver_failure_gives_all_disturbance_and_counts(throw):
    splitter = WrenchSplitter(LAYOUT, WrenchSplitterParams(solver="osqp"))
    splitter._solver = _FailingSolver(throw)
    r = np.array([2.0, -2.0, 0.5, 0.0, 0.0, 0.1])
    simulator = Simulator(splitter, make_context(splitter, r, np.ones(8)))
    simulator.AdvanceTo(0.02)  # updates at 0, 8 and 16 ms
    context = simulator.get_context()
    np.testing.assert_array_equal(splitter.wrench_dis_B_output.Eval(context), r)
    assert not splitter.wrench_int_W_output.Eval(context).any()
    assert splitter.solver_failures_output.Eval(context)[0] == 3.0


def test_bad_input():
    with pytest.raises(ValueError, match="disturbance_weight"):
        WrenchSplitterParams(disturbance_weight=0.0)
    with pytest.raises(ValueError, match="period_s"):
        WrenchSplitterParams(period_s=-0.008)
    with pytest.raises(ValueError, match="solver"):
        WrenchSplitterParams(solver="cgal")
    with pytest.raises(ValueError, match="tolerance"):
        WrenchSplitterParams(tolerance=0.5)


def test_horizontal_force_direction_is_the_thesis_qp_with_projected_normals():
    """force_direction="horizontal": each force lies along the horizontal projection of N_i (unit,
    horizontal in W, in the vertical plane through N_i), the QP is otherwise (3.19), and at a level
    attitude it equals the body-normal split."""
    from pydrake.math import RollPitchYaw
    R_WB = RollPitchYaw(0.2, -0.15, 0.7).ToRotationMatrix().matrix()
    splitter = WrenchSplitter(LAYOUT, WrenchSplitterParams(force_direction="horizontal"))
    d_B = splitter.force_directions_B(R_WB)
    d_W, n_W = d_B @ R_WB.T, np.asarray(LAYOUT.normals) @ R_WB.T
    np.testing.assert_allclose(np.linalg.norm(d_B, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(d_W[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(d_W, n_W)[:, 2], 0.0, atol=1e-12)  # same azimuth as N_i
    assert np.all(np.sum(d_W * n_W, axis=1) > 0)
    projected = ContactSensorLayout(positions_B_m=LAYOUT.positions_B_m, normals_B=d_B,
                                    activation_threshold_N=F_SA)
    rng = np.random.default_rng(7)
    for trial in range(40):
        active = tuple(sorted(rng.choice(8, 1 + trial % 8, replace=False)))
        r = rng.normal(size=6) * [3, 3, 3, 0.3, 0.3, 0.3]
        dis, per, ok = splitter.split(r, active, R_WB)
        dis_ref, per_ref = kkt_split(projected, active, r)
        assert ok
        np.testing.assert_allclose(dis, dis_ref, atol=1e-6)
        np.testing.assert_allclose(per, per_ref, atol=1e-6)
    level = WrenchSplitter(LAYOUT)
    r = np.array([2.0, -2.0, 0.3, 0.01, -0.02, 0.05])
    np.testing.assert_allclose(splitter.split(r, (2, 3), np.eye(3))[0], level.split(r, (2, 3))[0], atol=1e-9)
    with pytest.raises(ValueError, match="force_direction"):
        WrenchSplitterParams(force_direction="sideways")
