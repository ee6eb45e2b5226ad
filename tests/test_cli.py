"""The ``drake-hri`` command as a user meets it: every mistake one error line naming the field (exit 2, before
anything is simulated), bugs with a traceback (exit 1), interrupted and failed runs keeping their outputs, the
same metrics however the run is watched, and a replay that shows every vehicle."""

import base64
import contextlib
import fcntl
import io
import json
import os
import pathlib
import pty
import re
import signal
import struct
import subprocess
import sys
import termios
import threading
import time

import msgpack
import numpy as np
import pytest

import drake_hri.scenarios  # noqa: F401 - imported once here, so that the 5 s limits time the checks themselves
from drake_hri import cli
from drake_hri.replay import SEPARATION_M, display_offsets

CLI = [sys.executable, "-m", "drake_hri.cli"]
CH2 = "ch2_hover_constant_wind"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Scenario files a user might hand the command by mistake."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "empty.yaml").write_text("")
    (d / "binary.yaml").write_bytes(bytes(range(256)))
    (d / "list.yaml").write_text("- 1\n- 2\n")
    (d / "syntax.yaml").write_text("mine:\n  duration_s: 1.0\n  vehicles: {q: {controller: !HoverCommand {}}\n"
                                   "  bad: [\n")
    (d / "scalar.yaml").write_text("mine: 3\n")
    (d / "two.yaml").write_text("one: {duration_s: 1.0}\ntwo: {duration_s: 2.0}\n")
    (d / "slash.yaml").write_text("mine:\n  duration_s: 1.0\n  vehicles:\n    'a/b': {controller: !HoverCommand {}}\n")
    (d / "repeated.yaml").write_text("mine:\n  duration_s: 1.0\n  vehicles:\n    q: {controller: !HoverCommand {}}\n"
                                     "  duration_s: 3.0\n")
    (d / "folder.yaml").mkdir()
    (d / "a_file").write_text("not a folder\n")
    return d


def _set(text):
    return ["--set", text]


# (arguments after `run`, a fragment the error line must contain: the field's YAML path or the input's name)
BAD_INPUTS = [
    # the table
    (["hover", *_set("{{{")], "--set:1:4: not valid YAML"),
    (["hover", *_set("duration_s: 2.0"), *_set("{{{")], "--set #2:1:4: not valid YAML"),
    (["{d}/none.yaml"], "none.yaml: no such scenario file"),
    ([CH2, *_set("vehicles: {compensated: {reference: !Hover {position_m: 1.0}}}")],
     "vehicles.compensated.reference.position_m: 1.0 is not a list"),
    (["hover", "--out", "{d}/a_file"], "a_file: exists and is not a folder"),
    (["hover", *_set("duration_s: abc")], "duration_s: 'abc' is not a number"),
    ([CH2, *_set("vehicles: {compensated: {disturbances: [!WrenchStep {force_N: [1, abc, 2]}]}}")],
     "vehicles.compensated.disturbances[0].force_N[1]: 'abc' is not a number"),
    ([CH2, *_set("vehicles: {compensated: {measurement: !SampledState {noise: {seed: abc}}}}")],
     "vehicles.compensated.measurement.noise.seed: 'abc' is not an integer"),
    (["hover", *_set("no_such_key: 1")], "no_such_key: unknown key; valid keys at the top level: description"),
    (["ch2_hover_constant_wnd"], "did you mean ch2_hover_constant_wind?"),
    (["hover", *_set("{duration_s: .inf}")], "duration_s: is inf; expected a finite number"),
    (["hover", *_set("vehicles: {hexarotor: {reference: !Hover {position_m: [0, 0, .nan]}}}")],
     "vehicles.hexarotor.reference.position_m[2]: is NaN"),
    # files
    (["{d}/empty.yaml"], "empty.yaml: a scenario file maps scenario names to scenarios; found nothing"),
    (["{d}/binary.yaml"], "binary.yaml: cannot be read as UTF-8 text"),
    (["{d}/list.yaml"], "list.yaml: a scenario file maps scenario names to scenarios; found list"),
    (["{d}/syntax.yaml"], "syntax.yaml:4:3: not valid YAML"),
    (["{d}/scalar.yaml"], "(top level): 3 found in"),
    (["{d}/two.yaml"], "two.yaml: holds 2 scenarios; name one as"),
    # a key given twice in one mapping: the YAML reader kept the last one without a word
    (["{d}/repeated.yaml"], "repeated.yaml:5:3: key 'duration_s' appears twice in one mapping (first at line 2)"),
    (["hover", *_set("{duration_s: 1.0, duration_s: 2.0}")], "--set:1:19: key 'duration_s' appears twice"),
    # an analysis given a scenario without what it reads: refused before simulating (it raised after the run)
    (["ch2_force_experiment", *_set("log_periods_s: {x: 0.004}")],
     "log_periods_s.x: 0.004; !NearHoverAnalysis reads x sample by sample with the other signals, at log_period_s"),
    (["hover", *_set("analysis: !PushAnalysis {}")],
     "analysis: !PushAnalysis needs exactly one vehicle; the scenario has 2 (hexarotor, quadrotor)"),
    (["ch5_6dof_square", *_set("analysis: !HilAnalysis {}")], "vehicles.hexarotor.ring: !HilAnalysis reads it"),
    (["ch5_6dof_square", *_set("analysis: !CircleStiffnessAnalysis {}")],
     "vehicles.hexarotor.ring: !CircleStiffnessAnalysis reads it; the loop has none"),
    (["ch5_6dof_square", *_set("analysis: !NearHoverAnalysis {}")], "vehicles.hexarotor.observer: !NearHoverAnalysis"),
    (["hover", *_set("analysis: !ObserverAnalysis {}")],
     "vehicles.hexarotor.controller: !ObserverAnalysis reads a controller that follows the reference, not !HoverCommand"),
    (["ch2_force_experiment", *_set("analysis: !AstcAnalysis {transient_s: 1.0}")],
     "vehicles.compensated.controller: !AstcAnalysis reads !Astc, not !NearHover"),
    # a misspelt vehicle in --set: merged, it added a third vehicle with the default loop, without a word
    (["hover", *_set("vehicles: {quadrotr: {rotor_time_constant_s: 0.01}}")],
     "vehicles.quadrotr: no such vehicle (did you mean quadrotor?); the scenario has hexarotor, quadrotor"),
    (["{d}/two.yaml:three"], "two.yaml: no scenario 'three'"),
    (["{d}/folder.yaml"], "folder.yaml: is a folder"),
    (["hover", "--out", "/proc/no_such_dir/out"], "--out /proc/no_such_dir/out: cannot write there"),
    # numbers: range, finiteness, huge, YAML 1.1 exponents
    (["hover", *_set("duration_s: 0")], "duration_s: 0.0; must be a finite number of seconds > 0"),
    (["hover", *_set("duration_s: -1")], "duration_s: -1.0; must be a finite number of seconds > 0"),
    (["hover", *_set("duration_s: 1.0e+300")], "duration_s: 1e+300; must be < max_step_size / 2.2e-16"),
    (["hover", *_set("duration_s: 1e300")], "duration_s: '1e300' is text, not a number"),
    (["hover", *_set("log_period_s: 1.0e-12")], "log_period_s: 1e-12 over duration_s"),
    (["hover", *_set("random_seed: 100000000000000000000000000000")], "random_seed: 1000"),
    (["hover", *_set("simulator_config: {accuracy: .nan}")], "simulator_config.accuracy: is NaN"),
    (["hover", *_set("simulator_config: {max_step_size: -1.0}")], "simulator_config.max_step_size: -1.0"),
    (["hover", *_set("simulator_config: {max_step_size: 1.0e-12}")],   # 1e13 steps: no end in sight
     "simulator_config.max_step_size: 1e-12 over duration_s 10.0 means at least 1e+13 integrator steps"),
    (["hover", *_set("vehicles: {hexarotor: {rotor_time_constant_s: -1}}")],
     "vehicles.hexarotor.rotor_time_constant_s = -1.0"),
    (["ch5_reorient_hover", *_set("vehicles: {hexarotor: {disturbance_frame_sample_s: -0.001}}")],
     "vehicles.hexarotor.disturbance_frame_sample_s must be finite and >= 0, got -0.001"),
    ([CH2, *_set("vehicles: {compensated: {measurement: !SampledState {noise: {position_m: -1}}}}")],
     "vehicles.compensated.measurement.noise.position_m = -1.0"),
    (["hover", *_set("vehicles: {hexarotor: {disturbances: [!WrenchStep {t_start_s: .nan}]}}")],
     "vehicles.hexarotor.disturbances[0].t_start_s: is NaN"),
    # every kind of field: int, bool, str, list, mapping, tagged union, optional part, Drake's SimulatorConfig
    (["hover", *_set("random_seed: 1.5")], "random_seed: 1.5 is not an integer"),
    (["hover", *_set("random_seed: true")], "random_seed: True is not an integer"),
    ([CH2, *_set("vehicles: {compensated: {controller: !NearHover {compensate: 3}}}")],
     "vehicles.compensated.controller.compensate: 3 is not true or false"),
    (["hover", *_set("description: [1, 2]")], "description: [1, 2] is not a string"),
    (["ch3_push_hover", *_set("vehicles: {quadrotor: {ring: {num_sensors: 2.5}}}")],
     "vehicles.quadrotor.ring.num_sensors: 2.5 is not an integer"),
    (["ch3_push_hover", *_set("vehicles: {quadrotor: {ring: {num_sensors: 100000}}}")],   # never finished building
     "vehicles.quadrotor.ring.num_sensors = 100000: must be an integer in [1, 64]"),
    (["hover", *_set("log_periods_s: 3")], "log_periods_s: 3 is not a mapping"),
    (["hover", *_set("log_periods_s: {x: -1}")], "log_periods_s.x: -1.0; must be a finite period > 0 s"),
    (["hover", *_set("vehicles: []")], "vehicles: [] is not a mapping"),
    (["hover", *_set("vehicles: {hexarotor: 3}")], "vehicles.hexarotor: 3 is not a mapping"),
    (["hover", *_set("vehicles: {hexarotor: null}")], "vehicles.hexarotor: is empty; expected VehicleLoopConfig"),
    (["hover", *_set("vehicles: {hexarotor: {initial_state: null}}")],
     "vehicles.hexarotor.initial_state: is empty; expected InitialState fields (position_offset_m), or {}"),
    (["hover", *_set("random_seed: -1")], "random_seed: -1; must be an integer in [0, 2**32 - 1]"),
    ([CH2, *_set("vehicles: {compensated: {disturbances: !WrenchStep {}}}")],
     "vehicles.compensated.disturbances: !WrenchStep {} is not a list"),
    ([CH2, *_set("vehicles: {compensated: {observer: {gains_per_s: [1, 2]}}}")],
     "vehicles.compensated.observer.gains_per_s = [1.0, 2.0]: needs 6 entries"),
    (["hover", *_set("vehicles: {hexarotor: {initial_state: {position_offset_m: [1, 2]}}}")],
     "vehicles.hexarotor.initial_state.position_offset_m = [1.0, 2.0]"),
    (["hover", *_set("simulator_config: {accuracy: abc}")], "simulator_config.accuracy: 'abc' is not a number"),
    (["hover", *_set("simulator_config: {bogus: 1}")], "simulator_config.bogus: unknown key; valid keys:"),
    (["hover", *_set("simulator_config: {integration_scheme: rk99}")],
     "simulator_config.integration_scheme: unknown 'rk99'"),
    # tags and nesting
    (["hover", *_set("vehicles: {hexarotor: {controller: !Astcc {}}}")],
     "vehicles.hexarotor.controller: unknown tag !Astcc (did you mean !Astc?)"),
    (["hover", *_set("vehicles: {hexarotor: {vehicle: !Hover {}}}")],
     "vehicles.hexarotor.vehicle: unknown tag !Hover; valid tags: !Preset"),
    (["hover", *_set("analysis: !NoSuchAnalysis {}")], "analysis: unknown tag !NoSuchAnalysis"),
    (["hover", *_set("vehicles: {hexarotor: {vehicle: {nam: x}}}")],
     "vehicles.hexarotor.vehicle.nam: unknown key (did you mean name?)"),
    (["hover", *_set("vehicles: {hexarotor: {position_m: [0, 0, 1]}}")],
     "vehicles.hexarotor.position_m: unknown key; valid keys at vehicles.hexarotor: vehicle, reference"),
    (["{d}/slash.yaml"], "vehicles.'a/b': a vehicle name must be non-empty"),
    # the --set text itself
    (["hover", *_set("[1, 2]")], "--set: must be a YAML mapping"),
    (["hover", *_set("duration_s")], "--set: must be a YAML mapping"),
    (["hover", *_set("\tduration_s: 1")], "--set:1:1: not valid YAML"),
    # the wiring's own checks (before the build that draws)
    (["ch3_push_hover", *_set("{vehicles: {quadrotor: {ring: null}}, analysis: !HoverDrift {}}")],
     "vehicles.quadrotor.splitter: needs a ring"),
    (["hover", *_set("vehicles: {hexarotor: {controller: !NearHover {}}}")],
     "vehicles.hexarotor.controller: !NearHover {compensate: true} needs an observer"),
    (["hover", *_set("log_periods_s: {nosuch: 0.1}")], "log_periods_s: no signal ['nosuch']"),
    ([CH2, *_set("vehicles: {compensated: {reference: !Waypoints {points_m: [[0, 0, 1]]}}}")],
     "vehicles.compensated.reference.points_m = [[0.0, 0.0, 1.0]]: needs at least two"),
]


@pytest.fixture(scope="module")
def compiled():
    """Every catalogue scenario the bad inputs name, run for 0.5 s once before the timed checks: the numba
    kernels its systems use are then compiled (in a clean clone, at their first use; run serially, an earlier
    test module has done it, but on an xdist worker this module may be the first) or read from the cache,
    so the 5 s limit times the checks themselves, as the module-level import does for the imports."""
    from drake_hri import scenarios
    for name in sorted({args[0] for args, _ in BAD_INPUTS} & set(scenarios.catalog())):
        scenarios.run(name, overrides_yaml="{duration_s: 0.5}", progress=False)


@pytest.fixture
def no_simulation(monkeypatch):
    """Any Simulator made is a failed test (the command ends with a traceback, exit 1); the station's
    Simulate is the only place the library makes one."""
    import drake_hri.station.scenario as station

    def refuse(*args, **kwargs):
        raise AssertionError("a Simulator was made for a bad input")
    monkeypatch.setattr(station, "Simulator", refuse)


def _main(argv):
    """``cli.main(argv)`` in this process: (exit code, stdout, stderr, seconds)."""
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def test_at_least_forty_bad_inputs():
    assert len(BAD_INPUTS) >= 40


@pytest.mark.parametrize("args, fragment", BAD_INPUTS, ids=[" ".join(a)[:60] for a, _ in BAD_INPUTS])
def test_bad_input_is_one_error_line_exit_2_before_simulating(args, fragment, files, compiled, tmp_path,
                                                             no_simulation):
    argv = ["run", *[a.replace("{d}", str(files)) for a in args], "--no-replay", "--quiet"]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    code, out, err, seconds = _main(argv)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("drake-hri: error: "), err
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in err and out == ""
    assert seconds < 5.0


@pytest.mark.parametrize("args", [["run", "hover", "--set", "duration_s: abc"], ["run", "ch2_hover_constant_wnd"],
                                  ["run", "hover", "--set", "{{{"]])
def test_bad_input_in_a_fresh_process(args, tmp_path):
    """The same, as a user runs it (imports included: pydrake, numba, matplotlib)."""
    t0 = time.perf_counter()
    done = subprocess.run(CLI + args + ["--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("drake-hri: error: ")
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())
    print(f"{args}: exit 2 after {time.perf_counter() - t0:.1f} s")


def test_a_bug_prints_the_traceback_and_asks_for_a_report(monkeypatch, tmp_path):
    import drake_hri.scenarios as scenarios

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(scenarios, "run_scenario", broken)
    code, out, err, _ = _main(["run", "hover", "--no-replay", "--out", str(tmp_path / "o")])
    assert code == 1
    assert "Traceback" in err and "ZeroDivisionError: a bug" in err
    assert err.strip().splitlines()[-1].startswith("drake-hri: this is a bug") and "report it" in err


def test_an_analysis_bug_keeps_the_simulated_logs_then_reports_the_bug(monkeypatch, tmp_path):
    """What was simulated is written before the traceback, even when the analysis (not the run) fails."""
    import numpy as np
    from drake_hri.analysis.hover import HoverDrift

    def broken(self, data):
        raise ZeroDivisionError("an analysis bug")
    monkeypatch.setattr(HoverDrift, "evaluate", broken)
    out = tmp_path / "o"
    code, _, err, _ = _main(["run", "hover", "--no-replay", "--quiet", "--out", str(out), "--set", "duration_s: 0.2"])
    assert code == 1 and "ZeroDivisionError: an analysis bug" in err and "Traceback" in err
    assert f"the run's logs are in {out}" in err and err.strip().splitlines()[-1].startswith("drake-hri: this is a bug")
    metrics = json.loads((out / "metrics.json").read_text(), parse_constant=_no_constant)
    assert "the analysis failed on the complete run: ZeroDivisionError" in metrics["error"]
    assert metrics["simulated_s"] == pytest.approx(0.2)
    with np.load(out / "logs.npz") as logs:
        times = [logs[name] for name in logs.files if name.endswith("/x/t")]
        assert len(times) == 2 and all(t[-1] == pytest.approx(0.2) for t in times)  # hover's two vehicles
    # the library's own call raises it too, with the run inside and the analysis' exception as the cause
    import drake_hri.scenarios as scenarios
    with pytest.raises(scenarios.AnalysisError, match="the analysis failed on the complete run") as raised:
        scenarios.run("hover", overrides_yaml="duration_s: 0.2", progress=False)
    assert isinstance(raised.value.__cause__, ZeroDivisionError) and raised.value.result.logs


def test_a_run_that_fails_mid_simulation_keeps_its_outputs_and_exits_1(monkeypatch, tmp_path):
    """A system raising at t > 0.3 s (as a controller refusing a NaN does) ends the run; what was simulated
    is written with the error."""
    from drake_hri.control.near_hover import NearHoverController
    original = NearHoverController._update

    def failing(self, context, discrete_state):
        if context.get_time() > 0.3:
            raise ValueError("a NaN in the measured state")
        original(self, context, discrete_state)
    monkeypatch.setattr(NearHoverController, "_update", failing)
    out = tmp_path / "o"
    code, stdout, err, _ = _main(["run", CH2, "--no-replay", "--quiet", "--out", str(out),
                                  "--set", "duration_s: 1.0"])
    assert code == 1, err
    metrics = json.loads((out / "metrics.json").read_text(), parse_constant=_no_constant)
    # the controllers update every 8 ms: the first update after 0.3 s (at 0.304 s) raises
    assert metrics["partial"] is True and 0.3 < metrics["simulated_s"] <= 0.304 + 1e-9
    assert "ValueError: a NaN in the measured state" in metrics["error"]
    assert json.loads(stdout, parse_constant=_no_constant)["partial"] is True
    assert list(out.glob("*.png")) and "Traceback" not in err


def _no_constant(name):
    raise AssertionError(f"{name} in the JSON")


def test_good_run_prints_strict_json_and_progress_lines(tmp_path):
    """A short ch2 run: metrics whose windows were never reached are null (strict JSON on stdout and in
    metrics.json), stderr shows one line per 10 % when it is not a terminal, --quiet silences it."""
    out = tmp_path / "o"
    done = subprocess.run(CLI + ["run", CH2, "--no-replay", "--out", str(out), "--set", "duration_s: 1.0"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    printed = json.loads(done.stdout, parse_constant=_no_constant)
    written = json.loads((out / "metrics.json").read_text(), parse_constant=_no_constant)
    assert printed == written
    # the disturbance starts at 2 s: nothing settles within 1 s
    assert printed["settling_time_compensated_s"] is None
    progress = [line for line in done.stderr.splitlines() if re.search(r": \d+ % \(", line)]
    assert [int(re.search(r": (\d+) %", line).group(1)) for line in progress] == list(range(10, 101, 10))
    quiet = subprocess.run(CLI + ["run", "hover", "--no-replay", "--quiet", "--out", str(tmp_path / "q"),
                                  "--set", "duration_s: 0.5"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and " % (" not in quiet.stderr


def _metrics_without_timing(path):
    metrics = json.loads(pathlib.Path(path).read_text())
    return {k: v for k, v in metrics.items() if not k.startswith("real_time_factor")}


def test_terminal_and_pipe_give_identical_metrics(tmp_path):
    """The progress bar (tqdm on a terminal) reads the simulator's time through its monitor: the same
    AdvanceTo, the same bits."""
    args = ["run", CH2, "--no-replay", "--set", "duration_s: 3.0"]
    piped = subprocess.run(CLI + args + ["--out", str(tmp_path / "pipe")], capture_output=True, text=True,
                           timeout=300)
    assert piped.returncode == 0, piped.stderr
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # tqdm draws nothing in 0 columns
    chunks = []
    reader = threading.Thread(target=_drain, args=(master, chunks), daemon=True)
    reader.start()
    tty = subprocess.run(CLI + args + ["--out", str(tmp_path / "tty")], stdin=slave, stdout=subprocess.PIPE,
                         stderr=slave, timeout=300)
    os.close(slave)
    reader.join(timeout=10)
    assert tty.returncode == 0, b"".join(chunks)[-2000:]
    assert b"sim s" in b"".join(chunks)  # tqdm drew its bar on the terminal
    assert _metrics_without_timing(tmp_path / "tty" / "metrics.json") == \
        _metrics_without_timing(tmp_path / "pipe" / "metrics.json")


def _drain(fd, chunks):
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:
            return
        if not data:
            return
        chunks.append(data)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_keeps_what_was_simulated(signum, tmp_path):
    """SIGINT (or SIGTERM) 1 s after ``ch5_6dof_square`` starts simulating: exit 130, metrics over the
    partial logs with ``partial: true`` and ``simulated_s`` > 0, the figures written."""
    out = tmp_path / "o"
    proc = subprocess.Popen(CLI + ["run", "ch5_6dof_square", "--no-replay", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = proc.stderr.readline()  # the first progress line: Simulate has begun
    assert "%" in first, first + proc.stderr.read()
    time.sleep(1.0)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["partial"] is True and 0 < metrics["simulated_s"] < 100.0
    assert metrics["error"] == f"interrupted by {signal.Signals(signum).name}"
    assert {p.name for p in out.glob("*.png")} == {"hexarotor_tracking.png", "hexarotor_rotors.png"}
    assert json.loads(stdout, parse_constant=_no_constant)["simulated_s"] == metrics["simulated_s"]


# --------------------------------------------------------------------------------------------------
# Replay
# --------------------------------------------------------------------------------------------------
def test_display_offsets_separate_only_vehicles_that_meet():
    t = np.linspace(0.0, 10.0, 11)
    still = np.tile([0.0, 0.0, 1.0], (11, 1))
    apart = np.tile([3.0, 0.0, 1.0], (11, 1))
    crossing = np.column_stack([np.linspace(-5, 5, 11), np.zeros(11), np.ones(11)])  # meets `still` at t = 5
    offsets = display_offsets({"a": (t, still), "b": (t, still), "c": (t, apart), "d": (t, still),
                               "e": (t, crossing)})
    y = {k: v[1] for k, v in offsets.items()}
    assert y == {"a": 0.0, "b": SEPARATION_M, "c": 0.0, "d": 2 * SEPARATION_M, "e": 3 * SEPARATION_M}


def _commands(page: str):
    """The Meshcat commands a StaticHtml page replays (msgpack, base64 data URIs)."""
    return [msgpack.unpackb(base64.b64decode(b), raw=False, strict_map_key=False)
            for b in re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', page)]


def test_replay_shows_every_vehicle_labelled_and_apart(tmp_path):
    """ch2's compensated and uncompensated vehicles hover at the same point: the replay animates both, draws
    the second 1 m to the side, pins a coloured sphere above each and names both in the legend."""
    out = tmp_path / "o"
    done = subprocess.run(CLI + ["run", CH2, "--quiet", "--out", str(out), "--set", "duration_s: 0.5"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    page = (out / "replay.html").read_text()
    legend = page[page.index('<div id="drake-hri-legend"'):]
    legend = legend[:legend.index("</div></div>")]
    for name in ("compensated", "uncompensated"):
        assert f">{name} <code" in legend and f"/drake/{name}</code>" in legend
    assert "uncompensated <code style=\"opacity:0.6\">/drake/uncompensated</code> &mdash; drawn shifted by [0, 1, 0] m" \
        in legend
    commands = _commands(page)
    transforms = {c["path"]: c["matrix"] for c in commands if c["type"] == "set_transform"}
    np.testing.assert_array_equal(np.reshape(transforms["/drake/uncompensated"], (4, 4), order="F")[:3, 3],
                                  [0.0, SEPARATION_M, 0.0])
    assert "/drake/compensated" not in transforms or \
        not np.any(np.reshape(transforms["/drake/compensated"], (4, 4), order="F")[:3, 3])
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert {"/drake/compensated/label", "/drake/uncompensated/label"} <= objects
    animation = next(c for c in commands if c["type"] == "set_animation")
    animated = {a["path"] for a in animation["animations"]}
    for name in ("compensated", "uncompensated"):
        assert f"/drake/{name}/label" in animated
        assert any(p.startswith(f"/drake/{name}/") and p != f"/drake/{name}/label" for p in animated)


def test_the_other_commands_are_reachable(tmp_path):
    """``show`` and ``interact`` (defined by drake_hri.report and drake_hri.interact) through ``main``."""
    code, out, err, _ = _main(["show", "hover", "--set", "duration_s: 2.5"])
    assert code == 0 and "duration_s: 2.5" in out, err
    # --set given several times: each text merged over the last, key by key (it used to keep the last text alone)
    code, out, err, _ = _main(["show", "ch3_push_hover", "--set", "{duration_s: 1.0, random_seed: 9}", "--set",
                               "simulator_config: {accuracy: 1.0e-6}", "--set", "duration_s: 2.5"])
    assert code == 0, err
    for line in ("duration_s: 2.5", "random_seed: 9", "accuracy: 1.0e-06", "max_step_size: 0.008"):
        assert line in out, line
    code, out, err, _ = _main(["show", "hovr"])
    assert code == 2 and err.startswith("drake-hri: error: unknown scenario 'hovr'")
    code, out, err, _ = _main(["interact", "--stiffness", "-2"])
    assert code == 2 and err.startswith("drake-hri: error: --stiffness")
    for argv, fragment in ((["--port", "-5"], "port = -5: must be 0 (any free port) or in [1024, 65535]"),
                           (["--host", "nonexistent.invalid"], "host = 'nonexistent.invalid': does not resolve"),
                           (["--duration", "nan"], "--duration nan: must be a simulated time > 0 s")):
        code, out, err, _ = _main(["interact", *argv])   # Drake's server aborted, waited forever, or ran
        assert code == 2 and err.startswith("drake-hri: error: ") and fragment in err, err
