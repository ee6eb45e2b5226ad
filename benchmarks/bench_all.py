#!/usr/bin/env python3
"""Every catalogue scenario's wall time and real-time factors against the golden files' (tests/golden/, recorded
before the station redesign), then the microseconds per update of each thesis system (``bench_systems.py``).

    python benchmarks/bench_all.py [NAME ...] [--repeats K] [--no-systems]

Each scenario runs ``--repeats`` times in this process (the first run of a process also loads the compiled
kernels: run once more, or warm up with a short scenario, before reading the first row); the table gives the
fastest wall time (load, build, simulate, analyse, figures: what ``scenarios.run`` costs a user), the
real-time factors of that run's simulation over wall time and over the process's CPU time (the CPU one is
the steadier on a shared machine), and the ratio to the golden wall time. Run it on a quiet machine.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import matplotlib
from _cli import check_scenarios, positive_int

matplotlib.use("Agg")

GOLDEN = pathlib.Path(__file__).resolve().parents[1] / "tests" / "golden"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="scenarios (default: the whole catalogue)")
    parser.add_argument("--repeats", type=positive_int, default=1, help="runs per scenario (the fastest is reported)")
    parser.add_argument("--no-systems", action="store_true", help="skip the per-update table")
    args = parser.parse_args()
    check_scenarios(parser, args.names)
    import matplotlib.pyplot as plt
    from drake_hri import scenarios
    scenarios.run("hover", overrides_yaml="{duration_s: 0.5}", progress=False)  # load the kernels once
    names = args.names or sorted(scenarios.catalog())
    print("| scenario | wall [s] | real-time factor (wall) | real-time factor (CPU) | golden wall [s] | wall / golden |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name in names:
        best, rtf, rtf_cpu = float("inf"), float("nan"), float("nan")
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            result = scenarios.run(name, progress=False)
            wall = time.perf_counter() - t0
            plt.close("all")
            if wall < best:
                best = wall
                rtf = result.metrics.get("real_time_factor", float("nan"))
                rtf_cpu = result.metrics.get("real_time_factor_cpu", float("nan"))
        golden_file = GOLDEN / f"{name}.json"
        golden = json.loads(golden_file.read_text())["wall_time_s"] if golden_file.exists() else float("nan")
        print(f"| {name} | {best:.2f} | {rtf:.1f} | {rtf_cpu:.1f} | {golden:.1f} | {best / golden:.2f} |", flush=True)
    if not args.no_systems:
        import bench_systems
        print()
        bench_systems.main([])


if __name__ == "__main__":
    main()
