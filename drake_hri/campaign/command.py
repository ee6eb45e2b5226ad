"""``drake-hri sweep CAMPAIGN [--out DIR] [--samples N] [--workers W] [--scheduler tcp://HOST:PORT]
[--set YAML]``: run a campaign on Dask and write DIR/results.parquet, DIR/campaign.yaml, DIR/summary.html."""

from __future__ import annotations

import argparse
import sys


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Adds the ``sweep`` command to an argparse ``subparsers`` object and returns its parser."""
    p = subparsers.add_parser("sweep", help="run a campaign (many scenario runs) on Dask",
                              description=__doc__.splitlines()[0])
    p.add_argument("campaign", help="campaign file (.yaml) or the name of one in scenarios/campaigns")
    p.add_argument("--out", default=None, help="output folder (default: out/campaigns/<campaign>); a rerun "
                   "with the same folder runs only the missing rows")
    p.add_argument("--samples", type=int, default=None, help="variants per grid point (default: the file's)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   help="YAML merged over the base scenario of every variant, e.g. 'duration_s: 5.0' (repeat it: "
                   "merged in order)")
    p.add_argument("--retry-failed", action="store_true", help="rerun the error and timeout rows too")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run_sweep(args) -> int:
    """Runs ``args`` of :func:`add_sweep_parser`; exit code 0 (every row ok), 1 (some failed), 2 (refused),
    130 (interrupted; the finished rows are on disk)."""
    from drake_hri.campaign.engine import run_campaign
    from drake_hri.campaign.report import write_summary
    from drake_hri.campaign.spec import find_campaign
    try:
        out = args.out or f"out/campaigns/{find_campaign(args.campaign).stem}"
        run = run_campaign(args.campaign, out, scheduler=args.scheduler, workers=args.workers,
                           set_yaml=args.overrides, samples=args.samples, retry_failed=args.retry_failed,
                           progress=False if args.no_progress else None)
    except ValueError as e:
        print(f"drake-hri sweep: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"drake-hri sweep: interrupted; finished rows are in {out}/results.parquet (rerun to resume)",
              file=sys.stderr)
        return 130
    summary = write_summary(run.campaign, run.results, run.out_dir)
    counts = run.results["status"].value_counts().to_dict()
    print(f"{run.campaign.campaign}: ran {run.ran}, skipped {run.skipped} finished; rows {counts}")
    print(f"wrote {run.out_dir}/results.parquet, {summary}")
    return 0 if set(counts) <= {"ok"} else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m drake_hri.campaign")
    add_sweep_parser(parser.add_subparsers(dest="command", required=True))
    return run_sweep(parser.parse_args(argv))
