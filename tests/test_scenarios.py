"""Scenario runner, YAML loading and checking, determinism and the drake-hri command, on short runs."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from pydrake.geometry import SceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_hri import scenarios
from drake_hri.station import BuildScenario, Scenario
from drake_hri.station.config import HoverCommand, Preset


@pytest.fixture(scope="module")
def hover_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hover")
    return scenarios.run("hover", out, progress=False), out


def test_hover_holds_to_1e6_for_both_vehicles(hover_run):
    result, _ = hover_run
    for kind in ("hexarotor", "quadrotor"):
        assert result.metrics[f"max_position_drift_m_{kind}"] < 1e-6
        assert result.metrics[f"max_attitude_drift_rad_{kind}"] < 1e-6
    assert result.metrics["real_time_factor"] > 0
    assert result.logs["hexarotor/x"].t[-1] == pytest.approx(10.0)


def test_outputs_are_written(hover_run):
    result, out = hover_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == set(result.metrics)
    assert (out / "hover_drift.png").stat().st_size > 10_000
    html = (out / "replay.html").read_text()
    assert "<html" in html.lower() and len(html) > 100_000  # the recording is embedded
    # scenario.yaml reruns the same scenario.
    from drake_hri.params import save_dataclass
    again = scenarios.load(f"{out / 'scenario.yaml'}:hover")
    assert save_dataclass(again) == save_dataclass(result.scenario)


def test_a_run_without_figures_draws_none_and_gives_the_same_metrics():
    """``figures=False`` (what a sweep asks for): no pyplot figure is open after the run, also for an analysis
    that simulates a second scenario of its own (ch6_astc_vs_stc's STC run), and the metrics are those of the
    run with figures."""
    import matplotlib.pyplot as plt
    plt.close("all")
    bare = scenarios.run("ch6_astc_vs_stc", duration_s=2.0, figures=False, progress=False)
    assert bare.figures == {} and plt.get_fignums() == []
    drawn = scenarios.run("ch6_astc_vs_stc", duration_s=2.0, progress=False)
    assert len(plt.get_fignums()) == len(drawn.figures) > 0  # the STC run's figures are not left open
    def deterministic(metrics):
        return {k: v for k, v in metrics.items() if not k.startswith("real_time_factor")}
    np.testing.assert_equal(deterministic(bare.metrics), deterministic(drawn.metrics))  # NaN equals NaN here


def test_every_catalogue_scenario_loads_and_builds():
    entries = scenarios.catalog()
    assert "hover" in entries
    for name in entries:
        scenario = scenarios.load(name)
        assert isinstance(scenario, Scenario) and scenario.description, name
        diagram, handles = BuildScenario(scenario)
        assert set(handles.loops) == set(scenario.vehicles), name
        # Nothing draws it, so no SceneGraph updates poses at every integrator stage.
        assert diagram is None or not any(isinstance(s, SceneGraph) for s in diagram.GetSystems()), name


@pytest.mark.parametrize("duration", ["0.3", "1.0e-3"])  # YAML 1.1 reads 1e-3 as text, not a number
def test_every_catalogue_scenario_runs_short_or_refuses_before_simulating(duration, monkeypatch):
    """A user's short look at any scenario: it runs and evaluates, or its analysis refuses the duration with
    a ValueError naming the field before anything is simulated; never a traceback from the analysis."""
    import matplotlib.pyplot as plt

    import drake_hri.station.scenario as station
    real_simulator = station.Simulator
    for name in sorted(scenarios.catalog()):
        made = []
        monkeypatch.setattr(station, "Simulator", lambda *a, **k: made.append(1) or real_simulator(*a, **k))
        try:
            result = scenarios.run(name, overrides_yaml=f"{{duration_s: {duration}}}", progress=False)
        except ValueError as e:
            assert not made and ("duration_s" in str(e)), (name, str(e))
            continue
        assert result.metrics and not result.partial and not result.error, name
        assert not result.logs or result.metrics["real_time_factor"] > 0, name  # ch5_tilt_sweep flies nothing
        for fig in result.figures.values():
            plt.close(fig)


def test_the_interaction_analysis_of_a_fully_actuated_loop_without_orientation_admittance():
    """Nothing then reads tau_ext_B, so nothing logs its input: the torque-input metric is left out (as for a
    quadrotor) instead of a KeyError after the run."""
    result = scenarios.run("ch6_hri_fully_actuated", overrides_yaml=(
        "{duration_s: 15.5, vehicles: {hexarotor: {orientation_admittance: null}}}"), progress=False, figures=False)
    assert not result.error and "force_window_max_force_input_N" in result.metrics  # the first window, 10-15 s
    assert "force_window_max_torque_input_Nm" not in result.metrics


def test_overrides_merge_over_the_catalogue_entry():
    scenario = scenarios.load("hover", "{duration_s: 2.5, vehicles: {quadrotor: {reference: {position_m: [0, 2, 3]}}}}",
                              random_seed=3)
    assert (scenario.duration_s, scenario.random_seed) == (2.5, 3)
    assert scenario.vehicles["quadrotor"].reference.position_m == [0, 2, 3]
    assert isinstance(scenario.vehicles["quadrotor"].controller, HoverCommand)
    assert isinstance(scenario.vehicles["hexarotor"].vehicle, Preset)


@pytest.mark.parametrize("override, message", [
    ("altitudee_m: 3.0", r"altitudee_m: unknown key; valid keys at the top level: description, thesis"),
    ("duration_s: abc", r"duration_s: 'abc' is not a number"),
    ("duration_s: .inf", r"duration_s: is inf; expected a finite number"),
    ("{vehicles: {quadrotor: {controller: !Astcc {}}}}",
     r"vehicles\.quadrotor\.controller: unknown tag !Astcc \(did you mean !Astc\?\); valid tags: !HoverCommand"),
    ("{vehicles: {quadrotor: {reference: !Hover {position_m: 1.0}}}}",
     r"vehicles\.quadrotor\.reference\.position_m: 1\.0 is not a list"),
    ("{vehicles: {quadrotor: {vehicle: {like: thesis_table_2_1}}}}",
     r"vehicles\.quadrotor\.vehicle\.like: unknown key; valid keys at vehicles\.quadrotor\.vehicle: name"),
    ("{vehicles: {quadrotor: {controller: 3}}}", r"vehicles\.quadrotor\.controller: 3 is not a mapping"),
    ("{vehicles: {quadrotor: {observer: {gains_per_s: [1, 2]}}}}",
     r"vehicles\.quadrotor\.observer\.gains_per_s.*6 entries"),
    ("[1, 2]", r"must be a YAML mapping"),
    ("{{{", r"not valid YAML"),
])
def test_bad_input_names_the_yaml_path(override, message):
    with pytest.raises(ValueError, match=message):
        scenarios.load("hover", override)


def test_scenario_files_by_path_and_errors(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("short_hover:\n  description: mine\n  duration_s: 0.5\n  vehicles:\n"
                    "    q: {vehicle: !Preset {name: thesis_table_3_1}, controller: !HoverCommand {}}\n"
                    "  analysis: !HoverDrift {}\n")
    result = scenarios.run(str(path), progress=False)
    assert result.name == "short_hover"
    assert result.logs["q/x"].t[-1] == pytest.approx(0.5)
    assert result.metrics["max_position_drift_m_q"] < 1e-6
    with pytest.raises(ValueError, match="no such scenario file"):
        scenarios.find(str(tmp_path / "none.yaml"))
    with pytest.raises(ValueError, match=r"unknown scenario 'hovr' \(did you mean hover\?\)"):
        scenarios.find("hovr")
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(ValueError, match="found nothing"):
        scenarios.find(str(tmp_path / "empty.yaml"))


def test_an_edited_scenario_file_is_read_again(tmp_path):
    """Parsed files are kept between calls; a file changed on disk (size or mtime) is parsed anew, and what a
    caller does to the mapping it gets never reaches the next caller."""
    import os
    path = tmp_path / "mine.yaml"
    path.write_text("a: {description: one, duration_s: 0.5}\n")
    first = scenarios.find(str(path))
    first.raw["description"] = "changed by the caller"
    assert scenarios.find(str(path)).raw["description"] == "one"
    path.write_text("a: {description: two, duration_s: 0.5}\n")
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # same size: only the mtime tells
    assert scenarios.find(str(path)).raw["description"] == "two"


def test_same_seed_same_run_other_seed_other_noise():
    short = "{duration_s: 0.5}"
    a = scenarios.run("ch2_force_experiment", overrides_yaml=short, progress=False)
    b = scenarios.run("ch2_force_experiment", overrides_yaml=short, progress=False)
    c = scenarios.run("ch2_force_experiment", overrides_yaml=short, random_seed=7, progress=False)
    x_a, x_b, x_c = (r.logs["compensated/x_measured"].values for r in (a, b, c))
    np.testing.assert_array_equal(x_a, x_b)
    assert {k: v for k, v in a.metrics.items() if not k.startswith("real_time_factor")} == \
        {k: v for k, v in b.metrics.items() if not k.startswith("real_time_factor")}
    assert np.abs(x_a - x_c).max() > 1e-5  # other noise (position noise std 0.5 mm)


def test_loops_with_equal_noise_seeds_see_equal_noise():
    """ch4_astc_vs_stc compares its controllers on equal noise: both loops configure noise seed 4, so their
    measurement noise x_measured - x is one sequence (to the round-off of x + n - x), and another
    random_seed gives both another one."""
    short = "{duration_s: 0.2, analysis: !AstcAnalysis {transient_s: 0.1}}"
    noise = {}
    for seed in (0, 7):
        r = scenarios.run("ch4_astc_vs_stc", overrides_yaml=short, random_seed=seed, progress=False)
        astc, stc = (r.logs[f"{v}/x_measured"].values - r.logs[f"{v}/x"].values for v in ("astc", "stc"))
        assert np.abs(astc[:, :3]).max() > 1e-4  # position noise std 0.2 mm
        np.testing.assert_allclose(astc, stc, rtol=0, atol=1e-14)
        noise[seed] = astc
    assert np.abs(noise[0] - noise[7]).max() > 1e-4


def test_a_noise_seed_past_the_generators_range_is_refused_naming_it():
    """ch4's accelerometer draws from noise seed 4 + random_seed + 1: past 2**32 - 1 it is refused at build,
    naming the field, as the state's own seed is."""
    for random_seed, field, value in ((4294967291, "measurement.acceleration.seed", 4294967296),
                                      (4294967292, "measurement.noise.seed", 4294967296)):
        scenario = scenarios.load("ch4_astc_robustness", random_seed=random_seed)
        with pytest.raises(ValueError, match=rf"{field} = {value}: must be an integer in \[0, 2\*\*32 - 1\]"):
            BuildScenario(scenario)


def test_random_seed_moves_nothing_but_noise():
    """The run's SetRandomContext(RandomGenerator(random_seed)) leaves a noise-free, gust-free scenario's
    state, parameters and therefore its logs bit for bit alone."""
    short = "{duration_s: 0.5}"
    a, b = (scenarios.run("hover", overrides_yaml=short, random_seed=seed, progress=False) for seed in (0, 12345))
    for key in a.logs:
        np.testing.assert_array_equal(a.logs[key].values, b.logs[key].values)


def test_cli_run_and_list(tmp_path):
    cli = [sys.executable, "-m", "drake_hri.cli"]
    listing = subprocess.run(cli + ["list"], capture_output=True, text=True, check=True)
    assert "hover" in listing.stdout
    out = tmp_path / "cli"
    done = subprocess.run(cli + ["run", "hover", "--out", str(out), "--set", "duration_s: 1.0"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "metrics.json").read_text())["max_position_drift_m_quadrotor"] < 1e-6
    assert (out / "replay.html").exists()
    bad = subprocess.run(cli + ["run", "no_such_scenario"], capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown scenario" in bad.stderr


def test_sigint_without_a_progress_bar_ends_the_run_and_keeps_it():
    """With ``progress=False`` no monitor runs after each step; SIGINT installs the one that ends the run after
    the current step, and what was simulated is kept (``partial``, ``interrupted``, logs up to the stop)."""
    import os
    import signal
    import threading

    from drake_hri.station import Simulate
    scenario = scenarios.load("ch5_6dof_square")
    diagram, handles = BuildScenario(scenario)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        result = Simulate(scenario, diagram, handles, progress=False)
    finally:
        timer.cancel()
    assert result.interrupted and result.partial
    assert result.error == "interrupted by SIGINT"
    assert 0.0 < result.simulated_s < scenario.duration_s
    x = result.logs["hexarotor/x"]
    assert 0.0 < x.t[-1] <= result.simulated_s and np.all(np.isfinite(x.values))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handlers are restored


def test_a_run_reports_what_its_integrator_did():
    """``steps`` and ``derivative_evaluations`` are the Simulator's: RK3 evaluates the derivatives three times
    per step (more for a rejected step), and no step crosses a controller tick (the periodic updates at
    every ``max_step_size`` = 8 ms of chapter 3) nor exceeds ``max_step_size``."""
    from drake_hri.station import Simulate
    scenario = scenarios.load("ch3_push_hover", "{duration_s: 4.0}")
    assert scenario.simulator_config.integration_scheme == "runge_kutta3"
    result = Simulate(scenario, *BuildScenario(scenario), progress=False)
    ticks = round(scenario.duration_s / scenario.simulator_config.max_step_size)
    assert result.steps >= ticks
    assert result.derivative_evaluations >= 3 * result.steps


class _Tick(LeafSystem):
    """A 1 kHz periodic update beside a continuous state (xdot = 1): the integrator must stop at every tick."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(1)
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_value()[0] = context.get_time()

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetAtIndex(0, 1.0)


def test_the_integrator_steps_from_tick_to_tick_without_slivers():
    # Drake's event times are k * 1e-3; with max_step_size = 1e-3 the error-controlled stepper stops one ulp
    # short of every other tick after t = 1 s and takes a ~1e-16 s step to it (Drake's ApplySimulatorConfig
    # alone: 620 such steps in 2.5 s). With the headroom the steps are the 2500 tick intervals (the first
    # one in three steps, from the integrator's initial step of 1e-4 s), none longer than the configured
    # maximum by more than a millionth.
    from drake_hri.station import apply_simulator_config
    from drake_hri.station.scenario import default_simulator_config
    simulator = Simulator(_Tick())
    apply_simulator_config(default_simulator_config(max_step_s=1e-3), simulator)
    times = []
    simulator.set_monitor(lambda context: (times.append(context.get_time()), EventStatus.DidNothing())[1])
    simulator.AdvanceTo(2.5)
    steps = np.diff(times)
    assert simulator.get_num_steps_taken() == 2502
    assert steps.min() > 0.99e-4 and steps.max() <= 1e-3 * (1 + 1e-6)
    assert simulator.get_context().get_continuous_state_vector()[0] == pytest.approx(2.5, abs=1e-12)


def test_steps_at_the_centre_of_mass_drive_the_generalized_force_from_cxx():
    # ch4's steps are in W at the CoM: a TrajectorySource feeds the plant. ch5_reorient_hover's are in B,
    # rotated by the held 1 kHz attitude sample: FrameRotations (of B only) is the A of a
    # LinearTransformDensity. An H step without a held sample sends them all back through the schedule's
    # spatial forces. Either way the schedule gives the logged truth.
    from pydrake.systems.primitives import LinearTransformDensity, TrajectorySource
    from drake_hri.disturbances import FrameRotations
    _, handles = BuildScenario(scenarios.load("ch4_astc_robustness"))
    systems = handles.loops["quadrotor"].systems
    assert isinstance(systems["wrench_steps_world"], TrajectorySource) and "wrench_steps" in systems
    assert "wrench_steps_force" not in systems and "wrench_steps_frames" not in systems
    _, handles = BuildScenario(scenarios.load("ch5_reorient_hover"))
    systems = handles.loops["hexarotor"].systems
    assert isinstance(systems["wrench_steps_force"], LinearTransformDensity)
    assert isinstance(systems["wrench_steps_local"], TrajectorySource) and "wrench_steps_world" not in systems
    assert isinstance(systems["wrench_steps_frames"], FrameRotations)
    assert systems["wrench_steps_frames"].frames == ("B",)
    mixed = scenarios.load("ch4_astc_robustness", overrides_yaml=(
        "{vehicles: {quadrotor: {disturbances: [!WrenchStep {t_start_s: 8.0, force_N: [2.0, 0.0, 0.0], frame: H}]}}}"))
    _, handles = BuildScenario(mixed)
    assert not {"wrench_steps_force", "wrench_steps_world"} & set(handles.loops["quadrotor"].systems)


def test_a_scenario_diagram_leaves_out_the_systems_nothing_in_it_reads():
    # The saturation flags (read only by a super-twisting law that freezes its gains) and the disturbances
    # whose force goes through C++ (kept for their truth, which the logs derive after the run) are not in
    # BuildScenario's diagram when nothing reads them; a loop on one's own builder keeps them for its ports.
    from pydrake.systems.framework import DiagramBuilder
    from drake_hri.station import AddVehicleLoop

    def leaves(diagram):
        return {system.get_name() for system in diagram.GetSystems()}
    scenario = scenarios.load("ch2_hover_varying_wind")
    diagram, handles = BuildScenario(scenario)
    systems = handles.loops["compensated"].systems
    assert "compensated/gust0_force" in leaves(diagram) and "gust0" in systems
    assert not {"compensated/gust0", "compensated/allocation/flags"} & leaves(diagram)
    # The allocation and the logs read the controller's published state itself: its Selector is left out
    # (not with the torque-priority allocation, which reads the command through it).
    assert "compensated/controller/published" not in leaves(diagram)
    reads = {(s.get_name(), s.get_input_port(i).get_name()): (o.get_name(), o.get_output_port(j).get_name())
             for (s, i), (o, j) in diagram.connection_map().items()}
    assert reads[("compensated/allocation/unclipped", "u0")] == ("compensated/controller", "published_state")
    assert "hexarotor/controller/published" in leaves(BuildScenario(scenarios.load("ch6_hri_fully_actuated_bounded"))[0])
    builder = DiagramBuilder()
    AddVehicleLoop(builder, scenario.vehicles["compensated"], name="compensated")
    assert {"compensated/gust0", "compensated/allocation/flags"} <= {s.get_name() for s in builder.GetSystems()}
    # A second loop of one name (or an empty or nested name) is refused where it is added: Drake's Build would
    # end the process with a SystemExit that names no system.
    count = len(builder.GetSystems())
    taken = "the builder already has a loop of that name (its system 'compensated_plant')"
    for name, message in (("compensated", taken),
                          ("", "must be a non-empty string without '/'"),
                          ("a/b", "must be a non-empty string without '/'")):
        with pytest.raises(ValueError, match=re.escape(f"AddVehicleLoop name = {name!r}: {message}")):
            AddVehicleLoop(builder, scenario.vehicles["compensated"], name=name)
    assert len(builder.GetSystems()) == count  # nothing added
    freezing = scenarios.load("ch4_astc_nominal", overrides_yaml=(
        "{vehicles: {quadrotor: {controller: !Astc {params: {super_twisting: {freeze_on_saturation: true}}}}}}"))
    assert "quadrotor/allocation/flags" in leaves(BuildScenario(freezing)[0])
    # ... and a held attitude sample for the disturbances' frames is made only where a disturbance reads it.
    _, handles = BuildScenario(scenarios.load("ch5_6dof_square"))
    assert "disturbance_frame_sample" not in handles.loops["hexarotor"].systems
    _, handles = BuildScenario(scenarios.load("ch5_reorient_hover"))
    assert "disturbance_frame_sample" in handles.loops["hexarotor"].systems
    # It is the loop's noise-free sampled measurement where that holds the same state at the same period
    # (chapter 2's two-vehicle runs), a hold of its own beside a noisy one (the chapter-2 experiments).
    diagram, handles = BuildScenario(scenarios.load("ch2_hover_varying_wind"))
    systems = handles.loops["compensated"].systems
    assert systems["disturbance_frame_sample"] is systems["measurement"]
    assert "compensated/disturbance_frame_sample/hold" not in leaves(diagram)
    diagram, handles = BuildScenario(scenarios.load("ch2_force_experiment"))
    systems = handles.loops["compensated"].systems
    assert systems["disturbance_frame_sample"] is not systems["measurement"]
    assert "compensated/disturbance_frame_sample/hold" in leaves(diagram)


def test_a_log_of_one_systems_published_blocks_samples_its_state_and_a_zero_truth_needs_no_system():
    # Chapter 6's 1 ms logs (the controller's wrench_cmd and alpha) sample the controller's published state
    # itself, without a Multiplexer: the same numbers as wrench_cmd through the 10 ms log's Multiplexer. A
    # loop without disturbance sources logs its zero truth at the log's times without a system that makes it.
    from drake_hri.station import Simulate

    def run(name):
        scenario = scenarios.load(name, overrides_yaml="{duration_s: 0.3}")
        diagram, handles = BuildScenario(scenario)
        return {s.get_name() for s in diagram.GetSystems()}, Simulate(scenario, diagram, handles, progress=False)
    leaves, result = run("ch6_hri_fully_actuated")
    assert "hexarotor/log/every_0.001_s/sink" in leaves and "hexarotor/log/every_0.001_s" not in leaves
    fast, slow = result.logs["hexarotor/wrench_cmd_fast"], result.logs["hexarotor/wrench_cmd"]
    assert len(fast.t) == 301 and len(slow.t) == 31 and np.abs(slow.values).max() > 1.0
    common = np.isin(fast.t, slow.t)
    np.testing.assert_array_equal(fast.t[common], slow.t)
    np.testing.assert_array_equal(fast.values[common], slow.values)
    assert result.logs["hexarotor/alpha_fast"].values.shape == (301, 6)
    leaves, result = run("ch3_push_hover")
    assert "quadrotor/disturbance_truth" not in leaves
    truth = result.logs["quadrotor/disturbance_true"]
    np.testing.assert_array_equal(truth.t, result.logs["quadrotor/x"].t)
    assert truth.values.shape == (len(truth.t), 6) and not truth.values.any()


def test_python_sources_drive_the_generalized_force_without_a_held_sample():
    # Chapter 3 holds no disturbance-frame sample: the ring pushes (and ch3_hil's step in H) read the
    # vehicle's own state and drive the plant's generalized force, with no force multiplexer; ch3_hil's
    # button presses alone apply no force, so its human is not wired to the plant. With a held sample
    # (ring_on_hexarotor) the pushes stay a force list for the plant to shift by its continuous attitude.
    diagram, handles = BuildScenario(scenarios.load("ch3_push_hover"))
    loop = handles.loops["quadrotor"]
    assert loop.multirotor.force_mux is None
    human = loop.systems["human"]
    assert _connected_to(diagram, human.generalized_force_output, loop.multirotor.generalized_force_input)
    # ... reading the plant's own state, not the state adapter's Python output at every stage
    assert _connected_to(diagram, loop.multirotor.plant.get_state_output_port(), human.x_input)
    ring = loop.systems["ring"]
    assert not _wired(diagram, ring, ring.buttons_override_input)  # no presses: no override
    assert _connected_to(diagram, human.spatial_forces_output, ring.contact_forces_input)
    diagram, handles = BuildScenario(scenarios.load("ch3_hil"))
    loop = handles.loops["quadrotor"]
    assert loop.multirotor.force_mux is None
    assert _connected_to(diagram, loop.systems["wrench_steps"].generalized_force_output,
                         loop.multirotor.generalized_force_input)
    assert _connected_to(diagram, loop.multirotor.plant.get_state_output_port(), loop.systems["wrench_steps"].x_input)
    assert not _feeds_plant(diagram, loop.systems["human"], loop.multirotor)
    # ... its presses reach the ring's override as a TrajectorySource, and nothing its (empty) force list
    ring = loop.systems["ring"]
    assert _connected_to(diagram, loop.systems["buttons_override"].get_output_port(), ring.buttons_override_input)
    assert not _wired(diagram, ring, ring.contact_forces_input)
    diagram, handles = BuildScenario(scenarios.load("ring_on_hexarotor"))
    loop = handles.loops["hexarotor"]
    assert loop.multirotor.force_mux is not None
    assert _connected_to(diagram, loop.systems["human"].spatial_forces_output, loop.multirotor.external_force_inputs[0])
    assert _connected_to(diagram, loop.systems["disturbance_frame_sample"].output, loop.systems["human"].x_input)


def test_a_loop_draws_its_state_and_acceleration_noise_from_one_stream():
    # ch4's loops add noise to the state and to p'' at the same 1 ms: one GaussianStream per loop, its block 0
    # the state's (12) and block 1 the accelerometer's (3), each seeded as before (the draws are the same,
    # tests/test_measurement.py). A loop without accelerometer noise keeps a stream of its own.
    from drake_hri.noise_stream import GaussianStream
    diagram, handles = BuildScenario(scenarios.load("ch4_astc_vs_stc"))
    streams = [s for s in diagram.GetSystems() if isinstance(s, GaussianStream)]
    assert sorted(s.get_name() for s in streams) == ["astc/measurement/gaussian", "stc/measurement/gaussian"]
    for stream in streams:
        assert stream.blocks == [slice(0, 12), slice(12, 15)]
    loop = handles.loops["astc"]
    accel, state = loop.systems["acceleration_measurement"], loop.systems["measurement"]
    assert accel._source is state._source and (state._block, accel._block) == (0, 1)
    diagram, _ = BuildScenario(scenarios.load("ch2_force_experiment"))
    (stream,) = [s for s in diagram.GetSystems() if isinstance(s, GaussianStream)]
    assert stream.blocks == [slice(0, 12)]


def _wired(diagram, system, input_port) -> bool:
    """Whether ``input_port`` of ``system`` is connected in ``diagram``."""
    return (system, input_port.get_index()) in diagram.connection_map()


def _connected_to(diagram, output, input_port) -> bool:
    """Whether ``output`` feeds ``input_port`` in ``diagram``, directly or through one Adder."""
    sources = {(s.get_name(), i): (src.get_name(), o) for (s, i), (src, o) in diagram.connection_map().items()}
    feeding = sources.get((input_port.get_system().get_name(), input_port.get_index()))
    here = (output.get_system().get_name(), output.get_index())
    if feeding == here:
        return True
    adder = next((s for s in diagram.GetSystems() if s.get_name() == feeding[0]), None) if feeding else None
    return adder is not None and any(sources.get((adder.get_name(), k)) == here
                                     for k in range(adder.num_input_ports()))


def _feeds_plant(diagram, system, multirotor) -> bool:
    """Whether any output of ``system`` is connected to the plant's force inputs (directly or via one Adder)."""
    ports = list(multirotor.external_force_inputs) + [multirotor.generalized_force_input]
    return any(_connected_to(diagram, system.get_output_port(k), port)
               for k in range(system.num_output_ports()) for port in ports)


def test_gusts_drive_the_generalized_force_from_cxx_where_their_frame_is_held_or_w():
    # ch2's gusts are in H, rotated by the held 8 ms sample: Drake's Sine through LinearTransformDensity,
    # summed with nothing else into the plant's generalized force; the WindGust gives the logged truth only.
    # Without the held sample they are the WindGust's spatial forces again.
    from pydrake.systems.primitives import LinearTransformDensity, Sine
    from drake_hri.disturbances import FrameRotations
    _, handles = BuildScenario(scenarios.load("ch2_hover_varying_wind"))
    systems = handles.loops["compensated"].systems
    assert isinstance(systems["gust0_force"], LinearTransformDensity) and isinstance(systems["gust0_sine"], Sine)
    assert systems["gust0_frames"].frames == ("H",) and "gust0" in systems
    unheld = scenarios.load("ch2_hover_varying_wind", overrides_yaml=(
        "{vehicles: {compensated: {disturbance_frame_sample_s: 0.0}}}"))
    _, handles = BuildScenario(unheld)
    assert "gust0_force" not in handles.loops["compensated"].systems
    assert "gust0_force" in handles.loops["uncompensated"].systems
    # A step and a gust in H read the same held sample: one FrameRotations (one callback per sample) for both.
    both = scenarios.load("ch2_hover_varying_wind", overrides_yaml=(
        "{vehicles: {compensated: {disturbances: [!WrenchStep {t_start_s: 1.0, force_N: [1.0, 0.0, 0.0], frame: H},"
        " !Gust {t_start_s: 2.0, frame: H, seed: 2}]}}}"))
    _, handles = BuildScenario(both)
    systems = handles.loops["compensated"].systems
    assert systems["wrench_steps_frames"] is systems["gust0_frames"]
    assert len({id(s) for s in systems.values() if isinstance(s, FrameRotations)}) == 1
