#!/usr/bin/env python3
"""Where a scenario's time goes, per Drake system class and callback.

    python benchmarks/profile.py SCENARIO [--duration S] [--top N] [--clock cpu|wall] [--inputs] [--cprofile N]

Simulates a catalogue scenario (``drake_hri.station.Simulate``, no analysis) with every Python callback of
every LeafSystem timed: periodic and initialization updates, output-port and cache-entry calculations, time
derivatives. Each callback's time is *exclusive*: a callback that evaluates an input port runs the upstream
systems' callbacks inside it, and their time is charged to them, not to it. Times are this thread's CPU time
(robust to other jobs on a shared machine; ``--clock wall`` for elapsed time). The table prints, per
system class and callback, the calls, the microseconds per call and the share of the run; what no Python
callback accounts for is Drake's C++ (plant dynamics, integrator, framework), with the calls from C++ into
the callbacks.

Before the timers are installed, the same simulation runs twice untimed. The faster one's time less the timed
callbacks' gives the **ceiling**: the real-time factor the scenario would reach if every Python callback took
no time at all, with the diagram, the integrator's steps and Drake's framework as they are. The timers'
own share of each record (:func:`timer_floor`, what a call that does nothing records) is taken off first;
the rest of their cost is still counted as the callbacks', so the ceiling stays an upper bound.

``--inputs`` also times every ``InputPort.Eval`` a callback makes and prints, per callback, the microseconds of
its time spent in them: the C++ they pull (upstream outputs, the plant's caches) and pybind's conversion of the
value, less any Python callback they run (that one's own record). The extra timer makes every record larger,
so the ceiling is printed only without it.

``--cprofile N`` also runs the scenario under cProfile and prints, after the per-system table, the N
functions of largest internal time (cProfile slows Python code by about x1.5-2, so the table's shares are
then those of a slower run). Before both runs, one update of every thesis system (``bench_systems.py``)
and one evaluation of every benchmarked output load the compiled kernels from numba's disk cache, a
once-per-process cost that is printed.
"""

from __future__ import annotations

import os
import sys

# This file is named like the standard library's ``profile``, which cProfile imports: keep the script's
# own folder off the import path until ``import cProfile`` has found the real one.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != _HERE]

import argparse  # noqa: E402
import collections  # noqa: E402
import cProfile  # noqa: E402
import functools  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402

from pydrake.systems.framework import LeafSystem, ValueProducer  # noqa: E402

sys.path.append(_HERE)  # after the standard library: this folder's _cli and bench_systems
from _cli import check_scenarios, positive_float, positive_int  # noqa: E402

#: (class, callback) -> [calls, exclusive seconds, of those the seconds in its input Evals (``--inputs``)]
RECORDS = collections.defaultdict(lambda: [0, 0.0, 0.0])
_STACK = []  # time spent in nested callbacks, one entry per callback running
_KEYS = []  # the RECORDS key of each callback running
#: The clock of every measurement: this thread's CPU time (robust to other jobs on a shared machine), or
#: elapsed time with ``--clock wall``.
CLOCK = [time.thread_time]


def _timed(cls: str, label: str, function):
    key = (cls, label)

    @functools.wraps(function)
    def timed(*args):
        _STACK.append(0.0)
        _KEYS.append(key)
        t0 = CLOCK[0]()
        try:
            return function(*args)
        finally:
            elapsed = CLOCK[0]() - t0
            inner = _STACK.pop()
            _KEYS.pop()
            record = RECORDS[key]
            record[0] += 1
            record[1] += elapsed - inner
            if _STACK:
                _STACK[-1] += elapsed

    return timed


def time_input_evals():
    """Wraps ``InputPort.Eval``: what an Eval inside a callback takes, less the callbacks it runs (timed as
    theirs), is added to the caller's third field: the C++ it pulls (upstream outputs, the plant's caches)
    and pybind's conversion of the value, still counted in the caller's exclusive time."""
    from pydrake.systems.framework import InputPort
    original = InputPort.Eval

    def timed_eval(port, context):
        if not _KEYS:
            return original(port, context)
        _STACK.append(0.0)
        t0 = CLOCK[0]()
        try:
            return original(port, context)
        finally:
            elapsed = CLOCK[0]() - t0
            inner = _STACK.pop()
            RECORDS[_KEYS[-1]][2] += elapsed - inner
            _STACK[-1] += inner  # the nested callbacks are theirs; the Eval's own time stays the caller's

    InputPort.Eval = timed_eval


def timer_floor(samples: int = 20000) -> float:
    """The time [s] a timed callback records for a call that does nothing: the timer's own share of each
    record (two clock reads and the wrapped call), subtracted per call for the ceiling."""
    key = ("(timer floor)", "no-op")
    noop = _timed(*key, lambda: None)
    for _ in range(samples):
        noop()
    calls, seconds, _ = RECORDS.pop(key)
    return seconds / calls


def instrument():
    """Wraps the callback handed to every LeafSystem.Declare* that takes one, and every subclass's
    DoCalcTimeDerivatives, in an exclusive timer."""

    def wrap_declare(method, callback_index, kind):
        original = getattr(LeafSystem, method)

        def declare(self, *args, **kwargs):
            args = list(args)
            label = f"{args[0]} ({kind})" if isinstance(args[0], str) else kind
            if len(args) > callback_index and callable(args[callback_index]):
                args[callback_index] = _timed(type(self).__name__, label, args[callback_index])
            for key in ("calc", "update"):
                if callable(kwargs.get(key)):
                    kwargs[key] = _timed(type(self).__name__, label, kwargs[key])
            return original(self, *args, **kwargs)

        setattr(LeafSystem, method, declare)

    for method, index, kind in (("DeclareVectorOutputPort", 2, "output"), ("DeclareAbstractOutputPort", 2, "output"),
                                ("DeclarePeriodicDiscreteUpdateEvent", 2, "periodic update"),
                                ("DeclarePeriodicUnrestrictedUpdateEvent", 2, "periodic update"),
                                ("DeclarePeriodicPublishEvent", 2, "periodic publish"),
                                ("DeclareInitializationDiscreteUpdateEvent", 0, "initialization"),
                                ("DeclareInitializationUnrestrictedUpdateEvent", 0, "initialization"),
                                ("DeclarePerStepDiscreteUpdateEvent", 0, "per-step update")):
        wrap_declare(method, index, kind)

    # Cache entries: ValueProducer keeps its calc in C++, so time it where it is built.
    def timed_producer(*args, **kwargs):
        calc = kwargs.get("calc")
        owner = getattr(calc, "__self__", None)
        if owner is not None:
            kwargs["calc"] = _timed(type(owner).__name__, f"{calc.__name__} (cache)", calc)
        return ValueProducer(*args, **kwargs)

    for name, module in list(sys.modules.items()):
        if name.startswith("drake_hri") and getattr(module, "ValueProducer", None) is ValueProducer:
            module.ValueProducer = timed_producer

    import drake_hri  # noqa: F401  (the subclasses exist once their modules are imported)
    pending = list(LeafSystem.__subclasses__())
    while pending:
        cls = pending.pop()
        pending.extend(cls.__subclasses__())
        if "DoCalcTimeDerivatives" in vars(cls):
            setattr(cls, "DoCalcTimeDerivatives",
                    _timed(cls.__name__, "time derivatives", vars(cls)["DoCalcTimeDerivatives"]))


def warm_up() -> float:
    """Runs one update of every benchmarked system and one evaluation of every benchmarked output
    (bench_systems.py beside this file), so that loading the compiled kernels from numba's disk cache
    (once per process) is not charged to the first ticks. Returns the time it took [s]."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "bench_systems", os.path.join(_HERE, "bench_systems.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    t0 = time.perf_counter()
    for _, make in bench.cases():
        system, context = make()
        system.EvalUniquePeriodicDiscreteUpdate(context)
    for _, make in bench.output_cases():
        port, context, _ = make()
        port.Eval(context)
    RECORDS.clear()
    return time.perf_counter() - t0


def simulate(name: str, duration, profiler=None):
    """``Simulate`` of catalogue scenario ``name`` (``duration`` [s] or as configured), built first, with the
    callback records cleared just before it (and ``profiler`` enabled around it); its SimulationResult."""
    from drake_hri import scenarios
    from drake_hri.station import BuildScenario, Simulate
    overrides = {} if duration is None else {"duration_s": duration}
    scenario = scenarios.load_checked(name, **overrides)
    diagram, handles = BuildScenario(scenario)
    RECORDS.clear()
    if profiler:
        profiler.enable()
    try:
        return Simulate(scenario, diagram, handles, progress=False)
    finally:
        if profiler:
            profiler.disable()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--duration", type=positive_float, default=None, help="override duration_s [s]")
    parser.add_argument("--top", type=positive_int, default=14, help="system classes to print")
    parser.add_argument("--cprofile", type=int, default=0, metavar="N",
                        help="run under cProfile and print its N functions of largest internal time")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="cpu: this thread's CPU time (default); wall: elapsed time")
    parser.add_argument("--inputs", action="store_true",
                        help="also time each callback's input Evals (the C++ they pull), a column of its own")
    args = parser.parse_args(argv)
    if args.cprofile < 0:
        parser.error(f"--cprofile {args.cprofile}: need an integer >= 0 (0: no cProfile)")
    check_scenarios(parser, [args.scenario], args.duration)
    CLOCK[0] = time.thread_time if args.clock == "cpu" else time.perf_counter
    # Import the systems' modules before wrapping: only the Declare* calls of systems built later count.
    import importlib
    import pkgutil
    import drake_hri
    for module in pkgutil.walk_packages(drake_hri.__path__, "drake_hri."):
        if not module.name.endswith(("cli", "viz")):
            importlib.import_module(module.name)
    print(f"warm-up (first load of the compiled kernels): {warm_up():.2f} s")
    # The faster of two untimed runs: the first also loads any kernel the warm-up did not.
    untimed = min((simulate(args.scenario, args.duration) for _ in range(2)),
                  key=lambda r: r.cpu_time_s if args.clock == "cpu" else r.wall_time_s)
    instrument()
    if args.inputs:
        time_input_evals()
    profiler = cProfile.Profile() if args.cprofile else None
    result = simulate(args.scenario, args.duration, profiler)
    total = result.cpu_time_s if args.clock == "cpu" else result.wall_time_s

    by_class = collections.defaultdict(list)
    for (cls, label), (calls, seconds, inputs) in RECORDS.items():
        by_class[cls].append((label, calls, seconds, inputs))
    print(f"{args.scenario} (duration_s {args.duration or 'as configured'}): Simulate {total:.2f} s "
          + ("CPU" if args.clock == "cpu" else "wall") + (" under cProfile" if profiler else "")
          + (", input Evals timed (the inputs column: us per call in them, part of us/call)" if args.inputs else ""))
    inputs_header = f" {'inputs':>8s}" if args.inputs else ""
    print(f"{'system class / callback':58s} {'calls':>8s} {'us/call':>8s}{inputs_header} {'share':>6s}")
    ranked = sorted(by_class.items(), key=lambda item: -sum(r[2] for r in item[1]))
    for cls, items in ranked[:args.top]:
        print(f"{cls:58s} {'':8s} {'':8s}{' ' * len(inputs_header)} {100 * sum(r[2] for r in items) / total:5.1f}%")
        for label, calls, seconds, inputs in sorted(items, key=lambda r: -r[2]):
            if seconds / total >= 0.002:
                column = f" {1e6 * inputs / calls:8.1f}" if args.inputs else ""
                print(f"  {label:56s} {calls:8d} {1e6 * seconds / calls:8.1f}{column} {100 * seconds / total:5.1f}%")
    covered = sum(seconds for _, seconds, _ in RECORDS.values())
    pad = " " * len(inputs_header)
    print(f"{'all Python system callbacks':58s} {'':8s} {'':8s}{pad} {100 * covered / total:5.1f}%")
    print(f"{'the rest (Drake C++: plant, integrator, framework)':58s} {'':8s} {'':8s}{pad} "
          f"{100 * (1 - covered / total):5.1f}%")
    spent = untimed.cpu_time_s if args.clock == "cpu" else untimed.wall_time_s
    callbacks = covered - timer_floor() * sum(calls for calls, _, _ in RECORDS.values())
    if args.inputs:  # the Evals' timers are in the callbacks' records: the ceiling would be overstated
        print(f"untimed run: {spent:.2f} s, {untimed.simulated_s / spent:.1f}x real time (the ceiling: without --inputs)")
    else:
        print(f"untimed run: {spent:.2f} s, {untimed.simulated_s / spent:.1f}x real time; with no time in any "
              f"Python callback: at most {untimed.simulated_s / max(spent - callbacks, 1e-9):.1f}x (the ceiling)")
    print(f"integrator: {untimed.steps} steps, {untimed.derivative_evaluations} derivative evaluations "
          f"({untimed.steps / max(untimed.simulated_s, 1e-9):.0f} steps per simulated s; "
          "benchmarks/bench_plant_floor.py prices an evaluation)")
    if profiler:
        print()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(args.cprofile)


if __name__ == "__main__":
    main()
