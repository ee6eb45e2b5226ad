"""Every script in diagrams/ builds its diagram, writes its Graphviz picture and metrics, and says what physics
predicts on a short run; every script is an executable with a shebang."""

import dataclasses
import importlib.util
import json
import math
import os
import pathlib
import shutil
import stat
import subprocess
import sys

import pytest

from drake_hri import scenarios

DIAGRAMS = pathlib.Path(__file__).resolve().parents[1] / "diagrams"
SCRIPTS = sorted(p for p in DIAGRAMS.glob("*.py") if not p.name.startswith("_"))

#: Simulated time of each short run [s]: past the wind step and the observer's settling (2 + 1 s) for chapter 2,
#: past the ASTC analysis' 6 s transient for chapter 4.
DURATION_S = {"astc": 7.0}
DEFAULT_DURATION_S = 3.5


def test_there_is_one_script_per_experiment_family():
    assert {p.stem for p in SCRIPTS} == {"hover", "near_hover_observer", "sensor_ring_interaction", "astc",
                                         "feedback_linearization", "fully_actuated_interaction"}


@pytest.mark.parametrize("args, message", [
    (["--duration", "1e400"], "--duration inf: must be a finite number of seconds > 0"),  # simulated forever
    (["--out", os.devnull], f"--out {os.devnull}: exists and is not a folder"),             # a traceback
])
def test_a_bad_command_line_is_refused_before_simulating(args, message):
    proc = subprocess.run([sys.executable, str(DIAGRAMS / "hover.py"), *args], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_script_is_an_executable_with_a_shebang(script):
    assert script.read_text(encoding="utf-8").splitlines()[0] == "#!/usr/bin/env python3"
    mode = stat.S_IMODE(script.stat().st_mode)
    assert mode == 0o755, f"{script.name}: mode {mode:o}, expected 755"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """``runs(script)``: (completed process, out folder) of one short run, once per module."""
    done = {}

    def get(script):
        if script not in done:
            cwd = tmp_path_factory.mktemp(script.stem)
            out = cwd / "out"
            proc = subprocess.run([sys.executable, str(script), "--out", str(out), "--duration",
                                   str(DURATION_S.get(script.stem, DEFAULT_DURATION_S))],
                                  cwd=cwd, capture_output=True, text=True, timeout=120,
                                  env={**os.environ, "MPLBACKEND": "Agg"})
            done[script] = (proc, out)
        return done[script]
    return get


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_script_runs_and_writes_its_picture_and_metrics(script, runs):
    proc, out = runs(script)
    assert proc.returncode == 0, proc.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics and all(v is None or isinstance(v, (int, float)) for v in metrics.values())
    assert "partial" not in metrics
    dot = (out / "diagram.dot").read_text()
    assert dot.lstrip().startswith("digraph") and "MultibodyPlant" in dot
    if shutil.which("dot") is not None:
        assert (out / "diagram.svg").read_text().rstrip().endswith("</svg>")
    else:
        assert "no diagram.svg" in proc.stdout


def _metrics(runs, name):
    proc, out = runs(DIAGRAMS / name)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads((out / "metrics.json").read_text())


def test_hover_holds_under_the_exact_hover_command(runs):
    # Jbar u_hover = [0, 0, m g, 0, 0, 0]: zero acceleration from rest, so only round-off moves the vehicles.
    m = _metrics(runs, "hover.py")
    for vehicle in ("hexarotor", "quadrotor"):
        assert m[f"max_position_drift_m_{vehicle}"] < 1e-9
        assert m[f"max_attitude_drift_rad_{vehicle}"] < 1e-9


def test_near_hover_observer_estimate_has_the_time_constant_1_over_K_I(runs):
    # (2.19): r' = K_I (F_ext - r), a first-order lag of 1 / K_I = 0.1 s behind the wind step at 2 s.
    m = _metrics(runs, "near_hover_observer.py")
    assert m["estimate_time_constant_s"] == pytest.approx(0.1, rel=0.02)
    assert m["max_position_error_compensated_m"] < m["max_position_error_uncompensated_m"]


def test_sensor_ring_push_moves_the_vehicle_along_the_push(runs):
    # The admittance (3.21) with S = 0 integrates the filtered interaction force: the vehicle moves along the
    # push at s2 (45 deg, inward: towards -x, -y) and, the ring being symmetric about that axis, not across it.
    m = _metrics(runs, "sensor_ring_interaction.py")
    assert m["push1_displacement_along_m"] > 0.1
    assert m["push1_displacement_across_m"] < 0.01 * m["push1_displacement_along_m"]
    assert m["solver_failures"] == 0


def test_astc_tilts_as_the_circular_sinusoid_demands(runs):
    # p_d = [sin(w t), cos(w t), 1] m with w = 1.9 rad/s: a horizontal acceleration of constant magnitude
    # w^2 = 3.61 m/s^2 once ramped in (4 s), which a quadrotor holds at the tilt atan(w^2 / g).
    m = _metrics(runs, "astc.py")
    assert m["max_tilt_deg"] == pytest.approx(math.degrees(math.atan(1.9 ** 2 / 9.81)), abs=0.5)
    assert m["rms_position_error_m"] < 0.02


def test_sensor_ring_loop_in_python_is_the_catalogue_loop():
    # The script writes the Fig. 3.3 loop as Python data; apart from its own pushes it is scenarios/ch3.yaml's.
    sys.path.insert(0, str(DIAGRAMS))
    try:
        path = DIAGRAMS / "sensor_ring_interaction.py"
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(DIAGRAMS))
    catalogue = scenarios.load("ch3_push_hover").vehicles["quadrotor"]
    assert dataclasses.replace(module.LOOP, disturbances=[]) == dataclasses.replace(catalogue, disturbances=[])


def test_feedback_linearization_tracks_exactly_without_disturbance(runs):
    # (5.18)-(5.23) cancel the dynamics exactly; before the first load (4 s) the tracking error is round-off
    # and integration error only.
    m = _metrics(runs, "feedback_linearization.py")
    assert m["max_position_error_m"] < 1e-4 and m["max_orientation_error_rad"] < 1e-4
    assert math.isclose(m["alpha_rad"], math.radians(13.6), rel_tol=1e-12)
