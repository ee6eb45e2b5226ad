#!/usr/bin/env python3
"""Microseconds per discrete update of each thesis system, and per output of the systems the plant's
integrator evaluates, on a context with fixed inputs.

    python benchmarks/bench_systems.py [--calls N] [--repeats K] [--clock cpu|wall] [--python] [SYSTEM ...]

Each system gets a default context whose input ports are FixValue'd to a plausible flight sample (near
hover, small attitude, rate and tracking errors, a 2 N external force), then
``system.EvalUniquePeriodicDiscreteUpdate(context)`` (the periodic update the Simulator runs, computed
into the context's cache) runs ``--calls`` times per repeat, each after ``context.SetTime`` moved the time
on so that the cached result is stale. The printed number is the median over ``--repeats`` repeats of the
mean time per call, timed by this thread's CPU time (robust to other jobs on a shared machine;
``--clock wall`` for elapsed time). ``--python`` runs the compiled kernels as plain Python (the same scalar
code, interpreted). ``framework`` is a
LeafSystem whose update copies one input into its state: Drake's own cost of one update, included in
every other row. Fixed inputs are cached, so this measures the update itself, not the systems upstream.

The second table times one output-port ``Eval`` of the systems evaluated inside the continuous plant's
derivatives or once per command (the state adapter, the allocation, the disturbance sources), each after
the time moved on and, for an output of an input only, the fixed input was marked changed, so that the
cached value is stale (the attitude is held: the H- and B-frame schedule rows time the reuse of the last
force list, as at the integrator stages between two attitude samples). ``framework_output`` is a LeafSystem
output copying its input: Drake's cost of one Python output, included in every other row.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.astc import AdaptiveSuperTwistingController, FullyActuatedAstcController
from drake_hri.control.feedback_linearization import FeedbackLinearizationController
from drake_hri.control.geometric import GeometricController
from drake_hri.control.near_hover import NearHoverController
from drake_hri.observers import MomentumObserver, MomentumObserverParams
from drake_hri.disturbances import ExternalWrenchSchedule, HumanContact, RingPush, WindGust, WindGustConfig, WrenchStep
from drake_hri.params import MultirotorParams
from drake_hri.plant import ThesisStateAdapter, plant_state_from_thesis_state
from drake_hri.sensors import ContactSensorLayout
from drake_hri.splitter import WrenchSplitter, WrenchSplitterParams
from _cli import positive_int

#: A flight sample: [p, rpy, pdot, w_B].
X = np.array([0.1, -0.05, 1.02, 0.03, -0.02, 0.3, 0.2, -0.1, 0.05, 0.1, -0.2, 0.05])


def _reference(rpy=(0.0, 0.0, 0.25)):
    """(position_reference (15), attitude_reference (15)) with nonzero derivatives."""
    position = np.array([0.0, 0.0, 1.0, 0.3, 0.0, 0.0, 0.0, 0.2, 0.0, -0.1, 0.0, 0.0, 0.0, -0.05, 0.0])
    attitude = np.zeros(15)
    attitude[0:3] = rpy
    attitude[3:6] = (0.0, 0.0, 0.1)
    attitude[9:12] = (0.0, 0.0, 0.1)
    return position, attitude


class _Copy(LeafSystem):
    """The framework's cost: one periodic update copying a 12-vector input into the state."""

    def __init__(self):
        super().__init__()
        self.u = self.DeclareVectorInputPort("u", 12)
        self._state = self.DeclareDiscreteState(12)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._state).SetFromVector(self.u.Eval(context))


class _CopyOutput(LeafSystem):
    """The framework's cost of one Python output: a 12-vector output copying the input."""

    def __init__(self):
        super().__init__()
        self.u = self.DeclareVectorInputPort("u", 12)
        self.y = self.DeclareVectorOutputPort("y", 12, lambda context, out: out.SetFromVector(self.u.Eval(context)))


def _fixed(system, values: dict, warm: bool = False):
    """(system, context) with every input FixValue'd; ``warm`` advances the state by three updates (the
    geometric controller's and the observer's memories fill)."""
    context = system.CreateDefaultContext()
    for name, value in values.items():
        system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    if warm:
        for k in range(3):
            context.SetTime(k * 1e-3)
            context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return system, context


def cases():
    """(name, factory of (system, context)) of every benchmarked system."""
    quad = MultirotorParams.thesis_table_3_1()
    hexa = MultirotorParams.thesis_table_6_1()
    position, attitude = _reference()
    wrench = np.array([2.0, -1.0, 0.3, 0.01, -0.02, 0.005])
    rows = [
        ("framework", lambda: _fixed(_Copy(), {"u": X})),
        ("geometric", lambda: _fixed(GeometricController(quad), {
            "position_reference": position, "attitude_reference": attitude, "x_measured": X,
            "wrench_dis_B": wrench}, warm=True)),
        ("feedback_linearization", lambda: _fixed(FeedbackLinearizationController(hexa), {
            "x": X, "position_reference": position, "attitude_reference": attitude})),
        ("near_hover", lambda: _fixed(NearHoverController(MultirotorParams.thesis_table_2_1()), {
            "x_measured": X, "position_reference": position, "attitude_reference": attitude,
            "wrench_ext_H": wrench})),
        ("astc", lambda: _fixed(AdaptiveSuperTwistingController(MultirotorParams.thesis_table_4_1()), {
            "x_measured": X, "pddot_measured_W": [0.1, -0.2, 0.05], "position_reference": position,
            "attitude_reference": attitude})),
        ("astc_fully_actuated", lambda: _fixed(FullyActuatedAstcController(hexa), {
            "x_measured": X, "position_reference": position, "attitude_reference": attitude})),
        ("observer", lambda: _fixed(MomentumObserver(quad, MomentumObserverParams(period_s=1e-3)), {
            "x_measured": X, "produced_wrench_B": [0.0, 0.0, quad.weight_N, 0.01, 0.0, 0.0]}, warm=True)),
    ]
    layout = ContactSensorLayout.ring(num_sensors=8)
    for direction, tag in (("body_normal", ""), ("horizontal", "_horizontal")):
        for active in (0, 1, 2, 8):
            buttons = np.zeros(8)
            buttons[:active] = 1.0
            rows.append((f"splitter{tag}_{active}_active", lambda buttons=buttons, direction=direction: _fixed(
                WrenchSplitter(layout, WrenchSplitterParams(force_direction=direction)),
                {"wrench_ext_B": wrench, "buttons": buttons, "x_measured": X}, warm=True)))
    return rows


def _output(system, port, values: dict):
    """(port, context, fixed input values) with every input of ``system`` FixValue'd."""
    context = system.CreateDefaultContext()
    fixed = [system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
             for name, value in values.items()]
    return port, context, fixed


def output_cases():
    """(name, factory of (port, context, fixed input values)) of every benchmarked output; the time is
    inside every window of the disturbance sources."""
    hexa = MultirotorParams.thesis_table_5_2()
    wrench = np.array([1.0, -0.5, hexa.weight_N, 0.02, -0.01, 0.005])
    body = BodyIndex(1)

    def schedule(frame, point=(0.0, 0.0, 0.0)):
        return ExternalWrenchSchedule(body, [WrenchStep(0.0, math.inf, force_N=[2.0, -1.0, 0.5],
                                                        torque_Nm=[0.01, 0.0, 0.02], frame=frame,
                                                        point_B_m=list(point))])

    rows = [("framework_output", lambda: (lambda s: _output(s, s.y, {"u": X}))(_CopyOutput())),
            ("state_adapter", lambda: (lambda s: _output(s, s.x_output, {
                "plant_state": plant_state_from_thesis_state(X)}))(ThesisStateAdapter()))]
    for port in ("rotor_command", "produced_wrench_B", "saturation"):
        rows.append((f"allocation_{port}", lambda port=port: (lambda s: _output(
            s, s.GetOutputPort(port), {"wrench_cmd": wrench}))(RotorAllocation(hexa))))
    for frame, point in (("W", (0.0, 0.0, 0.0)), ("H", (0.0, -0.3, 0.0)), ("B", (0.1, 0.2, 0.0))):
        for port in ("spatial_forces", "wrench_true"):
            rows.append((f"schedule_{frame}_{port}", lambda frame=frame, point=point, port=port: (
                lambda s: _output(s, s.GetOutputPort(port), {"x": X}))(schedule(frame, point))))
    rows += [
        ("gust_H_spatial_forces", lambda: (lambda s: _output(s, s.spatial_forces_output, {"x": X}))(
            WindGust(body, WindGustConfig()))),
        ("ring_push_H_spatial_forces", lambda: (lambda s: _output(s, s.spatial_forces_output, {"x": X}))(
            HumanContact(body, ring_radius_m=0.34, pushes=[RingPush(0.0, 1e9, angle_deg=30.0, ramp_s=1.0)]))),
    ]
    return rows


def uncompile():
    """Replaces every numba kernel in drake_hri's modules by its Python original (same arithmetic, run by
    the interpreter): the plain-Python cost of the same per-tick code."""
    import sys
    from numba.core.registry import CPUDispatcher
    for name, module in list(sys.modules.items()):
        if name.startswith("drake_hri"):
            for attribute, value in list(vars(module).items()):
                if isinstance(value, CPUDispatcher):
                    setattr(module, attribute, value.py_func)


CLOCKS = {"cpu": time.thread_time, "wall": time.perf_counter}


def _timed(call, context, calls: int, repeats: int, clock) -> float:
    """Median over ``repeats`` of the mean microseconds per ``call(context)`` over ``calls`` calls, each at a
    new time (which invalidates what Drake cached for the previous one)."""
    t = context.get_time()
    samples = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(calls):
            t += 1e-3
            context.SetTime(t)
            call(context)
        samples.append((clock() - t0) / calls * 1e6)
    return float(np.median(samples))


def measure(system, context, calls: int, repeats: int, clock=time.thread_time) -> float:
    """Microseconds per periodic discrete update (:func:`_timed`)."""
    return _timed(system.EvalUniquePeriodicDiscreteUpdate, context, calls, repeats, clock)


def measure_output(port, context, fixed, calls: int, repeats: int, clock=time.thread_time) -> float:
    """Microseconds per output ``Eval`` (:func:`_timed`); ``fixed`` are the input values, marked changed before
    every call so that outputs of the inputs only go stale too."""
    def call(context):
        for value in fixed:
            value.GetMutableData()
        port.Eval(context)
    return _timed(call, context, calls, repeats, clock)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("systems", nargs="*", help="names to run (default: all)")
    parser.add_argument("--calls", type=positive_int, default=500)
    parser.add_argument("--repeats", type=positive_int, default=15)
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="cpu",
                        help="cpu: this thread's CPU time (default: robust on a shared machine); wall: elapsed")
    parser.add_argument("--python", action="store_true",
                        help="run every compiled kernel as the plain Python it is written in (numba's py_func)")
    args = parser.parse_args(argv)
    if args.python:
        uncompile()
    print(f"{'system':28s} {'us/update':>10s}")
    for name, make in cases():
        if args.systems and name not in args.systems:
            continue
        system, context = make()
        us = measure(system, context, args.calls, args.repeats, CLOCKS[args.clock])
        print(f"{name:28s} {us:10.1f}" if math.isfinite(us) else f"{name:28s} failed", flush=True)
    print(f"\n{'output':28s} {'us/Eval':>10s}")
    for name, make in output_cases():
        if args.systems and name not in args.systems:
            continue
        us = measure_output(*make(), args.calls, args.repeats, CLOCKS[args.clock])
        print(f"{name:28s} {us:10.1f}", flush=True)


if __name__ == "__main__":
    main()
