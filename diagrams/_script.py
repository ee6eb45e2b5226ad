"""What every script in diagrams/ shares: its command line, the Graphviz picture and the report.

Not a script itself (the leading underscore): the scripts import it from their own folder.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import shutil
import subprocess
import sys


def parse_args(doc: str, name: str) -> argparse.Namespace:
    """``--out DIR`` (default ``out/<name>``) and ``--duration S`` (default: the experiment's own)."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=f"out/{name}", help="output folder (default: %(default)s)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="simulated time [s] (default: the experiment's own)")
    args = parser.parse_args()
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        parser.error(f"--duration {args.duration}: must be a finite number of seconds > 0")
    from drake_hri.scenarios.outputs import prepare_out_dir
    try:
        prepare_out_dir(args.out)   # before anything is simulated
    except ValueError as e:
        parser.error(str(e))
    return args


def load_scenario(name: str, args: argparse.Namespace):
    """The catalogue scenario ``name`` with ``--duration`` merged over it, its analysis settings checked
    against it (as ``scenarios.run_scenario`` does before building); exits with the message if refused."""
    from drake_hri import scenarios
    try:
        return scenarios.load_checked(name, "" if args.duration is None else f"{{duration_s: {args.duration!r}}}")
    except ValueError as e:
        sys.exit(f"{name}: {e}")


def write_diagram(diagram, out) -> None:
    """``out/diagram.dot`` (Graphviz, one level of subsystems) and ``out/diagram.svg`` when ``dot`` is on PATH."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dot = out / "diagram.dot"
    dot.write_text(diagram.GetGraphvizString(max_depth=1), encoding="utf-8")
    if shutil.which("dot") is None:
        print(f"Graphviz 'dot' is not on PATH: kept {dot}, no diagram.svg", flush=True)
        return
    subprocess.run(["dot", "-Tsvg", str(dot), "-o", str(out / "diagram.svg")], check=True)


def report(name: str, scenario, loops, sim, out) -> None:
    """Evaluates ``scenario.analysis`` on the simulation ``sim`` of ``loops``, writes metrics.json, the figures
    and scenario.yaml into ``out`` and prints the metrics; exits with 1 if the run stopped early."""
    from drake_hri.analysis import RunData
    from drake_hri.scenarios import ScenarioResult
    run = RunData(scenario=scenario, loops=loops, logs=sim.logs, real_time_factor=sim.real_time_factor)
    metrics, figures = {}, {}
    if scenario.analysis is not None:
        metrics, figures = scenario.analysis.evaluate(run), scenario.analysis.figures(run)
    metrics["real_time_factor"] = sim.real_time_factor
    metrics["real_time_factor_cpu"] = sim.real_time_factor_cpu
    write_report(ScenarioResult(name=name, metrics=metrics, logs=sim.logs, figures=figures, scenario=scenario,
                                partial=sim.partial, simulated_s=sim.simulated_s, error=sim.error), out)


def write_report(result, out) -> None:
    """Writes a :class:`~drake_hri.scenarios.ScenarioResult` into ``out`` and prints its metrics."""
    from drake_hri.scenarios import write_outputs
    path = write_outputs(result, out)
    print(json.dumps({k: float(v) for k, v in result.metrics.items()}, indent=2, sort_keys=True))
    print(f"wrote {path}/metrics.json, diagram.dot, {len(result.figures)} figure(s)")
    if result.partial:
        print(f"the run stopped at {result.simulated_s:.3f} s: {result.error}", file=sys.stderr)
        sys.exit(1)
