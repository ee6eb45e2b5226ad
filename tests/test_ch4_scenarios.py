"""Regression tests of the chapter-4 scenarios against the issue's checks (sec 4.4 of the thesis).

``ch4_astc_vs_stc`` flies the ``ch4_astc_robustness`` loop twice in one diagram (ASTC and STC); the test runs
it once and reads the robustness checks from its ASTC vehicle, after checking that the ASTC vehicle's loop is
the robustness scenario's (so that half *is* the robustness run).
"""

import numpy as np
import pytest

from drake_hri import scenarios
from drake_hri.analysis import astc as ch4
from drake_hri.analysis.series import TimeSeries
from drake_hri.params import MultirotorParams, save_dataclass
from drake_hri.station import BuildScenario


@pytest.fixture(scope="module")
def nominal(catalogue_run):
    return catalogue_run("ch4_astc_nominal")


@pytest.fixture(scope="module")
def comparison(catalogue_run):
    return catalogue_run("ch4_astc_vs_stc")


@pytest.fixture(scope="module")
def config():
    """The robustness run's loop (the ASTC vehicle of the comparison)."""
    return scenarios.load("ch4_astc_robustness").vehicles["quadrotor"]


def test_robustness_and_comparison_share_one_configuration(config):
    other = scenarios.load("ch4_astc_vs_stc").vehicles["astc"]
    assert save_dataclass(config) == save_dataclass(other)
    # The thesis' setup (sec 4.4.2): 10 % model error, 1 m initial z error, the three force steps.
    assert config.controller.model_mass_error == 0.1 and config.controller.model_inertia_error == 0.1
    assert config.initial_state.position_offset_m == [0.0, 0.0, 1.0]
    steps = config.wrench_steps()
    forces = sorted(np.abs(np.sum([s.force_N for s in steps], axis=0)))
    assert forces == [1.0, 2.0, 3.0]
    assert len({s.t_start_s for s in steps}) == 3 and len({s.t_end_s for s in steps}) == 3


def test_noise_free_exact_model_tracks_the_sinusoid_within_a_millimetre(nominal):
    """Issue check: feedforward carries the motion; error < 1e-3 m after the 4 s ramp-in (window [5, 8] s)."""
    assert nominal.metrics["max_position_error_m"] < 1e-3
    # The sinusoid is the thesis' aggressive one: about 20 deg of roll and pitch (atan(A w^2 / g) = 20.2).
    assert 18.0 < nominal.metrics["max_tilt_deg"] < 23.0


def test_astc_converges_from_the_initial_error_and_tracks_through_the_disturbances(comparison, config):
    m = comparison.metrics
    e = np.linalg.norm(ch4.position_error(_half(comparison, "astc")), axis=1)
    assert e[0] == pytest.approx(1.0, abs=1e-6)
    # Issue check: RMS error after the transient (window [6, 30] s) below 5 cm.
    assert m["rms_position_error_m_astc"] < 0.05
    assert m["max_position_error_m_astc"] < 0.2


def _half(result, name):
    return {k[len(name) + 1:]: v for k, v in result.logs.items() if k.startswith(name + "/")}


def test_adaptive_gains_rise_at_each_force_step_and_fall_back(comparison, config):
    """At every application and removal of a force step, alpha of the step's axis at least doubles within
    1 s (over its noise-driven baseline, the median before the first step) and is back below 1.5 times the
    baseline 1 to 2 s later (median)."""
    alpha = _half(comparison, "astc")["alpha"]
    for step in config.wrench_steps():
        axis = int(np.argmax(np.abs(step.force_N)))
        baseline = comparison.metrics[f"alpha_baseline_{ch4.CHANNELS[axis]}_astc"]
        for t_event in (step.t_start_s, step.t_end_s):
            peak = np.max(alpha.window(t_event, t_event + 1.0).values[:, axis])
            after = np.median(alpha.window(t_event + 1.0, t_event + 2.0).values[:, axis])
            assert peak > 2.0 * baseline, (t_event, axis, peak, baseline)
            assert after < 1.5 * baseline, (t_event, axis, after, baseline)


def test_noise_driven_gain_matches_the_median_of_the_sliding_variable_noise(comparison, config):
    """Before the first force step the ASTC's z gain rests where mu = 4 alpha T_e (4.28) equals the median
    of |sigma_z|, and the measurement noise sets it: sigma_z = e''' + l3 e'' + l2 e' + l1 e sees
    l1 n_p + l2 n_v + l3 n_a (the gyro reaches the z jerk only through sin(tilt) <= 0.34, under 3 %), so
    alpha* = 0.6745 std / (4 T_e). This couples the noise level to the chattering ratio."""
    astc = config.controller.params
    noise = config.measurement.noise
    std = np.sqrt((astc.lambda_1[2] * noise.position_m) ** 2
                  + (astc.lambda_2[2] * noise.velocity_mps) ** 2
                  + (astc.lambda_3[2] * config.measurement.acceleration_std_mps2) ** 2)
    predicted = 0.6744897501960817 * std / (4.0 * astc.sampling_time_s)
    assert comparison.metrics["alpha_baseline_z_astc"] == pytest.approx(predicted, rel=0.15)


def test_stc_chatters_at_least_three_times_more(comparison):
    m = comparison.metrics
    assert m["chattering_index_stc"] >= 3.0 * m["chattering_index_astc"]
    assert m["alpha_peak_x_stc"] == 20.0 and m["alpha_peak_psi_stc"] == 2.0


def test_every_metric_appears_for_both_controllers(comparison):
    keys = set(comparison.metrics)
    base = {"rms_position_error_m", "max_position_error_m", "yaw_rms_error_rad", "chattering_index",
            "alpha_peak_x", "alpha_peak_y", "alpha_peak_z", "alpha_peak_psi", "position_error_hf_rms_m"}
    for name in ("astc", "stc"):
        assert {f"{k}_{name}" for k in base} <= keys
    assert set(comparison.figures) >= {"inputs_astc_vs_stc", "errors_astc_vs_stc"}


def test_astc_tracking_error_within_a_quarter_of_the_stc(comparison):
    """Sec 4.4.3 as the model supports it (docs/deviations.md, chapter 4): the RMS errors over [6, 30] s are
    set by the responses to the force steps, which both controllers reject; the ASTC's is within 25 % of
    the STC's (the thesis' "the STC's error is not smaller" cannot hold together with the chattering)."""
    m = comparison.metrics
    assert abs(m["rms_position_error_m_astc"] / m["rms_position_error_m_stc"] - 1.0) <= 0.25


def test_high_frequency_tracking_error_is_reported_for_both(comparison):
    """The "noisy tracking" of sec 4.4.3 as a number for each controller, whatever it shows: finite, and
    (being the part above ~30 Hz of e_p) far below the RMS error the force steps leave."""
    m = comparison.metrics
    for name in ("astc", "stc"):
        hf = m[f"position_error_hf_rms_m_{name}"]
        assert np.isfinite(hf) and 0.0 < hf < 0.01 * m[f"rms_position_error_m_{name}"]


def test_high_frequency_part_of_known_signals():
    """A cubic has no high-frequency part (the quadratic fit on a symmetric window is exact for it); a
    250 Hz sinusoid, 12.5 periods per 50 ms window, passes (RMS within 5 %); 5 Hz is removed (< 1 %)."""
    t = np.arange(0.0, 1.0, 1e-3)
    cubic = 1.0 + 2.0 * t - 3.0 * t ** 2 + 0.5 * t ** 3
    fast = 0.01 * np.sin(2 * np.pi * 250.0 * t)
    slow = np.sin(2 * np.pi * 5.0 * t)
    hf = ch4.high_frequency_part(np.column_stack([cubic, fast, slow]), 51)
    assert hf.shape == (len(t) - 50, 3)
    assert np.max(np.abs(hf[:, 0])) < 1e-12
    assert np.sqrt(np.mean(hf[:, 1] ** 2)) == pytest.approx(0.01 / np.sqrt(2.0), rel=0.05)
    assert np.sqrt(np.mean(hf[:, 2] ** 2)) < 0.01 / np.sqrt(2.0)
    for bad in (4, 50, 2.0):
        with pytest.raises(ValueError, match="span_samples"):
            ch4.high_frequency_part(np.zeros((100, 1)), bad)


def test_chattering_index_of_a_known_signal():
    """TV per second of a thrust ramp and a torque square wave, normalised by hand."""
    plant = MultirotorParams.thesis_table_4_1()
    t = np.arange(0.0, 2.0 + 1e-9, 1e-3)
    values = np.zeros((len(t), 4))
    values[:, 0] = plant.weight_N * (1.0 + 0.5 * t)          # TV = 0.5 m g per s
    values[:, 1] = 0.01 * np.sign(np.sin(2 * np.pi * 5 * t + 0.1))  # 10 switches of 0.02 N m per s
    series = TimeSeries(t, values, ("rho", "tau_x", "tau_y", "tau_z"), "N")
    rotor = plant.rotors[0]
    tau_max = rotor.k_f * rotor.arm_length_m * float(np.max(plant.u_max))
    expected = 0.5 + 10 * 0.02 / tau_max
    assert ch4.chattering_index(series, plant, 0.0, 2.0) == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("override, message", [
    ("{vehicles: {quadrotor: {controller: {model_mass_error: 1.0}}}}", "vehicles.quadrotor.controller.model_mass_error"),
    ("{analysis: {transient_s: 40.0}}", r"analysis.transient_s: 40.0; must lie in \[0, duration_s"),
    ("{vehicles: {quadrotor: {controller: !Stc {alpha: [20.0]}}}}", "vehicles.quadrotor.controller.alpha"),
    ("{vehicles: {quadrotor: {reference: !Spiral {}}}}", "unknown tag !Spiral"),
])
def test_bad_values_are_refused_naming_the_field(override, message):
    from drake_hri.scenarios import run_scenario
    with pytest.raises(ValueError, match=message):
        scenario = scenarios.load("ch4_astc_robustness", override, duration_s=0.5)
        BuildScenario(scenario)
        run_scenario(scenario, progress=False)
