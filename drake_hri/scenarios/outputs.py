"""What a run leaves in its output folder: metrics.json, scenario.yaml, one PNG per figure, replay.html."""

from __future__ import annotations

import json
import math
import os
import pathlib
import tempfile


def prepare_out_dir(out_dir) -> pathlib.Path:
    """Creates ``out_dir`` and checks it is a writable folder, before anything is simulated."""
    out = pathlib.Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder; give a folder (new or existing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".write_check_"):
            pass
    except OSError as e:
        raise ValueError(f"--out {out}: cannot write there ({e.strerror or e}); give a writable folder") from None
    return out


def json_metrics(metrics) -> dict:
    """Metrics as JSON values: floats, with None (null) for non-finite values ("not reached")."""
    out = {}
    for key, value in metrics.items():
        if isinstance(value, (bool, str)) or value is None:
            out[key] = value
            continue
        value = float(value)
        out[key] = value if math.isfinite(value) else None
    return out


def write_outputs(result, out_dir, *, meshcat=None) -> pathlib.Path:
    """Writes metrics.json (with ``partial`` and ``simulated_s`` when the run stopped early, and the error),
    scenario.yaml, <figure>.png, (with a meshcat) replay.html, report.html and logs.npz into ``out_dir``; the
    replay labels every vehicle (:func:`drake_hri.replay.replay_html`), the report explains the run
    (:func:`drake_hri.report.write_report`)."""
    import matplotlib.pyplot as plt
    out = prepare_out_dir(out_dir)
    metrics = {**json_metrics(result.metrics), **run_status(result)}
    _write_text(out / "metrics.json", json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    scenario = getattr(result, "scenario", None)
    if scenario is not None:
        from drake_hri.params import save_dataclass
        _write_text(out / "scenario.yaml", f"# drake-hri run {out / 'scenario.yaml'}:{result.name}\n"
                    + save_dataclass(scenario, child_name=result.name))
    from drake_hri.viz import save_png
    for name, fig in result.figures.items():
        save_png(fig, out / f"{name}.png")
        plt.close(fig)
    if meshcat is not None:
        if scenario is not None and scenario.vehicles:
            from drake_hri.replay import replay_html
            page = replay_html(meshcat, result.logs, list(scenario.vehicles))
        else:
            page = meshcat.StaticHtml()
        _write_text(out / "replay.html", page)
    from drake_hri.report import write_report
    write_report(result, out, diagram=getattr(result, "diagram", None))
    return out


def run_status(result) -> dict:
    """``{"partial": true, "simulated_s": t, "error": ...}`` for a run that stopped early, ``{"simulated_s": t,
    "error": ...}`` for a complete one whose analysis failed, else ``{}``."""
    partial, error = getattr(result, "partial", False), getattr(result, "error", "")
    if not (partial or error):
        return {}
    status = {"partial": True} if partial else {}
    status["simulated_s"] = float(result.simulated_s)
    if error:
        status["error"] = error
    return status


def _write_text(path: pathlib.Path, text: str) -> None:
    """Writes through a temporary file, so that an interrupted write never leaves half a file."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
