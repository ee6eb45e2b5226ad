"""Campaign benchmark: throughput with 1 and 2 Dask workers, and Dask's per-task overhead over direct runs.

    python benchmarks/bench_campaign.py [--runs N] [--duration S] [--overhead-runs N] [--overhead-duration S]

Throughput: a campaign of ``--runs`` ``ch2_hover_constant_wind`` variants (both vehicles at a random
hover altitude, a new noise seed each, ``--duration`` simulated seconds) on a LocalCluster of 1 and of 2
single-threaded worker processes, warmed up first (every worker has run the scenario once: imports and
compiled kernels ready), timed from submission to the last row on disk; runs per minute and the 2-worker
speed-up. Overhead: ``--overhead-runs`` variants of ``--overhead-duration`` simulated seconds run one
after the other in this process through the campaign's scenario adapter (``scenarios.run``), then the
same variants as a campaign on one warm worker; overhead = (campaign wall time - direct wall time) /
direct wall time, and Dask's own share = (campaign wall time - the runs' wall time inside the worker) /
the latter (insensitive to load changing between the two phases). Everything else on the machine
competes for the same cores: run it on a quiet machine and repeat.
"""

import argparse
import pathlib
import tempfile
import time

from drake_hri.campaign import dask_client, load_campaign, run_campaign
from drake_hri.campaign.adapter import scenario_api
from drake_hri.campaign.engine import plan
from _cli import positive_float, positive_int

CAMPAIGN = """campaign: bench_campaign
scenario: ch2_hover_constant_wind
set: {{duration_s: {duration}}}
seed: 7
samples: {samples}
random:
  altitude_m:
    uniform: [0.8, 1.2]
    paths: [vehicles.compensated.reference.position_m.2, vehicles.uncompensated.reference.position_m.2]
"""


def write_campaign(folder: pathlib.Path, samples: int, duration: float) -> pathlib.Path:
    path = folder / f"bench_{samples}_{duration:g}.yaml"
    path.write_text(CAMPAIGN.format(samples=samples, duration=duration))
    return path


def _warm():
    """One short run: imports, the scenario catalogue and compiled kernels ready in this process."""
    scenario_api("ch2_hover_constant_wind", '{"duration_s": 4.0}', run=True)


def timed_campaign(path, out, client):
    """(wall time from submission to the last row, sum of the runs' own wall times in the workers)."""
    t0 = time.perf_counter()
    run = run_campaign(path, out, client=client, progress=False)
    wall = time.perf_counter() - t0
    bad = run.results[run.results["status"] != "ok"]
    if len(bad):
        raise RuntimeError(f"benchmark runs failed: {bad['error'].tolist()}")
    return wall, float(run.results["wall_time_s"].sum())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=positive_int, default=8)
    parser.add_argument("--duration", type=positive_float, default=10.0)
    parser.add_argument("--overhead-runs", type=positive_int, default=3)
    parser.add_argument("--overhead-duration", type=positive_float, default=30.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        path = write_campaign(tmp, args.runs, args.duration)
        rates = {}
        for workers in (1, 2):
            with dask_client(workers=workers, dashboard_address=":0") as client:
                client.run(_warm)
                wall, _ = timed_campaign(path, tmp / f"throughput_{workers}", client)
            rates[workers] = 60.0 * args.runs / wall
            print(f"{workers} worker(s): {args.runs} runs of {args.duration:g} s in {wall:.1f} s = "
                  f"{rates[workers]:.1f} runs/min")
        print(f"speed-up with 2 workers: {rates[2] / rates[1]:.2f}x (target >= 1.8x on 2 free cores)")

        path = write_campaign(tmp, args.overhead_runs, args.overhead_duration)
        campaign = load_campaign(path)
        _warm()
        t0 = time.perf_counter()
        for v in plan(campaign):
            scenario_api(campaign.scenario, v.overrides_yaml, run=True)
        direct = time.perf_counter() - t0
        with dask_client(workers=1, dashboard_address=":0") as client:
            client.run(_warm)
            dask_wall, in_worker = timed_campaign(path, tmp / "overhead", client)
        print(f"{args.overhead_runs} runs of {args.overhead_duration:g} s: direct {direct:.1f} s, campaign on 1 "
              f"worker {dask_wall:.1f} s (runs inside the worker: {in_worker:.1f} s), overhead "
              f"{100 * (dask_wall - direct) / direct:+.1f} % ({(dask_wall - direct) / args.overhead_runs:+.2f} s "
              "per task; target < 5 %)")
        print(f"Dask's own share (campaign wall time over the runs' time inside the worker): "
              f"{100 * (dask_wall - in_worker) / in_worker:+.1f} %, "
              f"{(dask_wall - in_worker) / args.overhead_runs:.3f} s per task")


if __name__ == "__main__":
    main()
