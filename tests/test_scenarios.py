"""Scenario runner, YAML loading and the drake-hri command, on the foundation's `hover` scenario."""

import json
import subprocess
import sys

import pytest

from drake_hri import scenarios
from drake_hri.scenarios.hover import HoverConfig


@pytest.fixture(scope="module")
def hover_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hover")
    return scenarios.run("hover", out), out


def test_hover_holds_to_1e6_for_both_vehicles(hover_run):
    result, _ = hover_run
    for kind in ("hexarotor", "quadrotor"):
        assert result.metrics[f"max_position_drift_m_{kind}"] < 1e-6
        assert result.metrics[f"max_attitude_drift_rad_{kind}"] < 1e-6
    assert result.metrics["real_time_factor"] > 0
    assert result.logs["x_hexarotor"].t[-1] == pytest.approx(10.0)


def test_outputs_are_written(hover_run):
    result, out = hover_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == set(result.metrics)
    assert (out / "hover_drift.png").stat().st_size > 10_000
    html = (out / "replay.html").read_text()
    assert "<html" in html.lower() and len(html) > 100_000  # the recording is embedded


def test_catalog_lists_hover_and_every_yaml_scenario_names_a_known_builder():
    entries = scenarios.catalog()
    assert "hover" in entries
    known = scenarios.builders()
    for name, entry in entries.items():
        assert entry.builder in known, f"{name}: builder {entry.builder} not registered"
        scenarios.load_config(entry)  # every YAML config loads against its schema


def test_overrides_and_yaml_errors(tmp_path):
    entry = scenarios.find("hover")
    config = scenarios.load_config(entry, "duration_s: 2.5", altitude_m=3.0)
    assert isinstance(config, HoverConfig)
    assert (config.duration_s, config.altitude_m) == (2.5, 3.0)
    with pytest.raises(ValueError, match="unknown override"):
        scenarios.load_config(entry, altitudee_m=3.0)
    with pytest.raises(ValueError, match="unknown to the schema"):
        scenarios.load_config(entry, "altitudee_m: 3.0")
    bad = tmp_path / "bad.yaml"
    bad.write_text("mine:\n  builder: hover\n  config:\n    duration: 1.0\n")
    with pytest.raises(ValueError, match="unknown to the schema"):
        scenarios.run(str(bad))
    bad.write_text("mine:\n  builder: hover\n  confg: {}\n")
    with pytest.raises(ValueError, match="unknown keys"):
        scenarios.find(str(bad))
    bad.write_text("mine:\n  builder: nope\n")
    with pytest.raises(ValueError, match="unknown builder"):
        scenarios.run(str(bad))
    with pytest.raises(ValueError, match="unknown scenario"):
        scenarios.find("no_such_scenario")


def test_yaml_file_path_runs(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text("short_hover:\n  builder: hover\n  config:\n    duration_s: 0.5\n")
    result = scenarios.run(str(path))
    assert result.name == "short_hover"
    assert result.logs["x_quadrotor"].t[-1] == pytest.approx(0.5)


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


def test_every_scenario_has_a_diagram_script_and_every_script_a_scenario():
    import pathlib
    import re
    root = pathlib.Path(__file__).resolve().parents[1]
    scripts = {p.stem: p.read_text() for p in (root / "diagrams").glob("*.py")}
    assert set(scripts) == set(scenarios.catalog())
    for name, text in scripts.items():
        assert re.search(rf'run_scenario_script\("{name}"', text), name
