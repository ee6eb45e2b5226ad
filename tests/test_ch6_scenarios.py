"""Chapter-6 scenario regression tests: the claims of sec 6.4.1 and 6.4.2 on the scenarios of ch6.yaml.

``ch6_hri_fully_actuated`` and ``ch6_fully_vs_underactuated`` run as ch6.yaml defines them (the full thesis
timelines), once per session (``catalogue_run``, shared with the golden comparison). ``ch6_astc_vs_stc``
flies the ``ch6_hri_fully_actuated`` loop with the ASTC and then with the STC; its ASTC half must be that run
exactly (same loop, same metrics). Oracles are computed here from the configuration (the admittance driven
by a first-order estimate of the applied step, (6.11) with (6.15)/(6.16)), never pasted from a run.
"""

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from drake_hri import scenarios
from drake_hri.analysis import interaction
from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams, save_dataclass
from drake_hri.station import BuildScenario
from drake_hri.station import config as cfg

K = 5.0  # observer gain K_h of table 6.1 (1/s)
CH6_YAML = pathlib.Path(scenarios.find("ch6_hri_fully_actuated").path)


@pytest.fixture(scope="module")
def hri(catalogue_run):
    r = catalogue_run("ch6_hri_fully_actuated")
    return r.metrics, r.logs


@pytest.fixture(scope="module")
def cmp(catalogue_run):
    r = catalogue_run("ch6_fully_vs_underactuated")
    return r.metrics, r.logs


def _loop(name, vehicle="hexarotor"):
    return scenarios.load(name).vehicles[vehicle]


def admittance_oracle(magnitude, M, D, t_push, t_total, dt=1e-4):
    """(e(t_push), e'(t_push), e(t_total) - e(t_push)) of M e'' + D e' = r, r' = K (A 1[t < t_push] - r),
    from rest: the deviation of (6.15)/(6.16) driven by the observer's estimate (6.11) of a step."""
    e = v = r = 0.0
    out = None
    n = int(round(t_total / dt))
    for k in range(n + 1):
        t = k * dt
        if out is None and t >= t_push - 1e-12:
            out = (e, v)
        if k == n:
            break
        applied = magnitude if t < t_push else 0.0
        # Exact updates of the first-order estimate; semi-implicit Euler of the mass-damper (dt = 0.1 ms).
        r = applied + (r - applied) * math.exp(-K * dt)
        v += dt * (r - D * v) / M
        e += dt * v
    return out[0], out[1], e - out[0]


def _change(values, t, t0, t1):
    return values[np.argmax(t >= t1)] - values[np.argmax(t >= t0)]


def test_force_window_moves_position_reference_only(hri):
    metrics, logs = hri
    loop = _loop("ch6_hri_fully_actuated")
    step = loop.wrench_steps()[0]
    t = logs["hexarotor/x"].t
    dev_p = logs["hexarotor/position_deviation"].values[:, :3]
    dev_theta = logs["hexarotor/attitude_reference"].values[:, :3] - logs["hexarotor/desired_attitude"].values[:, :3]
    F = float(np.linalg.norm(step.force_N))
    e_push, _, _ = admittance_oracle(F, loop.admittance.mass_kg, loop.admittance.damping_Nspm,
                                     step.t_end_s - step.t_start_s, step.t_end_s - step.t_start_s)
    dp = np.linalg.norm(_change(dev_p, t, step.t_start_s, step.t_end_s))
    # The attitude is constant during this window, so F_W = R F_B is constant and every component of the
    # deviation follows the scalar oracle; 2 % covers the estimator's sampling (1 ms) and the 10 ms log.
    assert dp == pytest.approx(e_push, rel=0.02)
    assert metrics["force_delta_p_ref_m"] == pytest.approx(dp, rel=1e-6)
    # "the reference orientation does not change": a spurious torque estimate of the observer's quadrature
    # error only; 1e-3 rad is 0.2 % of the change one torque window produces (next test).
    dtheta = np.abs(_change(dev_theta, t, step.t_start_s, step.t_end_s + 5.0)).max()
    assert dtheta < 1e-3


def test_torque_window_moves_orientation_reference_only(hri):
    metrics, logs = hri
    loop = _loop("ch6_hri_fully_actuated")
    force, torque = loop.wrench_steps()[0], loop.wrench_steps()[1]
    t = logs["hexarotor/x"].t
    dev_p = logs["hexarotor/position_deviation"].values[:, :3]
    dev_theta = logs["hexarotor/attitude_reference"].values[:, :3] - logs["hexarotor/desired_attitude"].values[:, :3]
    T_push = torque.t_end_s - torque.t_start_s
    dtheta = _change(dev_theta, t, torque.t_start_s, torque.t_end_s)
    orientation = loop.orientation_admittance
    for k, tau in enumerate(torque.torque_Nm):
        expected, _, _ = admittance_oracle(tau, orientation.inertia_kgm2, orientation.damping_Nmsprad, T_push, T_push)
        assert dtheta[k] == pytest.approx(expected, rel=0.02)
    # "the reference position remains unchanged": it only coasts on the velocity the force window left,
    # decaying as exp(-D t / M) -- the oracle's drift from t_off(force) + gap to + T_push, +10 % and 2 mm.
    F = float(np.linalg.norm(force.force_N))
    M, D = loop.admittance.mass_kg, loop.admittance.damping_Nspm
    gap = torque.t_start_s - force.t_end_s
    _, _, drift_to_start = admittance_oracle(F, M, D, force.t_end_s - force.t_start_s,
                                             force.t_end_s - force.t_start_s + gap)
    _, _, drift_to_end = admittance_oracle(F, M, D, force.t_end_s - force.t_start_s,
                                           force.t_end_s - force.t_start_s + gap + T_push)
    dp = np.linalg.norm(_change(dev_p, t, torque.t_start_s, torque.t_end_s))
    assert dp < 1.1 * (drift_to_end - drift_to_start) + 2e-3
    assert dp < 0.01 * metrics["force_delta_p_ref_m"]


def test_both_window_moves_both_references(hri):
    metrics, _ = hri
    assert metrics["both_delta_p_ref_m"] > 0.25 * metrics["force_delta_p_ref_m"]
    assert metrics["both_delta_theta_ref_rad"] > 0.5 * metrics["torque_delta_theta_ref_rad"]


def test_the_comparison_flies_the_sec_6_4_1_configuration():
    a, b = scenarios.load("ch6_astc_vs_stc"), scenarios.load("ch6_hri_fully_actuated")
    assert save_dataclass(a.vehicles["hexarotor"]) == save_dataclass(b.vehicles["hexarotor"])
    assert a.duration_s == b.duration_s and a.fast_logs == b.fast_logs and a.log_period_s == b.log_period_s


def test_estimate_reaches_95_percent_and_converges_within_1s(hri):
    metrics, logs = hri
    t = logs["hexarotor/x"].t
    rates = logs["hexarotor/attitude_reference"].values[:, 3:6]
    # (6.11) is a first-order lag of gain K: 95 % at ln(20) / K = 0.60 s after each step, within 0.05 s (the
    # thesis' "suddenly > 95 %" needs K >> 5; docs/deviations.md); 1 % left 1 s after it (exp(-5) = 0.7 %).
    for w in ("force", "torque"):
        assert abs(metrics[f"{w}_estimate_t95_s"] - math.log(20.0) / K) <= 0.05, w
        assert metrics[f"{w}_estimate_rel_error_after_1s"] <= 0.01, w
    # In the "both" window the body-fixed force turns with the vehicle (|w| up to w_max), which the estimate
    # follows with a lag of about |w| |F| / K (a few % of each component): 95 % within the thesis' 1 s.
    both = _loop("ch6_hri_fully_actuated").wrench_steps()[2]
    inside = (t >= both.t_start_s) & (t < both.t_end_s)
    w_max = np.linalg.norm(rates[inside], axis=1).max()
    assert metrics["both_estimate_t95_s"] < 1.0
    # After 1 s the lag leaves exp(-K) = 0.7 % of a constant step (+ the rotation lag in "both").
    assert metrics["force_estimate_rel_error_after_1s"] < math.exp(-K) + 0.005
    assert metrics["torque_estimate_rel_error_after_1s"] < math.exp(-K) + 0.005
    assert metrics["both_estimate_rel_error_after_1s"] < math.exp(-K) + w_max / K + 0.005


def test_force_and_torque_channels_are_decoupled(hri):
    """During the force-only window the reference orientation does not move and the torque fed to the
    orientation admittance stays below 1e-4 N m; during the torque-only window the force fed to the
    position admittance stays below 1e-3 N (both after the observer's 1 s convergence)."""
    metrics, _ = hri
    assert metrics["force_delta_theta_ref_rad"] < 1e-9
    assert metrics["force_window_max_torque_input_Nm"] < 1e-4
    assert metrics["torque_window_max_force_input_N"] < 1e-3


def test_tracking_errors_remain_limited(hri):
    metrics, _ = hri
    assert metrics["max_position_error_m"] < 0.01
    assert metrics["max_orientation_error_rad"] < 0.02
    # "the errors remain very limited" (no number printed): below 1 % of the 27 m the force window moves the
    # reference, and below 10 % of the 0.5 rad one torque window turns it.
    assert metrics["max_position_error_m"] < 0.01 * metrics["force_delta_p_ref_m"]
    assert metrics["max_orientation_error_rad"] < 0.1 * metrics["torque_delta_theta_ref_rad"]


def test_fully_actuated_attitude_stays_still_while_the_quadrotor_tilts(cmp):
    metrics, logs = cmp
    loop = _loop("ch6_fully_vs_underactuated", "quadrotor")
    step = loop.wrench_steps()[0]
    # Both references move the same way under the same force (same admittance, same observer).
    assert metrics["quadrotor_force_delta_p_ref_m"] == pytest.approx(metrics["hexarotor_force_delta_p_ref_m"],
                                                                     rel=0.02)
    # Hexarotor: attitude held by a fully actuated vehicle; the quadrotor must tilt.
    assert metrics["hexarotor_max_tilt_change_rad"] < 1e-6
    assert metrics["quadrotor_max_tilt_change_rad"] > 0.3
    # Both are displaced along the force (the W-frame push is constant: its direction is the window's).
    for vehicle in ("hexarotor", "quadrotor"):
        assert metrics[f"{vehicle}_force_displacement_along_force_m"] > 0.5
        assert metrics[f"{vehicle}_force_displacement_force_cosine"] > 0.99
    # Quadrotor: to follow the reference it must itself produce the admittance's horizontal damping force
    # D p_a' (the push is absorbed by M p_a'' = F_a, M = m), i.e. tilt by about atan(D |p_a'_h| / (m g)):
    # roll for y, pitch for x. Require at least half of that from the reference velocity alone.
    t = logs["quadrotor/x"].t
    v_a = logs["quadrotor/position_reference"].values[:, 3:6]
    win = (t >= step.t_start_s) & (t <= step.t_end_s + 5.0)
    m, g, D = 1.0, 9.81, loop.admittance.damping_Nspm
    assert MultirotorParams.thesis_table_6_1().mass_kg == m
    expected_roll = math.atan(D * np.abs(v_a[win, 1]).max() / (m * g))
    expected_pitch = math.atan(D * np.abs(v_a[win, 0]).max() / (m * g))
    assert metrics["quadrotor_max_roll_change_rad"] > 0.5 * expected_roll
    assert metrics["quadrotor_max_pitch_change_rad"] > 0.5 * expected_pitch
    assert metrics["quadrotor_max_tilt_change_rad"] > 100 * metrics["hexarotor_max_tilt_change_rad"]


def test_astc_chatters_at_most_a_third_of_the_stc(catalogue_run, hri):
    """Sec 6.4.1's controller against itself with adaptation off and its gains fixed at the ASTC's peak
    alpha of the same run (per channel): the STC chatters at least 3x more. The ASTC half is the sec 6.4.1
    run itself: every one of its metrics equals that run's."""
    m = catalogue_run("ch6_astc_vs_stc").metrics
    astc = {k[:-len("_astc")]: v for k, v in m.items() if k.endswith("_astc") and not k.startswith("real_time")}
    assert astc == {k: v for k, v in hri[0].items() if not k.startswith("real_time_factor")}
    assert m["chattering_index_astc"] <= m["chattering_index_stc"] / 3.0
    assert all(m[f"stc_alpha_{k}"] >= 0.1 for k in range(6))  # alpha_m of table 6.1
    assert m["stc_alpha_0"] == pytest.approx(max(catalogue_run("ch6_astc_vs_stc").logs["hexarotor/alpha_fast"]
                                                 .values[:, 0]), rel=0)


def test_chattering_index_of_a_known_signal():
    """TV per second of a force ramp and a torque square wave, normalised by the ranges over the box."""
    hexa = MultirotorParams.thesis_table_6_1()
    ranges = interaction.wrench_ranges(hexa, slice(0, 6))
    # Each component's range is the sum over rotors of |Jbar_ci| (u_max - u_min) (u_min = 0 here).
    J = allocation_matrix(hexa)
    for c in range(6):
        corners = [J[c] @ np.where(J[c] > 0, hexa.u_max, hexa.u_min), J[c] @ np.where(J[c] > 0, hexa.u_min, hexa.u_max)]
        assert ranges[c] == pytest.approx(corners[0] - corners[1], rel=1e-12)
    t = np.arange(0.0, 2.0 + 1e-9, 1e-3)
    w = np.zeros((len(t), 6))
    w[:, 2] = 9.81 + 0.5 * ranges[2] * t                         # TV = 0.5 range per s
    w[:, 4] = 0.01 * np.sign(np.sin(2 * np.pi * 5 * t + 0.1))    # 10 switches of 0.02 N m per s
    expected = 0.5 + 10 * 0.02 / ranges[4]
    assert interaction.chattering_index(t, w, ranges, 0.0, 2.0) == pytest.approx(expected, rel=0.02)


def test_window_names():
    steps = _loop("ch6_hri_fully_actuated").wrench_steps()
    assert interaction.window_names(steps) == ["force", "torque", "both"]
    assert interaction.window_names(steps[:1] * 2) == ["force", "force_2"]


def _load_edited(tmp_path, old: str, new: str, name="ch6_hri_fully_actuated"):
    text = CH6_YAML.read_text()
    assert old in text
    path = tmp_path / "ch6_edited.yaml"
    path.write_text(text.replace(old, new, 1))
    return scenarios.load(f"{path}:{name}")


@pytest.mark.parametrize("old, new, field", [
    ("admittance: {mass_kg: 1.0,", "admittance: {mass_kg: 0.0,", "admittance.mass_kg"),
    ("admittance: {mass_kg: 1.0,", "admittance: {mass_kg: -1.0,", "admittance.mass_kg"),
    ("{inertia_kgm2: 1.0,", "{inertia_kgm2: 0.0,", "orientation_admittance.inertia_kgm2"),
    ("damping_Nspm: 1.0,", "damping_Nspm: -0.1,", "admittance.damping_Nspm"),
    ("damping_Nmsprad: 1.0,", "damping_Nmsprad: -1.0,", "orientation_admittance.damping_Nmsprad"),
    ("stiffness_Npm: 0.0,", "stiffness_Npm: -1.0,", "admittance.stiffness_Npm"),
    ("stiffness_Nmprad: 0.0,", "stiffness_Nmprad: .nan,", "orientation_admittance.stiffness_Nmprad"),
])
def test_bad_admittance_parameters_name_the_field(tmp_path, old, new, field):
    with pytest.raises(ValueError, match=f"vehicles.hexarotor.{field}"):
        _load_edited(tmp_path, old, new)


def test_observer_gain_outside_the_observer_range_names_the_field(tmp_path):
    # K_h T = 5 >= pi: above the Nyquist frequency of the 1 ms estimator.
    with pytest.raises(ValueError, match=r"vehicles.hexarotor.observer.*gains_per_s"):
        _load_edited(tmp_path, "gains_per_s: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]", "gains_per_s: [5000.0] ")


def test_unknown_allocation_and_misplaced_limits_name_the_field():
    scenario = scenarios.load("ch6_hri_fully_actuated")
    loop = scenario.vehicles["hexarotor"]
    for change, match in (({"allocation": "least_squares"}, r"vehicles.hexarotor.allocation = 'least_squares'.*clip"),
                          ({"admittance": None, "admittance_limit": cfg.RotorBoxLimit()},
                           "vehicles.hexarotor.admittance_limit: needs an admittance"),
                          ({"orientation_admittance": None, "orientation_tilt_limit": cfg.HoverTiltLimit()},
                           "vehicles.hexarotor.orientation_tilt_limit: needs an orientation_admittance"),
                          ({"controller": cfg.FullyActuatedStc(alpha=[1.0, 2.0])},
                           r"vehicles.hexarotor.controller.alpha = \[1.0, 2.0\]: needs 6 gains")):
        bad = dataclasses.replace(scenario, vehicles={"hexarotor": dataclasses.replace(loop, **change)})
        with pytest.raises(ValueError, match=match):
            BuildScenario(bad)


def test_fully_actuated_loop_refuses_a_rank_deficient_vehicle():
    """rank(Jbar) < 6 given to the fully actuated controller: the quadrotor (rank 4) in the hexarotor's loop."""
    scenario = scenarios.load("ch6_hri_fully_actuated")
    quad = dataclasses.replace(scenario.vehicles["hexarotor"], vehicle=cfg.SameDynamicsQuadrotor(),
                               orientation_admittance=None)
    with pytest.raises(ValueError, match="rank 4"):
        BuildScenario(dataclasses.replace(scenario, vehicles={"quadrotor": quad}))


def test_analyses_refuse_scenarios_they_cannot_read():
    hri = scenarios.load("ch6_hri_fully_actuated")
    with pytest.raises(ValueError, match="ComparisonAnalysis needs two or more vehicles; the scenario has 1"):
        interaction.ComparisonAnalysis().validate(hri)
    with pytest.raises(ValueError, match="fast_logs = \\['wrench_cmd'\\]: !AstcVsStcAnalysis needs alpha"):
        interaction.AstcVsStcAnalysis().validate(dataclasses.replace(hri, fast_logs=["wrench_cmd"]))
    for analysis in (interaction.InteractionAnalysis(), interaction.AstcVsStcAnalysis()):
        with pytest.raises(ValueError, match=f"duration_s: 0.5; !{type(analysis).__name__} reads the run after "
                                             "the observer's convergence, 1.0 s"):
            analysis.validate(dataclasses.replace(hri, duration_s=0.5))
    with pytest.raises(ValueError, match="fast_logs = \\[\\]: !InteractionAnalysis needs wrench_cmd"):
        interaction.InteractionAnalysis().validate(dataclasses.replace(hri, fast_logs=[]))
    no_steps = dataclasses.replace(hri.vehicles["hexarotor"], disturbances=[])
    with pytest.raises(ValueError, match="vehicles.hexarotor.disturbances: !InteractionAnalysis needs"):
        interaction.InteractionAnalysis().validate(dataclasses.replace(hri, vehicles={"hexarotor": no_steps}))
    stc = dataclasses.replace(hri.vehicles["hexarotor"], controller=cfg.FullyActuatedStc())
    with pytest.raises(ValueError, match="controller: !AstcVsStcAnalysis needs !FullyActuatedAstc, not "
                                         "!FullyActuatedStc"):
        interaction.AstcVsStcAnalysis().validate(dataclasses.replace(hri, vehicles={"hexarotor": stc}))


def test_limited_admittances_are_wired_as_the_wrench_set_needs():
    """The signals ``force_input`` / ``torque_input`` are what drives each admittance (the estimate, or the
    limited force / torque), and the rotor-box limit reads the attitude reference the controller follows and
    the observer's tau_ext_B."""
    def port(p):
        """(system, port); a block the station reads through the system's published-state Selector
        (``<system>/published``, one output per block, named for it) counts as the system's own port."""
        return p.get_system().get_name().removesuffix("/published"), p.get_name()

    for name, limited in (("ch6_hri_fully_actuated", False), ("ch6_hri_fully_actuated_bounded", True)):
        diagram, handles = BuildScenario(scenarios.load(name))
        loop = handles.loops["hexarotor"]
        adm, ori = loop.systems["admittance"], loop.systems["orientation_admittance"]
        obs, allocation = loop.systems["observer"], loop.systems["allocation"]
        assert (allocation.command is not None) == limited  # the torque-priority allocation's command system
        assert port(loop.signals["force_input"]) == port(adm.F_a_limited_output if limited else obs.F_ext_W_output)
        assert port(loop.signals["torque_input"]) == port(ori.tau_a_limited_output if limited
                                                          else obs.tau_ext_B_output)
        assert (adm.limit is not None) == limited
        if limited:
            sources = {(s.get_name(), s.get_input_port(i).get_name()): port(o.get_output_port(j))
                       for (s, i), (o, j) in diagram.connection_map().items()}
            assert sources[(adm.get_name(), "attitude_reference")] == port(ori.admittance_attitude_reference_output)
            assert sources[(adm.get_name(), "tau_a")] == port(obs.tau_ext_B_output)
            assert adm.limit.margin == loop.config.admittance_limit.margin


def test_the_stc_run_follows_the_runs_progress_setting(capfd):
    """!AstcVsStcAnalysis simulates the STC itself: with progress=False (the CLI's --quiet) it prints nothing,
    as the ASTC run does not."""
    scenarios.run("ch6_astc_vs_stc", duration_s=2.0, progress=False)
    assert capfd.readouterr().err == ""
