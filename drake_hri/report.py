"""A run that explains itself: ``report.html`` and ``logs.npz`` beside metrics.json, and ``drake-hri show NAME``.

``report.html`` holds, in one self-contained page (figures and the diagram inlined): the scenario's
description and thesis section, the resolved ``scenario.yaml`` (enough to rerun it exactly), the metrics table
with units (every key of metrics.json under its own name, ``id="metric-<name>"``) and the thesis' value where
its analysis states one (``THESIS_VALUES``, :class:`~drake_hri.analysis.series.ThesisValue`), the figures, the
Diagram drawn by Graphviz's ``dot`` from ``GetGraphvizString`` (or a note that ``dot`` is missing), and the
Meshcat replay embedded when the folder holds ``replay.html``. ``logs.npz`` holds every logged signal as
``<vehicle>/<signal>/t`` (s), ``.../values`` (N x k), ``.../labels`` and ``.../unit``.
"""

from __future__ import annotations

import base64
import html
import io
import json
import pathlib
import re
import shutil
import subprocess
import sys
import typing

import numpy as np

#: Unit of a metric from a token of its name (the library's naming: ``..._m``, ``..._rad_S0``, ``..._Nm``).
UNITS = {"m": "m", "mm": "mm", "s": "s", "1s": "s", "N": "N", "Nm": "N m", "rad": "rad", "deg": "deg",
         "mps": "m/s", "mps2": "m/s^2", "radps": "rad/s", "us": "µs", "Hz": "Hz", "Npm": "N/m", "kg": "kg",
         "percent": "%", "pct": "%", "fraction": "-", "factor": "-"}


def metric_unit(name: str) -> str:
    """The unit named by the last unit token of ``name`` ("-" for none)."""
    for token in reversed(name.split("_")):
        if token in UNITS:
            return UNITS[token]
    return "-"


def write_logs(logs: typing.Mapping[str, typing.Any], path) -> pathlib.Path:
    """``logs`` (name -> TimeSeries) as a compressed ``.npz`` (module docstring)."""
    arrays = {}
    for name, series in logs.items():
        arrays[f"{name}/t"] = np.asarray(series.t, dtype=float)
        arrays[f"{name}/values"] = np.asarray(series.values, dtype=float)
        arrays[f"{name}/labels"] = np.asarray(list(series.labels), dtype=str)
        arrays[f"{name}/unit"] = np.asarray(series.unit, dtype=str)
    path = pathlib.Path(path)
    with open(path, "wb") as f:
        np.savez_compressed(f, **arrays)
    return path


def diagram_svg(diagram, *, max_depth: int = 1) -> typing.Tuple[str, str]:
    """(SVG text, "") of ``diagram`` drawn by ``dot``, or ("", why not) when ``dot`` is missing or fails."""
    dot = shutil.which("dot")
    if dot is None:
        return "", "Graphviz's dot is not installed (Debian: apt-get install graphviz): the diagram is not drawn."
    source = diagram.GetGraphvizString(max_depth=max_depth)
    try:
        done = subprocess.run([dot, "-Tsvg"], input=source, capture_output=True, text=True, timeout=120,
                              check=True)
    except (subprocess.SubprocessError, OSError) as e:
        return "", f"dot failed ({type(e).__name__}: {e}): the diagram is not drawn."
    svg = done.stdout
    return svg[svg.find("<svg"):], ""


def _figure_png(fig, path: pathlib.Path) -> bytes:
    if path.is_file():
        return path.read_bytes()
    from drake_hri.viz import save_png
    buffer = io.BytesIO()
    save_png(fig, buffer)
    return buffer.getvalue()


def report_html(result, *, scenario_yaml: str, metrics: typing.Mapping[str, typing.Any], figures_png:
                typing.Mapping[str, bytes], svg: str, svg_note: str, replay: typing.Optional[str]) -> str:
    """The page (module docstring) from its parts."""
    e = html.escape
    description, thesis = about(result)
    published = thesis_values(result)
    rows = "".join(
        f'<tr id="metric-{e(k)}"><td class="name"><code>{e(k)}</code></td><td class="value">{e(_format(v))}</td>'
        f'<td>{e(metric_unit(k))}</td><td class="thesis">{e(str(published.get(k, "")))}</td></tr>'
        for k, v in sorted(metrics.items()))
    figures = "".join(
        f'<figure><img alt="{e(n)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'
        f"<figcaption>{e(n)}</figcaption></figure>" for n, png in figures_png.items()) or "<p>No figures.</p>"
    status = ""
    if getattr(result, "partial", False):
        status = (f'<p class="warn">The run stopped early at t = {result.simulated_s:.3f} s'
                  f"{': ' + e(result.error) if result.error else ''}; everything below holds what was simulated.</p>")
    diagram = f'<div class="diagram">{svg}</div>' if svg else f'<p class="warn">{e(svg_note)}</p>'
    replay_part = ('<p><a href="replay.html">Open the replay</a> (Meshcat recording; play it from the '
                   'Animation panel).</p><iframe src="replay.html" title="replay"></iframe>' if replay else
                   "<p>No replay (the run was made without Meshcat).</p>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(result.name)} - drake-hri report</title>
<style>
body {{ font: 15px/1.45 sans-serif; max-width: 1100px; margin: 1.5em auto; padding: 0 1em; color: #222; }}
table {{ border-collapse: collapse; }} td, th {{ border-bottom: 1px solid #ddd; padding: 2px 10px; }}
td.value {{ text-align: right; font-family: monospace; }} td.thesis {{ color: #555; }}
pre {{ background: #f6f6f6; padding: 0.8em;
overflow: auto; max-height: 30em; }} figure {{ display: inline-block; margin: 0.5em; }} img {{ max-width: 100%; }}
.warn {{ color: #a40; }} .diagram svg {{ max-width: 100%; height: auto; }}
iframe {{ width: 100%; height: 600px; border: 1px solid #ccc; }}
</style></head><body>
<h1>{e(result.name)}</h1>
<p class="description">{e(description) or "(no description)"}</p>
<p>Thesis section: <b>{e(thesis) or "none (beyond the thesis)"}</b></p>
{status}
<h2>Metrics</h2>
<table id="metrics"><tr><th>metric</th><th>value</th><th>unit</th><th>thesis</th></tr>{rows}</table>
<h2>Figures</h2>{figures}
<h2>Diagram</h2>{diagram}
<h2>Replay</h2>{replay_part}
<h2>Scenario (resolved)</h2>
<p>Rerun exactly with <code>drake-hri run scenario.yaml</code> in this folder.</p>
<pre id="scenario-yaml">{e(scenario_yaml)}</pre>
</body></html>
"""


def about(result) -> typing.Tuple[str, str]:
    """(description, thesis section) of a run's scenario ("" for a result built without one, as
    diagrams/hover.py does)."""
    scenario = getattr(result, "scenario", None)
    if scenario is None:
        return "", ""
    return scenario.description, scenario.thesis


def thesis_values(result) -> dict:
    """Metric name -> the :class:`~drake_hri.analysis.series.ThesisValue` its analysis states for the
    scenario's thesis section (empty without a scenario or without published values)."""
    from drake_hri.analysis.series import thesis_values as published
    scenario = getattr(result, "scenario", None)
    if scenario is None or scenario.analysis is None:
        return {}
    return published(scenario.analysis, scenario.thesis)


def _format(value) -> str:
    if value is None:
        return "not reached"
    if isinstance(value, bool) or isinstance(value, str):
        return str(value)
    return f"{float(value):.6g}"


def write_report(result, out_dir, *, diagram=None) -> pathlib.Path:
    """Writes ``report.html`` and ``logs.npz`` into ``out_dir`` (after ``write_outputs``: its metrics.json,
    scenario.yaml and PNGs are read when present; a missing PNG is drawn from ``result.figures``).

    Args:
        result: a :class:`~drake_hri.scenarios.ScenarioResult`.
        diagram: the run's Diagram, or None to build the scenario's again (without Meshcat) to draw it.
    """
    from drake_hri.params import save_dataclass
    from drake_hri.scenarios.outputs import json_metrics, prepare_out_dir, run_status
    out = prepare_out_dir(out_dir)
    metrics_path = out / "metrics.json"
    metrics = (json.loads(metrics_path.read_text(encoding="utf-8")) if metrics_path.is_file()
               else {**json_metrics(result.metrics), **run_status(result)})
    scenario = result.scenario
    yaml_path = out / "scenario.yaml"
    if yaml_path.is_file():
        scenario_yaml = yaml_path.read_text(encoding="utf-8")
    else:
        scenario_yaml = save_dataclass(scenario, child_name=result.name) if scenario is not None else ""
    figures = {name: _figure_png(fig, out / f"{name}.png") for name, fig in result.figures.items()}
    if diagram is None and scenario is not None and scenario.vehicles:
        from drake_hri.station import BuildScenario
        diagram, _ = BuildScenario(scenario)
    if diagram is not None:
        svg, note = diagram_svg(diagram)
    else:
        svg, note = "", "This scenario has no vehicles: no diagram."
    page = report_html(result, scenario_yaml=scenario_yaml, metrics=metrics, figures_png=figures, svg=svg,
                       svg_note=note, replay="replay.html" if (out / "replay.html").is_file() else None)
    (out / "report.html").write_text(page, encoding="utf-8")
    write_logs(result.logs, out / "logs.npz")
    return out / "report.html"


# --------------------------------------------------------------------------------------------------
# drake-hri show NAME
# --------------------------------------------------------------------------------------------------
def show_yaml(name: str, overrides_yaml="") -> str:
    """The resolved YAML of catalogue scenario ``name`` with ``overrides_yaml`` (one text or a list, as
    :func:`drake_hri.scenarios.load`): every key ``--set`` accepts, with its value."""
    from drake_hri import scenarios
    from drake_hri.params import save_dataclass
    return save_dataclass(scenarios.load(name, overrides_yaml), child_name=name)


def suggestions(name: str, n: int = 3) -> typing.List[str]:
    """The catalogue names closest to ``name`` (difflib), best first."""
    import difflib
    from drake_hri import scenarios
    names = sorted(scenarios.catalog())
    close = difflib.get_close_matches(name, names, n=n, cutoff=0.4)
    return close or [m for m in names if name.lower() in m.lower()][:n]


def add_show_parser(subparsers):
    """``drake-hri show`` on an argparse ``subparsers``."""
    import argparse
    p = subparsers.add_parser("show", help="print a scenario's resolved YAML (every key --set accepts)",
                              description="Prints the resolved YAML of a catalogue scenario: every key that "
                                          "--set accepts, with its value (defaults included).",
                              epilog="example:\n  drake-hri show ch3_push_hover --set 'duration_s: 5.0'",
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("name", help="scenario name (see drake-hri list)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   help="YAML text merged over the scenario (repeat it: merged in order)")
    return p


def run_show(args, out=None, err=None) -> int:
    """Prints the resolved YAML; an unknown name exits 2 with the closest names."""
    out, err = out or sys.stdout, err or sys.stderr
    from drake_hri import scenarios
    if args.name not in scenarios.catalog() and not re.search(r"\.ya?ml(:|$)", args.name):
        close = suggestions(args.name)
        print(f"drake-hri: error: unknown scenario '{args.name}'"
              + (f"; closest: {', '.join(close)}" if close else "") + "; `drake-hri list` shows all", file=err)
        return 2
    try:
        print(show_yaml(args.name, args.overrides), file=out, end="")
    except ValueError as e:
        print(f"drake-hri: error: {e}", file=err)
        return 2
    return 0
