"""The ``drake-hri`` command: list and run scenarios.

    drake-hri list
    drake-hri run NAME_OR_YAML [--out DIR] [--set YAML] [--no-replay]

``run`` writes DIR/metrics.json, one PNG per figure and DIR/replay.html (a Meshcat recording; the Meshcat
server it starts listens on localhost). ``--set`` merges YAML text over the scenario's config, e.g.
``--set "duration_s: 2.0"``.
"""

from __future__ import annotations

import argparse
import json
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-hri", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the scenarios")
    run_p = sub.add_parser("run", help="run a scenario")
    run_p.add_argument("scenario", help="scenario name, file.yaml or file.yaml:name")
    run_p.add_argument("--out", default=None, help="output folder (default: out/<scenario>)")
    run_p.add_argument("--set", dest="overrides", default="", help="YAML text merged over the config")
    run_p.add_argument("--no-replay", action="store_true", help="do not start Meshcat or write replay.html")
    args = parser.parse_args(argv)

    from drake_hri import scenarios
    if args.command == "list":
        for name, entry in sorted(scenarios.catalog().items()):
            print(f"{name:32s} {entry.description}")
        return 0
    try:
        entry = scenarios.find(args.scenario)
        out = args.out or f"out/{entry.name}"
        meshcat = None
        if not args.no_replay:
            from drake_hri.viz import StartMeshcat
            meshcat = StartMeshcat()
        result = scenarios.run(args.scenario, None, meshcat=meshcat, overrides_yaml=args.overrides)
        path = scenarios.write_outputs(result, out, meshcat=meshcat)
    except ValueError as e:
        print(f"drake-hri: error: {e}", file=sys.stderr)
        return 2
    print(json.dumps({k: float(v) for k, v in result.metrics.items()}, indent=2, sort_keys=True))
    print(f"wrote {path}/metrics.json, {len(result.figures)} figure(s)"
          + ("" if args.no_replay else ", replay.html"))
    return 0


def run_scenario_script(name: str, description: str = "") -> None:
    """The body of every ``diagrams/<scenario>.py``: ``--out DIR`` (default ``out/<scenario>``), run the
    scenario, write metrics.json, figures and replay.html, print the metrics."""
    parser = argparse.ArgumentParser(description=description or f"Runs scenario {name}.",
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=f"out/{name}", help="output folder (default: %(default)s)")
    parser.add_argument("--set", dest="overrides", default="", help="YAML text merged over the config")
    args = parser.parse_args()
    sys.exit(main(["run", name, "--out", args.out, "--set", args.overrides]))


if __name__ == "__main__":
    sys.exit(main())
