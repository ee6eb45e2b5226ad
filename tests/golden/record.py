#!/usr/bin/env python3
"""Records every catalogue scenario's metrics and wall time as tests/golden/<scenario>.json.

    python tests/golden/record.py [NAME ...]

The golden files pin the metrics of the code that wrote them; tests/test_golden.py compares every later
run with them (1e-9 relative, or the reason recorded in docs/deviations.md). Rerun it only on purpose,
with the reason in the commit message. Re-recording an existing file keeps its ``wall_time_s``: that is the
wall time before the station redesign, the baseline benchmarks/bench_all.py compares every scenario with.
"""

import json
import math
import pathlib
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent


def record(name: str) -> dict:
    from drake_hri import scenarios
    t0 = time.perf_counter()
    result = scenarios.run(name)
    wall = time.perf_counter() - t0
    metrics = {k: (float(v) if v is not None and math.isfinite(float(v)) else None)
               for k, v in result.metrics.items()}
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                            cwd=HERE).stdout.strip()
    return {"scenario": name, "commit": commit, "wall_time_s": wall, "metrics": metrics}


def main(names):
    from drake_hri import scenarios
    names = names or sorted(scenarios.catalog())
    for name in names:
        data = record(name)
        path = HERE / f"{name}.json"
        if path.exists():
            data["wall_time_s"] = json.loads(path.read_text())["wall_time_s"]
        path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
        print(f"{name}: {len(data['metrics'])} metrics, {data['wall_time_s']:.1f} s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
