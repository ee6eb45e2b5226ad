"""report.html, logs.npz and ``drake-hri show``: every scenario of the catalogue writes its report."""

from __future__ import annotations

import argparse
import html
import io
import json
import re

import numpy as np
import pytest

from drake_hri import report, scenarios
from drake_hri.scenarios.outputs import write_outputs

SHORT = "{duration_s: 0.5}"
#: Where 0.5 s is too short: the ASTC analysis refuses a transient beyond the run (shortened with it); the
#: chapter-6 analyses fail on runs that end before their first push (11 s is the shortest tried that works).
OVERRIDES = {**{name: "{duration_s: 0.5, analysis: {transient_s: 0.1}}" for name in
                ("ch4_astc_nominal", "ch4_astc_robustness", "ch4_astc_vs_stc")},
             **{name: "{duration_s: 11.0}" for name in scenarios.catalog() if name.startswith("ch6_")}}


def _run(name, tmp_path):
    result = scenarios.run(name, None, overrides_yaml=OVERRIDES.get(name, SHORT), progress=False)
    write_outputs(result, tmp_path)
    return result, report.write_report(result, tmp_path)


@pytest.mark.parametrize("name", sorted(scenarios.catalog()))
def test_every_scenario_writes_its_report(name, tmp_path):
    result, path = _run(name, tmp_path)
    page = path.read_text(encoding="utf-8")
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    for key in metrics:
        assert f'id="metric-{html.escape(key)}"' in page, key
    assert page.count('<tr id="metric-') == len(metrics)
    assert page.count("<img ") == len(result.figures)
    entry = scenarios.find(name)
    assert f'<p class="description">{html.escape(entry.description)}</p>' in page
    scenario = result.scenario
    if scenario is not None:   # a station scenario (not a chapter-6 builder's)
        if scenario.vehicles:
            assert "<svg" in page   # the diagram, drawn by dot
        yaml_text = html.unescape(re.search(r'<pre id="scenario-yaml">(.*?)</pre>', page, re.S).group(1))
        assert yaml_text == (tmp_path / "scenario.yaml").read_text(encoding="utf-8")
    with np.load(tmp_path / "logs.npz") as logs:
        for key, series in result.logs.items():
            np.testing.assert_array_equal(logs[f"{key}/t"], series.t)
            np.testing.assert_array_equal(logs[f"{key}/values"], series.values)
            assert list(logs[f"{key}/labels"]) == list(series.labels)


def test_the_resolved_yaml_reruns_the_same_scenario(tmp_path):
    result, _ = _run("ch3_push_hover", tmp_path)
    from drake_hri.params import save_dataclass
    again = scenarios.load(f"{tmp_path / 'scenario.yaml'}")
    assert again.vehicles == result.scenario.vehicles and again.analysis == result.scenario.analysis
    assert save_dataclass(again) == save_dataclass(result.scenario)   # SimulatorConfig has no ==


def test_report_says_when_dot_is_missing(tmp_path, monkeypatch):
    monkeypatch.setattr(report.shutil, "which", lambda name: None)
    _, path = _run("hover", tmp_path)
    assert "dot is not installed" in path.read_text(encoding="utf-8")


@pytest.mark.parametrize("name,unit", [("max_drift_m", "m"), ("push1_displacement_along_m", "m"),
                                       ("tilt_rad_S0", "rad"), ("qp_solve_time_us_median", "µs"),
                                       ("real_time_factor", "-"), ("max_torque_Nm", "N m"), ("count", "-")])
def test_metric_units_from_names(name, unit):
    assert report.metric_unit(name) == unit


def _show(argv):
    sub = argparse.ArgumentParser().add_subparsers(dest="command")
    report.add_show_parser(sub)
    args = sub._name_parser_map["show"].parse_args(argv)
    out, err = io.StringIO(), io.StringIO()
    return report.run_show(args, out=out, err=err), out.getvalue(), err.getvalue()


def test_show_prints_every_key_with_its_default():
    code, out, err = _show(["ch3_push_hover", "--set", "duration_s: 5.0"])
    assert code == 0 and err == ""
    assert "duration_s: 5.0" in out
    for key in ("random_seed:", "fast_log_period_s:", "simulator_config:", "interaction_filter:",
                "admittance:", "stiffness_Npm:", "disturbance_frame_sample_s:"):
        assert key in out, key   # defaults included, not only what the YAML file sets
    path_free = out.split("\n", 1)[1]
    assert "ch3_push_hover:" in out.split("\n", 1)[0] and path_free


def test_show_unknown_name_suggests_the_closest():
    code, out, err = _show(["ch3_push_hovr"])
    assert code == 2 and out == ""
    assert "unknown scenario 'ch3_push_hovr'" in err and "closest: ch3_push_hover" in err
