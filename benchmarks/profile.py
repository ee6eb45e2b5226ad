#!/usr/bin/env python3
"""Where a scenario's wall time goes, per Drake system class.

    python benchmarks/profile.py SCENARIO [--duration S] [--top N] [--no-warm-up]

Runs a catalogue scenario (``drake_hri.scenarios.run``) under cProfile and prints, per LeafSystem class of
drake_hri, its callbacks (periodic updates, output calculations, derivatives): calls, microseconds per
call and share of the whole run, "own" time: what the callback costs less the input-port ``Eval`` calls it
makes (those run the upstream systems, which have their own rows; the last column gives the share with
them). A callback is listed only when no other method of the same class called it (a ``sliding_variables``
called by ``_update`` is inside ``_update``'s time), so the rows add up. Before profiling, one update of
every thesis system loads the compiled kernels (a once-per-process cost, printed; ``--no-warm-up``
profiles it too). cProfile itself slows Python code down (roughly x1.5-2 for this arithmetic-heavy code),
so read the shares, not the absolute times.
"""

from __future__ import annotations

import os
import sys

# This file is named like the standard library's ``profile``, which cProfile imports: keep the script's
# own folder off the import path so that ``import cProfile`` finds the real one.
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import argparse  # noqa: E402
import cProfile  # noqa: E402
import collections  # noqa: E402
import importlib  # noqa: E402
import inspect  # noqa: E402
import pkgutil  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402
import types  # noqa: E402

from pydrake.systems.framework import LeafSystem  # noqa: E402


def _code_objects(code):
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _code_objects(const)


def system_classes():
    """{(file, first line, function name): class name} for every function (and nested lambda) defined in
    a LeafSystem subclass of drake_hri."""
    import drake_hri
    for module in pkgutil.walk_packages(drake_hri.__path__, "drake_hri."):
        if module.name.endswith(("cli", "viz")):
            continue
        importlib.import_module(module.name)
    owner = {}
    pending = list(LeafSystem.__subclasses__())
    while pending:
        cls = pending.pop()
        pending.extend(cls.__subclasses__())
        if not cls.__module__.startswith("drake_hri"):
            continue
        for value in vars(cls).values():
            function = value.fget if isinstance(value, property) else value
            if inspect.isfunction(function):
                for code in _code_objects(function.__code__):
                    owner[(code.co_filename, code.co_firstlineno, code.co_name)] = cls.__name__
    return owner


def warm_up() -> float:
    """Runs one update of every benchmarked system (bench_systems.py beside this file), so that loading
    the compiled kernels from numba's disk cache (once per process) is not charged to the first ticks.
    Returns the time it took [s]."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "bench_systems", os.path.join(os.path.dirname(os.path.abspath(__file__)), "bench_systems.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    t0 = time.perf_counter()
    for _, make in bench.cases():
        system, context = make()
        system.EvalUniquePeriodicDiscreteUpdate(context)
    return time.perf_counter() - t0


def profile(name: str, duration_s: float = None):
    """(pstats.Stats, wall time [s] of the run under the profiler, simulated duration [s] or None)."""
    from drake_hri import scenarios
    overrides = f"duration_s: {duration_s}" if duration_s is not None else ""
    profiler = cProfile.Profile()
    t0 = time.perf_counter()
    profiler.enable()
    scenarios.run(name, overrides_yaml=overrides)
    profiler.disable()
    return pstats.Stats(profiler), time.perf_counter() - t0


def per_system(stats: pstats.Stats, owner: dict):
    """Rows (class, callback, calls, own s, cumulative s) of the top-level callbacks of each system class.

    "own" is the cumulative time less the time spent in the input-port ``Eval`` calls the callback made:
    those compute the upstream systems' outputs, which appear in their own rows."""
    eval_time = collections.Counter()
    for key, (_, _, _, _, callers) in stats.stats.items():
        if key[0] == "~" and key[2].endswith(".Eval>"):
            for caller, (_, _, _, cumulative) in callers.items():
                eval_time[caller] += cumulative

    def top_level(key):
        """The callback of key's class whose time contains key's (key itself when no method of its class
        called it)."""
        seen = {key}
        while True:
            callers = stats.stats[key][4]
            inner = [c for c in callers if owner.get(c) == owner[key] and c not in seen]
            if not inner:
                return key
            key = max(inner, key=lambda c: callers[c][3])  # the caller that spent most time in it
            seen.add(key)

    inputs = collections.Counter()
    for key in stats.stats:
        if key in owner:
            inputs[top_level(key)] += eval_time[key]
    rows = []
    for key, (_, calls, _, cumulative, callers) in stats.stats.items():
        if key in owner and top_level(key) == key:
            rows.append((owner[key], f"{key[2]} (line {key[1]})", calls, cumulative - inputs[key], cumulative))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--duration", type=float, default=None, help="override duration_s [s]")
    parser.add_argument("--top", type=int, default=12, help="classes to print")
    parser.add_argument("--no-warm-up", action="store_true",
                        help="profile the compiled kernels' first load from disk too")
    args = parser.parse_args(argv)
    owner = system_classes()
    if not args.no_warm_up:
        print(f"warm-up (first load of the compiled kernels): {warm_up():.2f} s")
    stats, wall = profile(args.scenario, args.duration)
    rows = per_system(stats, owner)
    by_class = collections.defaultdict(list)
    for row in rows:
        by_class[row[0]].append(row)
    total = stats.total_tt
    print(f"{args.scenario} (duration_s {args.duration or 'as configured'}): {wall:.1f} s wall under cProfile, "
          f"{total:.1f} s profiled")
    print(f"{'system class / callback':52s} {'calls':>8s} {'us/call':>8s} {'share':>6s} {'with inputs':>11s}")
    ranked = sorted(by_class.items(), key=lambda item: -sum(r[3] for r in item[1]))
    for cls, items in ranked[:args.top]:
        print(f"{cls:52s} {'':8s} {'':8s} {100 * sum(r[3] for r in items) / total:5.1f}%")
        for _, callback, calls, own, cumulative in sorted(items, key=lambda r: -r[3]):
            if own / total < 0.002:
                continue
            print(f"  {callback:50s} {calls:8d} {1e6 * own / calls:8.1f} {100 * own / total:5.1f}% "
                  f"{100 * cumulative / total:10.1f}%")
    covered = sum(r[3] for r in rows)
    print(f"{'all drake_hri systems (own time)':52s} {'':8s} {'':8s} {100 * covered / total:5.1f}%")


if __name__ == "__main__":
    main()
