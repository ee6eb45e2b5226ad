"""The benchmark scripts refuse a bad command line before running anything: exit 2, the option and what would
be valid (argparse's ``error``), never a traceback. Nothing here is timed."""

import pathlib
import subprocess
import sys

import pytest

BENCHMARKS = pathlib.Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.mark.parametrize("script, args, message", [
    ("bench_floor.py", ["--duration", "0"], "argument --duration: 0.0: need a finite number > 0"),
    ("bench_all.py", ["hover", "--repeats", "x"], "argument --repeats: 'x' is not an integer; need an integer >= 1"),
    ("profile.py", ["ch4_astc_robustness", "--duration", "5"],
     "analysis.transient_s: 6.0; must lie in [0, duration_s = 5.0)"),
    ("bench_ch6.py", ["--duration", "0.5"], "so duration_s must be > 1.0"),
    ("bench_plant_floor.py", ["hover", "--vehicle", "nope"], "--vehicle nope: hover has hexarotor, quadrotor"),
])
def test_a_bad_command_line_is_refused_before_anything_runs(script, args, message):
    proc = subprocess.run([sys.executable, str(BENCHMARKS / script), *args], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stdout == ""  # nothing ran
