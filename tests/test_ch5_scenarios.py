"""Chapter-5 scenario regression tests (issue #5 checks) on the station.

Every scenario runs as scenarios/ch5.yaml defines it, once per session (the ``catalogue_run`` fixture; the
golden comparison reads the same runs). Errors are recomputed here from the logged state and the
scenario's own reference.
"""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hri import design, scenarios
from drake_hri.analysis import RunData
from drake_hri.analysis.feedback_linearization import orientation_errors, tracking_errors
from drake_hri.geometry import solve_rotor_commands
from drake_hri.plant import RPY
from drake_hri.scenarios import loading
from drake_hri.station.parts import make_reference, vehicle_params

VEHICLE = "hexarotor"


def _reference(result):
    return make_reference(result.scenario.vehicles[VEHICLE].reference)


def _errors(result):
    return tracking_errors(result.logs[f"{VEHICLE}/x"], _reference(result))


@pytest.fixture(scope="module")
def reorient(catalogue_run):
    return {"thesis": catalogue_run("ch5_reorient_hover"), "feasible": catalogue_run("ch5_reorient_hover_feasible")}


@pytest.fixture(scope="module")
def square(catalogue_run):
    return {"thesis": catalogue_run("ch5_6dof_square"), "feasible": catalogue_run("ch5_6dof_square_feasible")}


def test_orientation_error_is_the_rotation_angle():
    # R = R_d Rx(theta): the angle of R_d^T R is theta, also where 1 - cos is lost to rounding.
    rpy_d = np.array([0.3, -0.2, 1.1])
    R_d = RollPitchYaw(rpy_d).ToRotationMatrix()
    for theta in (1e-7, 1e-4, 0.3, 2.5):
        rpy = RollPitchYaw(R_d @ RotationMatrix.MakeXRotation(theta)).vector()
        assert orientation_errors([rpy], [rpy_d])[0] == pytest.approx(theta, rel=1e-6)


@pytest.mark.parametrize("variant", ["thesis", "feasible"])
def test_reorient_hover_before_disturbance(reorient, variant):
    r = reorient[variant]
    m = r.metrics
    # Issue: noise-free at 1 kHz, 0-4 s (reorientation under way): position < 1e-4 m, orientation < 1e-4 rad.
    assert m["max_position_error_m_free"] < 1e-4
    assert m["max_orientation_error_rad_free"] < 1e-4
    x = r.logs[f"{VEHICLE}/x"]
    assert np.abs(np.rad2deg(x.at(4.0)[RPY])).max() > 2.0  # the vehicle is reorienting at 4 s


@pytest.mark.parametrize("variant", ["thesis", "feasible"])
def test_reorient_hover_integral_terms_recover(reorient, variant):
    r = reorient[variant]
    m = r.metrics
    errors = _errors(r)
    t = errors.t
    e_p = np.linalg.norm(errors.position, axis=1)
    e_R = errors.orientation
    # The disturbances do act (the force moves the vehicle: closed form peak 0.027 F/m = 0.043 m) ...
    assert 0.02 < e_p[(t > 4) & (t < 9)].max() < 0.1
    assert e_R[(t > 12) & (t < 18)].max() > 1e-2
    # ... and the integrals null them while the steps last, and after each window.
    assert e_p[(t > 8.5) & (t < 9.0)].max() < 1e-3
    assert e_R[(t > 17.5) & (t < 18.0)].max() < 1e-2
    assert m["final_position_error_m"] < 1e-4 and m["final_orientation_error_rad"] < 1e-4


def test_reorient_hover_thesis_tilts_need_negative_commands(reorient):
    m = reorient["thesis"].metrics
    assert m["negative_command_min"] < 0
    assert {m.get("negative_command_min_rotor3", 0.0) < 0, m.get("negative_command_min_rotor6", 0.0) < 0} == {True}
    assert 0 <= m["negative_command_t_first_s"] <= m["negative_command_t_last_s"]
    assert m["alpha_rad"] == pytest.approx(math.radians(13.6))


def test_reorient_hover_feasible_never_negative(reorient):
    m = reorient["feasible"].metrics
    assert m["rotor_command_min"] >= 0
    assert "negative_command_min" not in m
    assert m["saturated_fraction"] == 0.0 and m["rotor_command_max_over_u_max"] <= 1.0
    assert 0 < m["alpha_rad"] < math.pi / 2 and 0 < m["beta_rad"] < math.pi / 2


def test_reorient_hover_continuous_controller():
    # Controller evaluated continuously: only integration error is left (thesis zoom: ~1e-9 m).
    m = scenarios.run("ch5_reorient_hover", duration_s=3.0, progress=False,
                      overrides_yaml=f"{{vehicles: {{{VEHICLE}: {{controller: {{period_s: 0.0}}}}}}}}").metrics
    assert m["max_position_error_m_free"] < 1e-7
    assert m["max_orientation_error_rad_free"] < 1e-7


@pytest.mark.parametrize("variant", ["thesis", "feasible"])
def test_6dof_square_errors(square, variant):
    m = square[variant].metrics
    assert m["max_position_error_m"] < 1e-3  # issue bound (thesis: ~1e-5)
    assert m["max_orientation_error_rad"] < 1e-3
    if variant == "feasible":
        assert m["rotor_command_min"] >= 0
    else:
        assert m["negative_command_min"] < 0


def test_6dof_square_v4_full_6dof_only_with_tilts(square):
    r = square["thesis"]
    reference = _reference(r)
    v4_time_s = float(reference.segment_start_times[3])
    x = r.logs[f"{VEHICLE}/x"].at(v4_time_s)
    np.testing.assert_allclose(np.rad2deg(x[RPY]), [-18, 12, 9], atol=0.05)  # ZYX preset of 5.5.2
    np.testing.assert_allclose(x[:3], [2, 3, 1], atol=1e-3)
    errors = _errors(r)
    assert np.linalg.norm([np.interp(v4_time_s, errors.t, errors.position[:, k]) for k in range(3)]) < 1e-3
    # At rest at V4 the body must produce f_B = R^T m g e3, with lateral components: the untilted
    # hexarotor (all thrust along z_B) cannot, so it could not hold the position at that attitude.
    tilted, _ = vehicle_params(r.scenario.vehicles[VEHICLE].vehicle)
    wrench = design.required_wrenches(tilted, reference, [v4_time_s, v4_time_s + 0.1]).wrench_B[0]
    assert np.linalg.norm(wrench[:2]) > 0.2 * tilted.weight_N
    with pytest.raises(ValueError, match="outside the range"):
        solve_rotor_commands(tilted.with_tilts(0.0, 0.0), wrench)
    solve_rotor_commands(tilted, wrench, enforce_bounds=False)


def test_tilt_sweep():
    m = scenarios.run("ch5_tilt_sweep", progress=False,
                      overrides_yaml="{analysis: {resolution: {grid_size: 9, ranking_samples: 30, "
                                    "sweep_samples: 21}}}").metrics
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


def _vehicle_override(yaml_body: str) -> str:
    return f"{{vehicles: {{{VEHICLE}: {yaml_body}}}}}"


def test_bad_config_raises():
    with pytest.raises(ValueError, match="order = 'XZY'"):
        scenarios.run("ch5_reorient_hover", duration_s=0.1, progress=False,
                      overrides_yaml=_vehicle_override("{reference: {euler_order: XZY}}"))
    with pytest.raises(ValueError, match="alpha_deg"):
        scenarios.run("ch5_reorient_hover", duration_s=0.1, progress=False,
                      overrides_yaml=_vehicle_override("{vehicle: {alpha_deg: 95.0}}"))
    with pytest.raises(ValueError, match="rank 4"):
        scenarios.run("ch5_reorient_hover", duration_s=0.1, progress=False,
                      overrides_yaml=_vehicle_override("{vehicle: {alpha_deg: 0.0, beta_deg: 0.0}}"))
    with pytest.raises(ValueError, match="analysis.vehicle = 'quad'"):
        scenarios.run("ch5_reorient_hover", duration_s=0.1, progress=False,
                      overrides_yaml="{analysis: {vehicle: quad}}")
    for field, value in (("max_amplitude_deg", "95.0"), ("resolution", "{grid_size: 3}"), ("base", "table_6_1")):
        study = loading.load("ch5_tilt_sweep", overrides_yaml=f"{{analysis: {{{field}: {value}}}}}")
        with pytest.raises(ValueError, match=f"analysis.{field}(.grid_size)? = "):
            study.analysis.evaluate(RunData(scenario=study, loops={}, logs={}))


@pytest.mark.parametrize("name", ["ch5_prototype_hover_reorient", "ch5_prototype_6dof"])
def test_prototype_scenarios(name, catalogue_run):
    m = catalogue_run(name).metrics
    # Thesis (sec 5.7, real flights): position error < 5 cm, orientation error up to 0.1 rad.
    assert m["max_position_error_m"] < 0.05
    assert m["max_orientation_error_rad"] < 0.1
    assert m["rotor_command_min"] >= 0
