"""Tests of drake_hri.design: Jbar(alpha_h, beta_h) for float and autodiff, invertibility, tilt optimisation."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from drake_hri import design
from drake_hri.geometry import allocation_matrix, solve_rotor_commands
from drake_hri.params import MultirotorParams
from drake_hri.trajectories import HoverReference, WaypointReference

PATTERN_B = design.SignPattern.configuration_b()


def sec_5_5_vehicle(alpha=0.0, beta=0.0):
    """Table 5.2 mass, inertia, k_f, k_m with L = 0.4 m (sec 5.5)."""
    return MultirotorParams.hexarotor(name="hex", mass_kg=2.925, inertia_diag=(0.099, 0.098, 0.191),
                                      arm_length_m=0.4, k_f=1.27e-3, k_m=2.45e-5, alpha_rad=alpha,
                                      beta_rad=beta)


@pytest.fixture(scope="module")
def samples_551():
    ref = WaypointReference.thesis_sec_5_5_1()
    return design.required_wrenches(sec_5_5_vehicle(), ref, np.linspace(0.0, ref.end_time, 40))


def test_symmetric_patterns_are_the_16_period_two_patterns():
    patterns = design.symmetric_sign_patterns()
    assert len({p.name for p in patterns}) == 16
    assert PATTERN_B in patterns and PATTERN_B.name == "a_pm_b_pm"
    for p in patterns:  # invariant under the 120-degree rotation i -> i + 2
        assert p.alpha_signs[2:] + p.alpha_signs[:2] == p.alpha_signs
    with pytest.raises(ValueError, match="alpha_signs"):
        design.SignPattern((1, 2, 1, 1, 1, 1), (1,) * 6)


@pytest.mark.parametrize("pattern", design.symmetric_sign_patterns()[::5])
def test_tilted_allocation_matrix_matches_geometry(pattern):
    # Oracle: geometry.allocation_matrix builds Jbar from Drake RotationMatrix products (5.2).
    base = sec_5_5_vehicle()
    for a, b in [(0.3, 0.2), (1.2, 0.05), (0.01, 1.5)]:
        J = design.tilted_allocation_matrix(base, a, b, pattern)
        np.testing.assert_allclose(J, allocation_matrix(design.with_pattern(base, a, b, pattern)),
                                   atol=1e-15)


def test_jbar_gradient_matches_central_differences():
    base = sec_5_5_vehicle()
    J, dJa, dJb = design.tilted_allocation_matrix_with_gradient(base, 0.4, 0.25, PATTERN_B)
    h = 1e-6
    fd_a = (design.tilted_allocation_matrix(base, 0.4 + h, 0.25, PATTERN_B)
            - design.tilted_allocation_matrix(base, 0.4 - h, 0.25, PATTERN_B)) / (2 * h)
    fd_b = (design.tilted_allocation_matrix(base, 0.4, 0.25 + h, PATTERN_B)
            - design.tilted_allocation_matrix(base, 0.4, 0.25 - h, PATTERN_B)) / (2 * h)
    np.testing.assert_allclose(dJa, fd_a, atol=1e-11)  # central-difference error ~ h^2 |J'''| ~ 1e-15
    np.testing.assert_allclose(dJb, fd_b, atol=1e-11)


@pytest.mark.parametrize("pattern", design.symmetric_sign_patterns()[::3])
def test_closed_form_jbar_equals_forward_mode_autodiff(pattern):
    # Oracle: Drake's AutoDiffXd through geometry.allocation_matrix. The closed form performs the same
    # floating-point operations in the same order, so the optimiser sees the same numbers to the last bit.
    base = sec_5_5_vehicle()
    for a, b in np.random.default_rng(7).uniform(0.0, math.pi / 2, size=(20, 2)):
        ab = InitializeAutoDiff(np.array([a, b])).reshape(2)
        J_ad = design.tilted_allocation_matrix(base, ab[0], ab[1], pattern)
        grad = ExtractGradient(J_ad.reshape(-1))
        J, dJa, dJb = design.tilted_allocation_matrix_with_gradient(base, a, b, pattern)
        np.testing.assert_array_equal(J, ExtractValue(J_ad))
        np.testing.assert_array_equal(dJa, grad[:, 0].reshape(J.shape))
        np.testing.assert_array_equal(dJb, grad[:, 1].reshape(J.shape))


def test_grid_commands_equal_pointwise_commands(samples_551):
    effort = design._Effort(sec_5_5_vehicle(), samples_551, PATTERN_B)
    alphas, betas = [0.0, 0.2, 0.9], [0.0, 0.1, 0.3, 1.4]
    grid = effort.grid_commands(alphas, betas)
    for (a, b), U in zip([(a, b) for a in alphas for b in betas], grid):
        expected = design._Effort(sec_5_5_vehicle(), samples_551, PATTERN_B).commands(a, b)
        if expected is None:  # alpha = beta = 0: rank 4 (sec 5.2)
            assert U is None and a == 0.0 and b == 0.0
        else:
            np.testing.assert_array_equal(U, expected)


def test_objective_gradient_matches_finite_differences(samples_551):
    effort = design._Effort(sec_5_5_vehicle(), samples_551, PATTERN_B)
    value, grad = effort.objective(0.4, 0.25, with_gradient=True)
    h = 1e-6
    fd = [(effort.objective(0.4 + h, 0.25) - effort.objective(0.4 - h, 0.25)) / (2 * h),
          (effort.objective(0.4, 0.25 + h) - effort.objective(0.4, 0.25 - h)) / (2 * h)]
    np.testing.assert_allclose(grad, fd, rtol=1e-6)
    U, dUa, dUb = effort.commands(0.4, 0.25, with_gradient=True)  # the constraint (5.29)'s Jacobian
    for dU, (da, db) in ((dUa, (h, 0.0)), (dUb, (0.0, h))):
        fd_U = (effort.commands(0.4 + da, 0.25 + db) - effort.commands(0.4 - da, 0.25 - db)) / (2 * h)
        np.testing.assert_allclose(dU, fd_U, rtol=1e-6, atol=1e-6 * np.abs(U).max())


def test_hover_objective_is_hover_command_norm_times_duration():
    # Hand derivation: at rest, level, all rotors vertical-ish: u = hover_command, constant in time.
    params = sec_5_5_vehicle(0.3, 0.2)
    samples = design.required_wrenches(params, HoverReference(p=np.zeros(3)), np.linspace(0, 2.0, 5))
    u = solve_rotor_commands(params, [0, 0, params.weight_N, 0, 0, 0], enforce_bounds=False)
    effort = design._Effort(params, samples, PATTERN_B)
    assert effort.objective(0.3, 0.2) == pytest.approx(2.0 * np.linalg.norm(u), rel=1e-12)


def test_determinant_zero_for_untilted_and_check_refuses_singular():
    base = sec_5_5_vehicle()
    det, cond = design.determinant_map(base, PATTERN_B, [0.0, 0.4], [0.0, 0.25])
    assert abs(det[0, 0]) < 1e-30 and math.isinf(cond[0, 0])  # rank 4 (sec 5.2)
    assert abs(det[1, 1]) > 1e-20 and cond[1, 1] < 100
    with pytest.raises(ValueError, match="rank 4"):
        design.check_invertible(base)
    with pytest.raises(ValueError, match="near-singular"):
        design.check_invertible(design.with_pattern(base, 1e-4, 1e-4, PATTERN_B))
    design.check_invertible(design.with_pattern(base, 0.4, 0.25, PATTERN_B))


def test_infeasible_trajectory_reported_with_rotor_and_time(samples_551):
    # The issue's numpy check: the thesis' 5.5.1 tilts (13.6, 10.6 deg) need u3, u6 < 0 at the end.
    thesis = design.with_pattern(sec_5_5_vehicle(), math.radians(13.6), math.radians(10.6), PATTERN_B)
    with pytest.raises(ValueError, match=r"rotor 3 needs u = -.* at t = .*rotor 6 needs"):
        design.check_trajectory_feasible(thesis, samples_551)


@pytest.fixture(scope="module")
def optimum_551(samples_551):
    return (design.optimize_tilts(sec_5_5_vehicle(), samples_551, PATTERN_B, solver="snopt"),
            design.optimize_tilts(sec_5_5_vehicle(), samples_551, PATTERN_B, solver="ipopt"))


def test_snopt_and_ipopt_agree_and_optimum_is_local(optimum_551, samples_551):
    snopt, ipopt = optimum_551
    assert snopt.feasible and ipopt.feasible and snopt.solver == "SNOPT" and ipopt.solver == "Ipopt"
    assert snopt.alpha_rad == pytest.approx(ipopt.alpha_rad, abs=2e-3)
    assert snopt.beta_rad == pytest.approx(ipopt.beta_rad, abs=2e-3)
    assert snopt.objective == pytest.approx(ipopt.objective, rel=1e-6)
    assert snopt.min_rotor_command >= -1e-6 * 3766  # (5.29), to solver tolerance
    effort = design._Effort(sec_5_5_vehicle(), samples_551, PATTERN_B)
    rng = np.random.default_rng(51)
    checked = 0
    for d in rng.normal(size=(200, 2)) * 0.02:
        a, b = snopt.alpha_rad + d[0], snopt.beta_rad + d[1]
        U = effort.commands(a, b)
        if U.min() >= 0 and U.max() <= sec_5_5_vehicle().u_max[0]:
            checked += 1
            assert effort.objective(a, b) >= snopt.objective * (1 - 1e-9)
    assert checked >= 20


def test_alternating_pattern_ranks_at_top_and_mirror_ties(samples_551):
    ranking = design.rank_sign_patterns(sec_5_5_vehicle(), samples_551)
    feasible = [r for r in ranking if r.feasible]
    best = feasible[0]
    by_name = {r.pattern.name: r for r in ranking}
    assert by_name["a_pm_b_pm"].objective <= 1.01 * best.objective
    # Mirror image of (b) (beta alternating in opposite phase) ties with it.
    assert by_name["a_pm_b_mp"].objective == pytest.approx(by_name["a_pm_b_pm"].objective, rel=1e-6)
    assert any(not r.feasible for r in ranking)  # some patterns cannot keep u in [0, u_max]
    for r in ranking:
        if not r.feasible:
            assert "infeasible" in r.message


def test_sweep_optimum_rises_with_amplitude():
    base = sec_5_5_vehicle()
    t = np.linspace(0, 5.0, 21)
    stars = []
    for A in np.deg2rad([0.0, 11.25, 22.5]):
        ref = design.RollPitchSinusoidReference(float(A), 5.0)
        r = design.optimize_tilts(base, design.required_wrenches(base, ref, t), PATTERN_B)
        stars.append(max(r.alpha_rad, r.beta_rad))
    assert stars[0] < 0.01  # hover: no tilt needed, effort grows with tilt
    assert stars[0] < stars[1] < stars[2]


def test_bad_input_raises():
    base = sec_5_5_vehicle()
    with pytest.raises(ValueError, match="solver"):
        design.optimize_tilts(base, design.required_wrenches(base, HoverReference(np.zeros(3)), [0, 1]),
                              solver="fmincon")
    with pytest.raises(ValueError, match="t_s"):
        design.TrajectoryWrenches(np.array([1.0, 0.0]), np.zeros((2, 6)))
    with pytest.raises(ValueError, match="amplitude_rad"):
        design.RollPitchSinusoidReference(2.0, 5.0)
    with pytest.raises(ValueError, match="max_condition_number"):
        design.check_invertible(base, max_condition_number=0.5)
