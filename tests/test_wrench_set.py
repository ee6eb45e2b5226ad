"""drake_hri.wrench_set: the closed-form segment fractions against independent solvers (an LP through
Drake's MathematicalProgram for the rotor box, dense sampling of the constraints for the thrust-tilt set),
the hover-tilt bound against Drake's allocation solver, the torque-priority allocation against the same LP,
the quadrotor's tilted-hover pushes against Drake's rotations and allocation solve, and bad input (the needs against Newton-Euler: tests/test_admittance.py)."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.solvers import MathematicalProgram, Solve

from drake_hri.geometry import allocation_matrix, solve_rotor_commands
from drake_hri.params import MultirotorParams
from drake_hri.control.allocation import RotorAllocation
from drake_hri.wrench_set import RotorWrenchSet, ThrustTiltSet, TiltedHoverSet, TorquePriorityAllocation

HEXA = MultirotorParams.thesis_table_6_1()
QUAD = MultirotorParams.thesis_table_3_1()


def lp_fraction(params, margin, w0, w1):
    """max s in [0, 1] with Jbar u = w0 + s (w1 - w0), u in the shrunk box: an LP in (s, u)."""
    J = allocation_matrix(params)
    span = params.u_max - params.u_min
    scale = float(np.max(params.u_max))
    prog = MathematicalProgram()
    s = prog.NewContinuousVariables(1, "s")
    z = prog.NewContinuousVariables(6, "z")  # u = scale z
    prog.AddBoundingBoxConstraint(0.0, 1.0, s)
    prog.AddBoundingBoxConstraint((params.u_min + margin * span) / scale, (params.u_max - margin * span) / scale, z)
    d = np.asarray(w1) - np.asarray(w0)
    # J scale z - s d = w0, rows normalised
    A = np.hstack([-d[:, None], J * scale])
    row = np.max(np.abs(A), axis=1)
    prog.AddLinearEqualityConstraint(A / row[:, None], np.asarray(w0) / row, np.concatenate([s, z]))
    prog.AddLinearCost([-1.0], s)
    result = Solve(prog)
    assert result.is_success()
    return float(result.GetSolution(s)[0])


def hover_wrench(rpy, params=HEXA):
    R = RollPitchYaw(rpy).ToRotationMatrix().matrix()
    return np.concatenate([R.T @ [0.0, 0.0, params.weight_N], np.zeros(3)])


@pytest.mark.parametrize("seed", range(8))
def test_rotor_box_fraction_matches_an_lp(seed):
    rng = np.random.default_rng(seed)
    margin = 0.1
    wrench_set = RotorWrenchSet(HEXA, margin)
    w0 = hover_wrench(rng.uniform(-0.15, 0.15, 3))
    w1 = w0 + np.concatenate([rng.normal(0.0, 6.0, 3), rng.normal(0.0, 0.3, 3)])
    s = wrench_set.ray_fraction(w0, w1)
    assert s == pytest.approx(lp_fraction(HEXA, margin, w0, w1), abs=1e-6)
    assert wrench_set.contains(w0 + 0.999 * s * (w1 - w0))
    if s < 1.0:
        assert not wrench_set.contains(w0 + min(1.0, 1.001 * s + 1e-9) * (w1 - w0))


def test_rotor_box_fraction_edge_cases():
    wrench_set = RotorWrenchSet(HEXA, 0.1)
    w0 = hover_wrench([0.0, 0.0, 0.0])
    assert wrench_set.ray_fraction(w0, w0) == 1.0
    outside = w0 + np.array([50.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert not wrench_set.contains(outside)
    assert wrench_set.ray_fraction(outside, w0) == 0.0


def test_hover_tilt_bound_against_the_allocation_solver():
    """Inside the bound every (roll, pitch) of the square hovers with u in the box (Drake's solver finds
    a command); just outside, some point of the square needs a command outside it."""
    margin = 0.1
    wrench_set = RotorWrenchSet(HEXA, margin)
    b = wrench_set.max_hover_tilt_rad()
    span = HEXA.u_max - HEXA.u_min
    shrunk = HEXA.with_rotor_bounds(u_min=HEXA.u_min + margin * span, u_max=HEXA.u_max - margin * span)
    for roll in np.linspace(-0.999 * b, 0.999 * b, 7):
        for pitch in np.linspace(-0.999 * b, 0.999 * b, 7):
            solve_rotor_commands(shrunk, hover_wrench([roll, pitch, 0.7]))  # raises if infeasible
    corners = [(sr * 1.01 * b, sp * 1.01 * b) for sr in (-1, 0, 1) for sp in (-1, 0, 1)]
    failures = 0
    for roll, pitch in corners:
        try:
            solve_rotor_commands(shrunk, hover_wrench([roll, pitch, 0.0]))
        except ValueError:
            failures += 1
    assert failures >= 1
    # A larger margin leaves less room for tilt.
    assert RotorWrenchSet(HEXA, 0.2).max_hover_tilt_rad() < b < RotorWrenchSet(HEXA, 0.0).max_hover_tilt_rad()


def sampled_fraction(wrench_set, f0, f1, n=200001):
    s = np.linspace(0.0, 1.0, n)
    inside = np.array([wrench_set.contains(f0 + si * (f1 - f0)) for si in s[::100]])
    # coarse first exit, then refine on the fine grid around it
    if inside.all():
        return 1.0
    k = int(np.argmin(inside))
    fine = s[max(0, (k - 1) * 100):k * 100 + 1]
    ok = np.array([wrench_set.contains(f0 + si * (f1 - f0)) for si in fine])
    return float(fine[np.argmin(ok) - 1])


@pytest.mark.parametrize("seed", range(10))
def test_thrust_tilt_fraction_matches_sampling(seed):
    rng = np.random.default_rng(100 + seed)
    wrench_set = ThrustTiltSet(QUAD, margin=0.1, max_tilt_rad=0.5)
    f0 = np.array([0.0, 0.0, QUAD.weight_N]) + rng.normal(0.0, 1.0, 3)
    assert wrench_set.contains(f0)
    f1 = f0 + rng.normal(0.0, 25.0, 3)
    assert wrench_set.ray_fraction(f0, f1) == pytest.approx(sampled_fraction(wrench_set, f0, f1), abs=2e-5)


def test_thrust_tilt_limits_are_the_rotor_range_and_the_cone():
    margin = 0.1
    wrench_set = ThrustTiltSet(QUAD, margin=margin, max_tilt_rad=0.4)
    k_f = QUAD.rotors[0].k_f
    u_max = QUAD.u_max[0]
    assert wrench_set.thrust_max_N == pytest.approx(4 * k_f * (1 - margin) * u_max, rel=1e-12)
    assert wrench_set.thrust_min_N == pytest.approx(4 * k_f * margin * u_max, rel=1e-12)
    hover = np.array([0.0, 0.0, QUAD.weight_N])
    # Straight up: the thrust bound; sideways: the cone, where |f_h| = tan(0.4) f_z.
    assert wrench_set.ray_fraction(hover, hover + [0, 0, 100.0]) == pytest.approx(
        (wrench_set.thrust_max_N - QUAD.weight_N) / 100.0, rel=1e-12)
    assert wrench_set.ray_fraction(hover, hover + [50.0, 0, 0]) == pytest.approx(
        math.tan(0.4) * QUAD.weight_N / 50.0, rel=1e-12)
    # Straight down: the minimum thrust.
    assert wrench_set.ray_fraction(hover, hover - [0, 0, 100.0]) == pytest.approx(
        (QUAD.weight_N - wrench_set.thrust_min_N) / 100.0, rel=1e-12)


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="rank 4"):
        RotorWrenchSet(QUAD)
    with pytest.raises(ValueError, match="margin"):
        RotorWrenchSet(HEXA, margin=0.5)
    with pytest.raises(ValueError, match="margin"):
        ThrustTiltSet(QUAD, margin=-0.1)
    with pytest.raises(ValueError, match="max_tilt_rad"):
        ThrustTiltSet(QUAD, max_tilt_rad=2.0)
    with pytest.raises(ValueError, match="hover thrust"):
        ThrustTiltSet(QUAD.with_rotor_bounds(u_max=QUAD.u_max * 0.3), margin=0.2)
    with pytest.raises(ValueError, match="hovering level"):
        RotorWrenchSet(HEXA.with_rotor_bounds(u_max=HEXA.u_max * 0.3), margin=0.3).max_hover_tilt_rad()


def produced(allocation, wrench):
    context = allocation.CreateDefaultContext()
    allocation.wrench_cmd_input.FixValue(context, np.asarray(wrench, dtype=float))
    return (allocation.rotor_command_output.Eval(context), allocation.produced_wrench_output.Eval(context),
            allocation.saturation_output.Eval(context))


def test_torque_priority_allocation_inside_the_box_is_the_exact_inverse():
    allocation = TorquePriorityAllocation(HEXA)
    wrench = hover_wrench([0.1, 0.2, 0.3]) + np.array([0.5, -0.3, 0.2, 0.02, -0.01, 0.01])
    u, w, sat = produced(allocation, wrench)
    np.testing.assert_allclose(u, RotorAllocation(HEXA).unclipped_command(wrench), rtol=1e-9)
    np.testing.assert_allclose(w, wrench, rtol=1e-9, atol=1e-12)
    assert np.all(sat == 0)


def test_torque_priority_allocation_gives_up_force_before_torque():
    """A push-sized force request beyond the box: the torque is produced exactly, the force is the point of
    the segment from the box centre's force to the request that an LP finds furthest inside the box."""
    allocation = TorquePriorityAllocation(HEXA)
    w_center = allocation_matrix(HEXA) @ (0.5 * (HEXA.u_min + HEXA.u_max))
    request = hover_wrench([0.1, 0.2, 0.3]) + np.array([-6.0, -4.0, -3.0, 0.05, -0.03, 0.02])
    u, w, sat = produced(allocation, request)
    assert np.any(sat != 0)
    assert np.all(u >= HEXA.u_min) and np.all(u <= HEXA.u_max)
    np.testing.assert_allclose(w[3:], request[3:], rtol=1e-9)
    start = np.concatenate([w_center[:3], request[3:]])
    s = lp_fraction(HEXA, 0.0, start, request)
    assert 0.0 < s < 1.0
    np.testing.assert_allclose(w, start + s * (request - start), rtol=1e-5, atol=1e-6)
    # A torque beyond the box is scaled too, from the box centre's wrench.
    big_torque = np.concatenate([w_center[:3], [3.0, 0.0, 0.0]])
    _, w, _ = produced(allocation, big_torque)
    s = lp_fraction(HEXA, 0.0, w_center, big_torque)
    np.testing.assert_allclose(w, w_center + s * (big_torque - w_center), rtol=1e-5, atol=1e-6)


def test_torque_priority_allocation_refuses_bad_input():
    with pytest.raises(ValueError, match="rank 4"):
        TorquePriorityAllocation(QUAD)
    with pytest.raises(ValueError, match="wrench_cmd"):
        produced(TorquePriorityAllocation(HEXA), [np.nan, 0, 0, 0, 0, 0])


def _hover_balance_rotation(f_B, weight):
    """R (Drake's RollPitchYaw) with R^T (weight e3) - f_B along e3 for an in-plane push along x_B: the
    pitch the hovering quadrotor takes against it."""
    return RollPitchYaw(0.0, -math.asin(f_B[0] / weight), 0.0).ToRotationMatrix()


def test_tilted_hover_set_stops_a_push_at_the_tilt_bound():
    """A 20 N push along x_B on the 1.5 kg quadrotor (more than its weight): the equilibrium of the scaled
    push balances in Drake's rotation, its rotor commands are Drake's allocation solve, and the scale is
    where the tilt reaches its bound (the rotor bounds, without margin, are not the binding ones here)."""
    quad = TiltedHoverSet(QUAD, margin=0.0, max_tilt_rad=0.35)
    weight = QUAD.mass_kg * QUAD.gravity_mps2
    push = np.array([20.0, 0.0, 0.0])
    s = quad.push_fraction(push, np.zeros(3))
    assert s == pytest.approx(weight * math.sin(0.35) / 20.0, rel=1e-9)
    thrust, tilt, u = quad.equilibrium(s * push, np.zeros(3))
    R = _hover_balance_rotation(s * push, weight)
    np.testing.assert_allclose(thrust * np.array([0, 0, 1.0]) + s * push, R.inverse().multiply([0, 0, weight]),
                               atol=1e-12 * weight)
    assert tilt == pytest.approx(0.35, rel=1e-9)
    np.testing.assert_allclose(u, solve_rotor_commands(QUAD, [0, 0, thrust, 0, 0, 0]), rtol=1e-12)
    assert np.all(u > QUAD.u_min) and np.all(u < QUAD.u_max)


def test_tilted_hover_set_stops_a_yaw_twist_at_the_first_rotor_bound():
    """A pure twist about z_B: the thrust stays m g, the rotor commands are affine in s (Drake's allocation
    solve of the hover and of the twist), and the scale is the first of the rotor bounds (with margin) it
    reaches."""
    margin = 0.2
    quad = TiltedHoverSet(QUAD, margin=margin)
    weight = QUAD.mass_kg * QUAD.gravity_mps2
    tau = np.array([0.0, 0.0, 1.0])
    u0 = solve_rotor_commands(QUAD, [0, 0, weight, 0, 0, 0])
    du = solve_rotor_commands(QUAD, [0, 0, weight, 0, 0, -1.0], enforce_bounds=False) - u0
    span = QUAD.u_max - QUAD.u_min
    lo, hi = QUAD.u_min + margin * span, QUAD.u_max - margin * span
    first = min(((hi - u0) / du)[du > 0].min(), ((lo - u0) / du)[du < 0].min())
    assert 0.0 < first < 1.0
    assert quad.push_fraction(np.zeros(3), tau) == pytest.approx(first, rel=1e-9)
    assert quad.push_fraction(np.zeros(3), 0.5 * first * tau) == 1.0


def test_tilted_hover_set_refuses_a_fully_actuated_vehicle_and_bad_bounds():
    with pytest.raises(ValueError, match="needs rank Jbar = 4"):
        TiltedHoverSet(HEXA)
    with pytest.raises(ValueError, match="max_tilt_rad = 2.0: must lie in"):
        TiltedHoverSet(QUAD, max_tilt_rad=2.0)
    with pytest.raises(ValueError, match="margin = 0.6"):
        TiltedHoverSet(QUAD, margin=0.6)
