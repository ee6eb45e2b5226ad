"""Chapter-5 scenario regression tests (issue #5 checks).

The sec 5.5 runs are long for a Python controller at 1 kHz, so each module fixture runs two scenarios in
two processes (the machine has 2 cores). Every scenario runs as scenarios/ch5.yaml defines it.
"""

import concurrent.futures
import math

import numpy as np
import pytest

from drake_hri import design, scenarios
from drake_hri.geometry import solve_rotor_commands
from drake_hri.plant import RPY
from drake_hri.scenarios import ch5


def _run(args):
    name, overrides = args
    r = scenarios.run(name, **overrides)
    keep = ("x", "position_error", "orientation_error", "rotor_command")
    return r.metrics, {k: r.logs[k] for k in keep}


def _run_pair(a, b):
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        return list(pool.map(_run, [a, b]))


@pytest.fixture(scope="module")
def reorient():
    thesis, feasible = _run_pair(("ch5_reorient_hover", {}), ("ch5_reorient_hover_feasible", {}))
    return {"thesis": thesis, "feasible": feasible}


V4_TIME_S = float(ch5.make_reference("sec_5_5_2").segment_start_times[3])


@pytest.fixture(scope="module")
def square():
    thesis, feasible = _run_pair(("ch5_6dof_square", {}), ("ch5_6dof_square_feasible", {}))
    return {"thesis": thesis, "feasible": feasible}


@pytest.mark.parametrize("variant", ["thesis", "feasible"])
def test_reorient_hover_before_disturbance(reorient, variant):
    m, logs = reorient[variant]
    # Issue: noise-free at 1 kHz, 0-4 s (reorientation under way): position < 1e-4 m, orientation < 1e-4 rad.
    assert m["max_position_error_m_free"] < 1e-4
    assert m["max_orientation_error_rad_free"] < 1e-4
    x = logs["x"]
    assert np.abs(np.rad2deg(x.at(4.0)[RPY])).max() > 2.0  # the vehicle is reorienting at 4 s


@pytest.mark.parametrize("variant", ["thesis", "feasible"])
def test_reorient_hover_integral_terms_recover(reorient, variant):
    m, logs = reorient[variant]
    e_p = np.linalg.norm(logs["position_error"].values, axis=1)
    t = logs["position_error"].t
    e_R = logs["orientation_error"].values[:, 0]
    # The disturbances do act (the force moves the vehicle: closed form peak 0.027 F/m = 0.043 m) ...
    assert 0.02 < e_p[(t > 4) & (t < 9)].max() < 0.1
    assert e_R[(t > 12) & (t < 18)].max() > 1e-2
    # ... and the integrals null them while the steps last, and after each window.
    assert e_p[(t > 8.5) & (t < 9.0)].max() < 1e-3
    assert e_R[(t > 17.5) & (t < 18.0)].max() < 1e-2
    assert m["final_position_error_m"] < 1e-4 and m["final_orientation_error_rad"] < 1e-4


def test_reorient_hover_thesis_tilts_need_negative_commands(reorient):
    m, _ = reorient["thesis"]
    assert m["negative_command_min"] < 0
    assert {m.get("negative_command_min_rotor3", 0.0) < 0, m.get("negative_command_min_rotor6", 0.0) < 0} == {True}
    assert 0 <= m["negative_command_t_first_s"] <= m["negative_command_t_last_s"]
    assert m["alpha_rad"] == pytest.approx(math.radians(13.6))


def test_reorient_hover_feasible_never_negative(reorient):
    m, _ = reorient["feasible"]
    assert m["rotor_command_min"] >= 0
    assert "negative_command_min" not in m
    assert m["saturated_fraction"] == 0.0 and m["rotor_command_max_over_u_max"] <= 1.0
    assert 0 < m["alpha_rad"] < math.pi / 2 and 0 < m["beta_rad"] < math.pi / 2


def test_reorient_hover_continuous_controller():
    # Controller evaluated continuously: only integration error is left (thesis zoom: ~1e-9 m).
    m = scenarios.run("ch5_reorient_hover", duration_s=3.0, controller_period_s=0.0).metrics
    assert m["max_position_error_m_free"] < 1e-7
    assert m["max_orientation_error_rad_free"] < 1e-7


@pytest.mark.parametrize("variant", ["thesis", "feasible"])
def test_6dof_square_errors(square, variant):
    m, _ = square[variant]
    assert m["max_position_error_m"] < 1e-3  # issue bound (thesis: ~1e-5)
    assert m["max_orientation_error_rad"] < 1e-3
    if variant == "feasible":
        assert m["rotor_command_min"] >= 0
    else:
        assert m["negative_command_min"] < 0


def test_6dof_square_v4_full_6dof_only_with_tilts(square):
    m, logs = square["thesis"]
    x = logs["x"].at(V4_TIME_S)
    np.testing.assert_allclose(np.rad2deg(x[RPY]), [-18, 12, 9], atol=0.05)  # ZYX preset of 5.5.2
    np.testing.assert_allclose(x[:3], [2, 3, 1], atol=1e-3)
    assert np.linalg.norm(logs["position_error"].at(V4_TIME_S)) < 1e-3
    # At rest at V4 the body must produce f_B = R^T m g e3, with lateral components: the untilted
    # hexarotor (all thrust along z_B) cannot, so it could not hold the position at that attitude.
    cfg = scenarios.load_config(scenarios.find("ch5_6dof_square"))
    tilted = cfg.vehicle.base_params()
    wrench = design.required_wrenches(tilted, ch5.make_reference("sec_5_5_2"),
                                      [V4_TIME_S, V4_TIME_S + 0.1]).wrench_B[0]
    assert np.linalg.norm(wrench[:2]) > 0.2 * tilted.weight_N
    with pytest.raises(ValueError, match="outside the range"):
        solve_rotor_commands(tilted.with_tilts(0.0, 0.0), wrench)
    solve_rotor_commands(tilted, wrench, enforce_bounds=False)


def test_tilt_sweep():
    m = scenarios.run("ch5_tilt_sweep", grid_size=9, ranking_samples=30, sweep_samples=21).metrics
    alphas = [m[f"alpha_star_rad_step{k}"] for k in range(1, 7)]
    betas = [m[f"beta_star_rad_step{k}"] for k in range(1, 7)]
    assert m["amplitude_rad_step6"] == pytest.approx(math.radians(22.5))
    assert max(alphas[0], betas[0]) < 0.01  # near zero at zero amplitude
    assert np.all(np.diff(alphas) > 0)  # alpha* rises with the amplitude
    assert betas[-1] > betas[0]
    assert m["best_pattern_alternating"] == 1.0
    assert m["snopt_alpha_rad_551"] == pytest.approx(m["ipopt_alpha_rad_551"], abs=2e-3)
    assert any(v == 0.0 for k, v in m.items() if k.startswith("feasible_"))  # infeasible ones marked
    assert all(f"objective_{k[len('feasible_'):]}" not in m for k, v in m.items()
               if k.startswith("feasible_") and v == 0.0)


def test_bad_config_raises():
    with pytest.raises(ValueError, match="trajectory"):
        ch5.Ch5TrackingConfig(trajectory="loop")
    with pytest.raises(ValueError, match="alpha_deg"):
        ch5.Ch5VehicleConfig(alpha_deg=95.0)
    with pytest.raises(ValueError, match="rank 4"):
        scenarios.run("ch5_reorient_hover", duration_s=0.1,
                      vehicle=ch5.Ch5VehicleConfig(alpha_deg=0.0, beta_deg=0.0))


@pytest.mark.parametrize("name", ["ch5_prototype_hover_reorient", "ch5_prototype_6dof"])
def test_prototype_scenarios(name):
    m = scenarios.run(name).metrics
    # Thesis (sec 5.7, real flights): position error < 5 cm, orientation error up to 0.1 rad.
    assert m["max_position_error_m"] < 0.05
    assert m["max_orientation_error_rad"] < 0.1
    assert m["rotor_command_min"] >= 0
