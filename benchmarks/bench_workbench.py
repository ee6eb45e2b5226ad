"""The workbench's latencies (issue 14):

* ``interact``: from starting a session (Meshcat server, diagram build) to the first frame drawn in a headless
  Chromium (the canvas no longer blank), for each vehicle;
* ``run``: from a fresh process to the first simulated step of ``drake-hri run`` (imports, catalogue, YAML,
  build, Simulator), measured in a subprocess so that imports count;
* report writing (report.html + logs.npz, the diagram redrawn) as a fraction of the simulation's wall time.

    .venv/bin/python benchmarks/bench_workbench.py [--scenario ch3_push_hover] [--duration 20]

Timings on a shared machine are noisy: run it a few times and read the ranges.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import threading
import time

from _cli import check_scenarios, positive_float

_FIRST_STEP = r"""
import time
t0 = time.perf_counter()
import sys
from drake_hri import scenarios
from drake_hri.station import BuildScenario, apply_simulator_config
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus
scenario = scenarios.load(sys.argv[1])
diagram, handles = BuildScenario(scenario)
simulator = Simulator(diagram)
apply_simulator_config(scenario.simulator_config, simulator)
handles.initialize(simulator.get_mutable_context())
first = {}
def monitor(context):
    if context.get_time() > 0 and "t" not in first:
        first["t"] = time.perf_counter() - t0
        return EventStatus.ReachedTermination(diagram, "first step")
    return EventStatus.DidNothing()
simulator.set_monitor(monitor)
simulator.Initialize()
simulator.AdvanceTo(scenario.duration_s)
print(first["t"])
"""


def first_frame_s(vehicle: str) -> dict:
    """Seconds from the session's start to its Meshcat server up, and to the first drawn frame in Chromium."""
    import io

    import numpy as np
    from PIL import Image
    from playwright.sync_api import sync_playwright

    from drake_hri.interact import InteractiveSession
    from drake_hri.viz import StartMeshcat
    sys.path.insert(0, "tests")
    from test_browser import CHROMIUM, FLAGS, MIN_DRAWN_FRACTION

    t0 = time.perf_counter()
    meshcat = StartMeshcat()
    session = InteractiveSession(vehicle, meshcat=meshcat, realtime_rate=1.0)
    built = time.perf_counter() - t0
    out = {}
    url = meshcat.web_url()  # Meshcat belongs to this (the main) thread

    def look():
        with sync_playwright() as p:
            browser = p.chromium.launch_persistent_context(tempfile.mkdtemp(), executable_path=CHROMIUM,
                                                           args=FLAGS, headless=True)
            out["chromium_launched_s"] = time.perf_counter() - t0
            page = browser.new_page()
            page.goto(url)
            canvas = page.locator("canvas").first
            canvas.wait_for(state="visible", timeout=60_000)
            out["canvas_visible_s"] = time.perf_counter() - t0
            while True:
                pixels = np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB"), dtype=int)
                if np.mean(np.any(np.abs(pixels - pixels[0, 0]) > 8, axis=2)) > MIN_DRAWN_FRACTION:
                    out["first_frame_s"] = time.perf_counter() - t0
                    break
            browser.close()

    person = threading.Thread(target=look)
    person.start()
    while person.is_alive():
        session.advance(0.05)
    return {"session_built_s": built, **out}


def run_first_step_s(name: str) -> float:
    done = subprocess.run([sys.executable, "-c", _FIRST_STEP, name], capture_output=True, text=True, check=True)
    return float(done.stdout.strip().splitlines()[-1])


def report_fraction(name: str, duration_s: float) -> dict:
    from drake_hri import scenarios
    from drake_hri.report import write_report
    from drake_hri.scenarios.outputs import write_outputs
    out = tempfile.mkdtemp()
    t0 = time.perf_counter()
    result = scenarios.run(name, None, overrides_yaml=f"{{duration_s: {duration_s}}}", progress=False)
    simulated = time.perf_counter() - t0
    write_outputs(result, out)
    t1 = time.perf_counter()
    write_report(result, out)
    written = time.perf_counter() - t1
    return {"run_wall_s": simulated, "report_s": written, "report_fraction": written / simulated}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ch3_push_hover")
    parser.add_argument("--duration", type=positive_float, default=20.0)
    args = parser.parse_args()
    check_scenarios(parser, [args.scenario], args.duration)
    for vehicle in ("quadrotor", "hexarotor"):
        print(f"interact --vehicle {vehicle}:", {k: round(v, 2) for k, v in first_frame_s(vehicle).items()})
    print(f"run {args.scenario}: first simulated step after {run_first_step_s(args.scenario):.2f} s")
    print(f"report of {args.scenario} ({args.duration} s):",
          {k: round(v, 3) for k, v in report_fraction(args.scenario, args.duration).items()})


if __name__ == "__main__":
    main()
