"""Chapter 2 scenarios against the thesis' numbers (sec 2.5 simulations, sec 2.6 experiments).

Thesis numbers: 2.5.1 max error 0.35 m -> 0.05 m, settling > 4 s -> < 1 s; 2.5.3 > 0.5 m -> < 0.05 m;
2.5.4 > 0.4 m -> < 0.05 m; 2.6 estimates matching the applied loads. The issue's acceptance bounds are
asserted: compensated error <= 0.08 m and <= 1/4 of the uncompensated one, etc.
"""

import numpy as np
import pytest

import drake_hri.scenarios as scenarios
from drake_hri.analysis.near_hover import steady_segments
from drake_hri.station.config import NearHover

K_I = 10.0


@pytest.fixture(scope="module")
def hover_constant(catalogue_run):
    return catalogue_run("ch2_hover_constant_wind")


@pytest.fixture(scope="module")
def track_constant(catalogue_run):
    return catalogue_run("ch2_track_constant_wind")


@pytest.fixture(scope="module")
def track_varying(catalogue_run):
    return catalogue_run("ch2_track_varying_wind")


def _assert_compensation_wins(m, bound_m=0.08):
    comp, uncomp = m["max_position_error_compensated_m"], m["max_position_error_uncompensated_m"]
    assert comp <= bound_m, comp
    assert comp <= 0.25 * uncomp, (comp, uncomp)


def test_2_5_1_hover_constant_wind(hover_constant):
    m = hover_constant.metrics
    _assert_compensation_wins(m)
    assert m["max_position_error_uncompensated_m"] > 0.2  # the thesis' order (0.35 m)
    assert m["settling_time_compensated_s"] <= 1.5
    assert m["settling_time_uncompensated_s"] > 4.0


def test_2_5_1_observer_step(hover_constant):
    m = hover_constant.metrics
    assert abs(m["estimate_time_constant_s"] - 1 / K_I) <= 0.02 / K_I
    F = np.linalg.norm([1.38, 1.38, -0.42])
    assert m["estimate_peak_steady_error_N"] <= 1e-3 * F


def test_2_5_2_hover_varying_wind(catalogue_run):
    m = catalogue_run("ch2_hover_varying_wind").metrics
    _assert_compensation_wins(m)


def test_2_5_3_track_constant_wind(track_constant):
    m = track_constant.metrics
    _assert_compensation_wins(m)
    # The estimate while flying the trajectory: within 1 % of the applied force at every sample.
    assert m["estimate_peak_steady_error_N"] <= 0.01 * np.linalg.norm([1.38, 1.38, -0.42])


def test_2_5_3_logs_hold_a_real_trajectory(track_constant):
    ref = track_constant.logs["compensated/desired_position"]
    for waypoint, t in (([2, 0, 2], 18.0), ([2, 2, 1], 31.0), ([0, 2, 2], 44.0)):
        np.testing.assert_allclose(ref.at(t)[:3], waypoint, atol=0.05)
    assert np.linalg.norm(ref.at(38.5)[3:6]) > 0.2  # still moving when the wind starts [m/s]


def test_2_5_3_no_wind_residual_is_below_0_01_N():
    scenario = scenarios.load("ch2_track_constant_wind")
    del scenario.vehicles["uncompensated"]
    scenario.vehicles["compensated"].disturbances = []
    result = scenarios.run_scenario(scenario, progress=False)
    F = result.logs["compensated/F_ext_W"].values
    tau = result.logs["compensated/wrench_ext_H"].values[:, 3:]
    assert np.abs(F).max() < 0.01 and np.abs(tau).max() < 0.001


def test_2_5_4_track_varying_wind(track_varying):
    _assert_compensation_wins(track_varying.metrics)


def _segment_means(result):
    t = result.logs["compensated/F_ext_W"].t
    est = np.hstack([result.logs["compensated/F_ext_W"].values,
                     result.logs["compensated/wrench_ext_H"].values[:, 3:]])
    truth = result.logs["compensated/disturbance_true"].values
    steps = result.scenario.vehicles["compensated"].wrench_steps()
    for a, b in steady_segments(steps, result.scenario.duration_s, result.scenario.analysis.steady_after_s):
        k = (t >= a) & (t < b)
        yield truth[k].mean(axis=0), est[k].mean(axis=0)


def test_2_6_force_experiment_with_noise(catalogue_run):
    result = catalogue_run("ch2_force_experiment")
    assert result.scenario.vehicles["compensated"].measurement.noise.velocity_mps > 0
    segments = list(_segment_means(result))
    assert len(segments) == 10
    for applied, estimated in segments:
        assert np.abs(estimated[:3] - applied[:3]).max() < 0.1, (applied, estimated)
        assert np.abs(estimated[3:]).max() < 0.01
    assert result.metrics["estimate_steady_error_N"] < 0.1


def test_2_6_torque_experiment_with_noise(catalogue_run):
    result = catalogue_run("ch2_torque_experiment")
    seen = set()
    for applied, estimated in _segment_means(result):
        assert np.abs(estimated[3:] - applied[3:]).max() < 0.01
        assert np.abs(estimated[:3] - applied[:3]).max() < 0.1
        axis = int(np.argmax(np.abs(applied[3:])))
        if abs(applied[3 + axis]) > 0.09:
            seen.add(axis)
            np.testing.assert_allclose(applied[3 + axis], 0.027 * 9.81 * 0.375, rtol=1e-3)
            off = [i for i in range(3) if i != axis]
            assert np.abs(estimated[3:][off]).max() < 0.01  # off-axis torques near zero
    assert seen == {0, 2}


@pytest.mark.parametrize("override, field", [
    ("duration_s: 0.0", "duration_s"),
    ("vehicles: {compensated: {observer: null}}", "vehicles.compensated.controller"),
    ("vehicles: {compensated: {reference: !Waypoints {points_m: [[0, 0, 1]]}}}", "reference.points_m"),
    ("vehicles: {compensated: {controller: !NearHover {gains: {period_s: -1.0}}}}", "period_s"),
    ("vehicles: {compensated: {controller: !NearHoverr {}}}", "did you mean !NearHover"),
])
def test_bad_scenario_raises_naming_the_field(override, field):
    from drake_hri.station import BuildScenario
    with pytest.raises(ValueError, match=field.replace("!", ".")):
        BuildScenario(scenarios.load("ch2_hover_constant_wind", override))


def test_every_ch2_scenario_loads():
    names = [n for n in scenarios.catalog() if n.startswith("ch2_")]
    assert sorted(names) == sorted(["ch2_hover_constant_wind", "ch2_hover_varying_wind",
                                    "ch2_track_constant_wind", "ch2_track_varying_wind",
                                    "ch2_force_experiment", "ch2_torque_experiment"])
    for n in names:
        scenario = scenarios.load(n)
        assert all(isinstance(v.controller, NearHover) for v in scenario.vehicles.values())
        assert scenario.vehicles["compensated"].controller.compensate
