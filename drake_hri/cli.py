"""The ``drake-hri`` command: list, show and run scenarios, run campaigns, fly one live.

    drake-hri list
    drake-hri run NAME_OR_YAML [--out DIR] [--set YAML] [--no-replay] [--quiet]
    drake-hri sweep CAMPAIGN [--out DIR] [--samples N] [--workers W] [--set YAML] ...
    drake-hri show NAME [--set YAML]
    drake-hri interact [--vehicle quadrotor|hexarotor] [--stiffness S] [--scenario NAME]

run checks everything it was given before it builds anything (the output folder, the YAML, every field
against the scenario schema), simulates, and writes DIR/metrics.json, scenario.yaml, one PNG per figure,
DIR/replay.html (a Meshcat recording) and DIR/report.html. It prints the metrics as JSON on stdout (null for
values the run never reached) and its progress on stderr (--quiet silences it). --set merges YAML text over
the scenario; given several times, the texts are merged in order.

example:
  drake-hri run ch3_push_hover --out out/push --set "{duration_s: 20.0}"

Exit codes: 0 done; 1 the run failed (outputs of what was simulated are written, with the error) or a bug
(a traceback); 2 a mistake in the command line or the scenario, reported as
"drake-hri: error: <yaml path>: <what is wrong>; <what would be valid>" before anything is simulated;
130 interrupted (SIGINT or SIGTERM: the outputs of what was simulated are written, "partial": true).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import traceback

#: Exit codes.
OK, FAILED, USAGE, INTERRUPTED = 0, 1, 2, 130

_REPORT = ("drake-hri: this is a bug in drake-hri, not a mistake in your input. Please report it with the "
           "command line and the traceback above.")


class UserError(ValueError):
    """A mistake in what the user gave; ``main`` prints it on one line and exits 2."""


def _parser(argv) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drake-hri", description="List and run scenarios, run campaigns.",
                                     epilog=__doc__.split("\n\n", 3)[-1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    list_p = sub.add_parser("list", help="list the scenarios", epilog="example:\n  drake-hri list --long",
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    list_p.add_argument("--long", action="store_true", help="each scenario's whole description")
    run_p = sub.add_parser("run", help="run a scenario", formatter_class=argparse.RawDescriptionHelpFormatter,
                           epilog='example:\n  drake-hri run ch2_hover_constant_wind --set "{duration_s: 5.0}"')
    run_p.add_argument("scenario", help="scenario name, file.yaml or file.yaml:name")
    run_p.add_argument("--out", default=None, help="output folder (default: out/<scenario>)")
    run_p.add_argument("--set", dest="overrides", action="append", default=[],
                       help="YAML text merged over the scenario (repeat it: merged in order)")
    run_p.add_argument("--no-replay", action="store_true", help="do not start Meshcat or write replay.html")
    run_p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    for name, (module, _, help_text) in _COMMANDS.items():
        if argv[:1] == [name]:  # their modules import Dask, pandas, a browser driver (seconds): only when used
            getattr(importlib.import_module(module), f"add_{name}_parser")(sub)
        else:
            sub.add_parser(name, help=f"{help_text}; `drake-hri {name} -h` for its options")
    return parser


#: Commands other modules define as ``add_<name>_parser(subparsers)`` and a runner ``(args) -> exit code``.
_COMMANDS = {
    "sweep": ("drake_hri.campaign.command", "run_sweep", "run a campaign (many scenario runs) on Dask"),
    "show": ("drake_hri.report", "run_show", "print a scenario's resolved YAML (every key --set accepts)"),
    "interact": ("drake_hri.interact", "run_interact", "push the vehicle yourself, live in Meshcat"),
}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = _parser(argv).parse_args(argv)
    try:
        if args.command == "list":
            return _list(args.long)
        if args.command in _COMMANDS:
            module, runner, _ = _COMMANDS[args.command]
            return getattr(importlib.import_module(module), runner)(args)
        return _run(args)
    except UserError as e:
        print(f"drake-hri: error: {e}", file=sys.stderr)
        return USAGE
    except KeyboardInterrupt:
        print("drake-hri: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:  # the reader went away (e.g. `drake-hri list | head`): nothing left to say
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return OK
    except Exception:  # noqa: BLE001 - anything else is a bug: say so
        traceback.print_exc()
        print(_REPORT, file=sys.stderr)
        return FAILED


def _list(long: bool = False) -> int:
    """Name, thesis section and the description's first sentence, cut to the terminal (``long``: all of it)."""
    import shutil
    import textwrap
    from drake_hri import scenarios
    try:
        entries = scenarios.catalog()
    except ValueError as e:  # a broken file on $DRAKE_HRI_SCENARIO_PATH
        raise UserError(str(e)) from None
    width = shutil.get_terminal_size((100, 24)).columns
    names = max((len(n) for n in entries), default=10)
    for name, entry in sorted(entries.items()):
        section = entry.thesis or "-"
        head = f"{name:{names}s}  {section:9s} "
        text = " ".join(entry.description.split())
        if long:
            lines = textwrap.wrap(text, width=max(width - len(head) - 1, 30)) or [""]
            print(head + lines[0])
            for line in lines[1:]:
                print(" " * len(head) + line)
            continue
        first = text.split(". ")[0].rstrip(".")
        room = max(width - len(head) - 1, 10)
        print(head + (first if len(first) <= room else first[:room - 3] + "..."))
    return OK


def _checked(args):
    """Everything ``run`` needs, checked before anything is built: (entry, scenario, out)."""
    from drake_hri import scenarios
    from drake_hri.scenarios.loading import ScenarioError
    from drake_hri.scenarios.outputs import prepare_out_dir
    try:
        entry = scenarios.find(args.scenario)
        loaded = scenarios.load(entry, args.overrides)
        _check_wiring(loaded, entry.name)
        out = prepare_out_dir(args.out or f"out/{entry.name}")
    except ScenarioError as e:
        raise UserError(e.cli_message()) from None
    except ValueError as e:
        raise UserError(str(e)) from None
    return entry, loaded, out


def _check_wiring(scenario, name: str) -> None:
    """The analysis' and the wiring's own checks (a diagram built and dropped, before Meshcat draws)."""
    from drake_hri.station import BuildScenario
    try:
        if hasattr(scenario.analysis, "validate"):
            scenario.analysis.validate(scenario)
        BuildScenario(scenario)
    except ValueError as e:
        raise UserError(f"{e} [scenario '{name}']") from None


def _run(args) -> int:
    from drake_hri import scenarios
    entry, loaded, out = _checked(args)
    meshcat = None
    if not args.no_replay:
        import logging
        from drake_hri.viz import StartMeshcat
        # The server only records the replay and is gone when the run ends: do not print its URL.
        logging.getLogger("drake").setLevel(logging.WARNING)
        meshcat = StartMeshcat()
    progress = False if args.quiet else None
    try:
        result = scenarios.run_scenario(loaded, name=entry.name, meshcat=meshcat, progress=progress)
    except scenarios.AnalysisError as e:  # a bug in the analysis: what was simulated is written first
        path = scenarios.write_outputs(e.result, out, meshcat=meshcat)
        print(f"drake-hri: the run's logs are in {path} (logs.npz; no metrics but the real-time factors)",
              file=sys.stderr)
        raise
    path = scenarios.write_outputs(result, out, meshcat=meshcat)
    from drake_hri.scenarios.outputs import json_metrics, run_status
    status = run_status(result)
    print(json.dumps({**json_metrics(result.metrics), **status}, indent=2, sort_keys=True))
    print(f"wrote {path}/metrics.json, {len(result.figures)} figure(s), report.html"
          + ("" if meshcat is None else ", replay.html"), file=sys.stderr)
    print(f"open {path}/report.html" + ("" if meshcat is None else f" and {path}/replay.html") + " in a browser",
          file=sys.stderr)
    if not status:
        return OK
    print(f"drake-hri: {result.name}: {result.error} at t = {result.simulated_s:.3f} s; the outputs hold what "
          "was simulated", file=sys.stderr)
    return INTERRUPTED if result.interrupted else FAILED


if __name__ == "__main__":
    sys.exit(main())
