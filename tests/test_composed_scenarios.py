"""Scenarios written in YAML alone (scenarios/composed.yaml), from parts the thesis used in other chapters.

ring_on_hexarotor: with S = 0 the admittance's final displacement is the push's impulse over D, at most
  J / D = 2 N x (3 s - 0.5 s) / 2 N s/m = 2.5 m (a raised-cosine ramp carries half its force on average); the
  observer's lag (1/K_I = 0.2 s) hands the last ~F/K_I of impulse to the disturbance when the button opens,
  0.2 m at most. A fully actuated vehicle follows it without tilting.
observer_into_astc: the observer's estimate is a first-order lag of time constant 1/K_I = 0.1 s (2.20) that
  reaches the applied steps; the ASTC fed with it tracks the sinusoid.
"""

import json
import subprocess
import sys

import pytest


@pytest.fixture(scope="module")
def ring(catalogue_run):
    return catalogue_run("ring_on_hexarotor").metrics


def test_ring_on_hexarotor_moves_along_the_button_normal_without_tilting(ring):
    along = ring["push1_displacement_along_m"]
    assert 2.5 - 0.2 - 0.05 <= along <= 2.5 + 1e-6, along
    assert ring["push1_displacement_across_m"] < 1e-3 * along
    assert ring["push1_drift_after_m"] < 0.01  # coasting after 5 s: v0 (M/D) exp(-5 D/M) < 1 cm
    assert ring["max_tilt_change_rad"] < 1e-3
    assert ring["solver_failures"] == 0


def test_observer_into_astc(catalogue_run):
    m = catalogue_run("observer_into_astc").metrics
    assert m["estimate_time_constant_s"] == pytest.approx(0.1, rel=0.02)
    assert m["estimate_steady_error_N"] < 1e-3
    assert m["rms_position_error_m"] < 0.1
    assert m["max_position_error_m"] < 0.5  # the 1 m initial error is gone after 6 s


@pytest.mark.parametrize("name", ["ring_on_hexarotor", "observer_into_astc"])
def test_composed_scenarios_run_from_the_cli(name, tmp_path):
    done = subprocess.run([sys.executable, "-m", "drake_hri.cli", "run", name, "--out", str(tmp_path),
                           "--no-replay", "--set", "{duration_s: 0.5}"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "metrics.json").read_text())["real_time_factor"] > 0
