#!/usr/bin/env python3
"""Every catalogue scenario's wall time and real-time factor, against the golden files' (tests/golden/),
which were recorded before the station redesign.

    python benchmarks/bench_all.py [NAME ...] [--repeats K]

Each scenario runs ``--repeats`` times in this process (the first run of a process also loads the compiled
kernels: run once more, or warm up with a short scenario, before reading the first row); the table gives the
fastest wall time (load, build, simulate, analyse, figures: what ``scenarios.run`` costs a user), the
real-time factor of that run's simulation, and the ratio to the golden wall time. Timing is elapsed time, so
run it on a quiet machine; the per-update cost of each thesis system is ``bench_systems.py``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import matplotlib

matplotlib.use("Agg")

GOLDEN = pathlib.Path(__file__).resolve().parents[1] / "tests" / "golden"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="scenarios (default: the whole catalogue)")
    parser.add_argument("--repeats", type=int, default=1, help="runs per scenario (the fastest is reported)")
    args = parser.parse_args()
    import matplotlib.pyplot as plt
    from drake_hri import scenarios
    scenarios.run("hover", overrides_yaml="{duration_s: 0.5}", progress=False)  # load the kernels once
    names = args.names or sorted(scenarios.catalog())
    print(f"| scenario | wall [s] | real-time factor | golden wall [s] | wall / golden |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name in names:
        best, rtf = float("inf"), float("nan")
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            result = scenarios.run(name, progress=False)
            wall = time.perf_counter() - t0
            plt.close("all")
            if wall < best:
                best, rtf = wall, result.metrics.get("real_time_factor", float("nan"))
        golden_file = GOLDEN / f"{name}.json"
        golden = json.loads(golden_file.read_text())["wall_time_s"] if golden_file.exists() else float("nan")
        print(f"| {name} | {best:.1f} | {rtf:.2f} | {golden:.1f} | {best / golden:.2f} |", flush=True)


if __name__ == "__main__":
    main()
