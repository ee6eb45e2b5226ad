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
#: chapter-6 analyses refuse runs of 1 s or less (they read the run after the observer's convergence).
OVERRIDES = {**{name: "{duration_s: 0.5, analysis: {transient_s: 0.1}}" for name in
                ("ch4_astc_nominal", "ch4_astc_robustness", "ch4_astc_vs_stc")},
             **{name: "{duration_s: 2.0}" for name in scenarios.catalog() if name.startswith("ch6_")}}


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
    assert page.count('<tr id="metric-') == len(metrics) == page.count('<td class="thesis">')
    published = report.thesis_values(result)
    for key in metrics:
        shown = html.escape(str(published[key])) if key in published else ""
        assert f'<td class="thesis">{shown}</td>' in _row(page, key), key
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


def test_figures_are_cropped_as_a_tight_savefig_crops_them():
    """``viz.save_png`` crops to the artists in one draw: the image matplotlib's ``bbox_inches="tight"`` gives
    (two draws), to a pixel of rounding, and not the uncropped figure."""
    from PIL import Image

    from drake_hri import viz
    fig, axes = viz.figure(2, 1, title="a suptitle that reaches out", width=6.0)
    t = np.linspace(0.0, 1.0, 50)
    for ax in axes[:, 0]:
        viz.plot_series(ax, t, np.column_stack([t, t ** 2]), labels=["a", "b"], ylabel="a long y label [units]")
    ours, tight = io.BytesIO(), io.BytesIO()
    viz.save_png(fig, ours)
    fig.savefig(tight, format="png", dpi=110, bbox_inches="tight")
    ours, tight = Image.open(ours).size, Image.open(tight).size
    assert all(abs(a - b) <= 1 for a, b in zip(ours, tight)), (ours, tight)
    assert ours != (round(fig.get_figwidth() * 110), round(fig.get_figheight() * 110))


def _row(page, key):
    return re.search(rf'<tr id="metric-{re.escape(html.escape(key))}">(.*?)</tr>', page, re.S).group(1)


def test_the_thesis_value_stands_beside_its_metric(tmp_path):
    """Sec 2.5.1 prints ~0.35 m and ~0.05 m for the largest position errors without and with compensation
    (Fig. 2.4(d)) and nothing for the real-time factor: the report says so."""
    _, path = _run("ch2_hover_constant_wind", tmp_path)
    page = path.read_text(encoding="utf-8")
    assert '<td class="thesis">≈ 0.35 (sec 2.5.1, Fig. 2.4(d): ~0.35 m)</td>' in _row(
        page, "max_position_error_uncompensated_m")
    assert '<td class="thesis">≈ 0.05 (sec 2.5.1, Fig. 2.4(d): ~0.05 m)</td>' in _row(
        page, "max_position_error_compensated_m")
    assert '<td class="thesis">&lt; 1 (sec 2.5.1, Fig. 2.4(d): less than 1 s)</td>' in _row(
        page, "settling_time_compensated_s")
    assert '<td class="thesis"></td>' in _row(page, "real_time_factor")


def test_every_thesis_value_names_a_metric_of_a_scenario_of_its_section():
    """No stated value is lost to a typo or a renamed metric: each one is a metric the golden run of some
    catalogue scenario with that analysis and section produced, and each (analysis, section) has a scenario."""
    import pathlib
    from drake_hri.analysis import AnalysisSpec
    from drake_hri.analysis.series import ThesisValue, thesis_values
    golden = pathlib.Path(__file__).parent / "golden"
    stated = {(cls, section): set(values) for cls in AnalysisSpec.__args__
              for section, values in getattr(cls, "THESIS_VALUES", {}).items()}
    assert stated, "no analysis states a thesis value"
    produced = {}
    for name in scenarios.catalog():
        scenario = scenarios.load(name)
        key = (type(scenario.analysis), scenario.thesis)
        if key in stated and (golden / f"{name}.json").is_file():
            produced.setdefault(key, set()).update(json.loads((golden / f"{name}.json").read_text())["metrics"])
            assert all(isinstance(v, ThesisValue) for v in thesis_values(scenario.analysis, scenario.thesis).values())
    for key, metrics in stated.items():
        assert key in produced, f"{key[0].__name__} states values for sec {key[1]}: no scenario of it"
        assert metrics <= produced[key], (key, sorted(metrics - produced[key]))


def test_thesis_value_refuses_a_bad_relation():
    from drake_hri.analysis.series import ThesisValue
    with pytest.raises(ValueError, match="relation = '~'"):
        ThesisValue(1.0, "sec 1", "~")
    with pytest.raises(ValueError, match="reference"):
        ThesisValue(1.0, "")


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
