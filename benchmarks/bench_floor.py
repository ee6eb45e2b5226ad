#!/usr/bin/env python3
"""The framework floor of a 1 kHz loop: what the plant, the integrator and Drake's Python callbacks cost
with no thesis arithmetic at all.

    python benchmarks/bench_floor.py [--duration S] [--repeats K]

The table-6.1 hexarotor (``AddMultirotor``, the station's integrator settings: RK3, 1 ms maximum step,
accuracy 1e-8) with ``RotorAllocation`` (Drake's C++), hovering on a constant wrench, is fed by chains of
trivial Python systems, each with the shape of one kind of callback the station's loops make:

* an *update*: a 1 kHz periodic discrete update that evaluates one input and copies 6 numbers into its
  state (published by a ``DeclareStateOutputPort``, Drake's C++);
* a *feedthrough output*: a vector output that evaluates one input and copies 6 numbers, evaluated once
  per tick by the update that reads it (the admittances' and the reference's outputs);
* a *per-stage force list*: an abstract output of ``ExternallyAppliedSpatialForce`` that depends on time,
  evaluated at every integrator stage (the wrench schedules').

Each row gives the CPU time per simulated second and the real-time factor it allows; every chain reads the plant's state
through the station's ``ThesisStateAdapter`` (a Python output, once per tick). The chapter-6 row has the
callback census of ``ch6_hri_fully_actuated`` (4 updates, 3 feedthrough outputs per tick besides the state
adapter's, 1 per-stage force list), so its real-time factor bounds what any Python implementation of
those thesis systems as LeafSystems can reach on this machine. The allocation's systems are added flat, as
the station adds them.

A second table prices the diagram's size on the one-update loop: idle systems that nothing reads (Drake's
``PassThrough`` on the state, a ``ConstantVectorSource``, a nested Diagram holding one ``PassThrough``). Every
integrator stage changes the time and the continuous state, and Drake notifies every context of the
diagram of both, so a system costs time even when it computes nothing. Numbers are printed, not asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.common.value import Value
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

from drake_hri.control.allocation import add_rotor_allocation
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, STATE_SIZE
from drake_hri.station.scenario import apply_simulator_config, default_simulator_config
from _cli import positive_float, positive_int


class _Update(LeafSystem):
    """1 kHz update copying 6 inputs into its state; the state is the output (C++ copy)."""

    def __init__(self, size_in):
        super().__init__()
        self.u = self.DeclareVectorInputPort("u", size_in)
        self._state = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)
        self.y = self.DeclareStateOutputPort("y", self._state)

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_value(self._state)[:] = self.u.Eval(context)[:6]


class _Feedthrough(LeafSystem):
    """Output = the first 6 inputs (direct feedthrough), or the constant ``value`` after reading the input."""

    def __init__(self, size_in, value=None):
        super().__init__()
        self.u = self.DeclareVectorInputPort("u", size_in)
        self._value = value
        self.y = self.DeclareVectorOutputPort("y", 6, self._calc, prerequisites_of_calc={self.u.ticket()})

    def _calc(self, context, output):
        u = self.u.Eval(context)
        output.get_mutable_value()[:] = u[:6] if self._value is None else self._value


class _ForceList(LeafSystem):
    """A time-dependent, empty list of ExternallyAppliedSpatialForce (evaluated at every integrator stage)."""

    def __init__(self):
        super().__init__()
        self._empty = Value[list[ExternallyAppliedSpatialForce]]([])
        self.y = self.DeclareAbstractOutputPort("y", lambda: Value[list[ExternallyAppliedSpatialForce]](),
                                                self._calc, prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        output.SetFrom(self._empty)


def _nested_pass_through(size):
    builder = DiagramBuilder()
    inner = builder.AddSystem(PassThrough(size))
    builder.ExportInput(inner.get_input_port())
    builder.ExportOutput(inner.get_output_port())
    return builder.Build()


_IDLE = {"pass_through": lambda: PassThrough(STATE_SIZE), "constant": lambda: ConstantVectorSource(np.zeros(6)),
         "nested": lambda: _nested_pass_through(STATE_SIZE)}


def cpu_per_simulated_s(updates: int, outputs: int, force_lists: int, duration_s: float, repeats: int,
                        idle: str = None, num_idle: int = 0):
    """Fastest CPU seconds per simulated second of the hovering hexarotor with the given Python chain and
    ``num_idle`` unread systems of kind ``idle`` (:data:`_IDLE`; those with an input read the state)."""
    params = MultirotorParams.thesis_table_6_1()
    hover = np.array([0.0, 0.0, params.mass_kg * params.gravity_mps2, 0.0, 0.0, 0.0])
    best = float("inf")
    for _ in range(repeats):
        builder = DiagramBuilder()
        m = AddMultirotor(builder, params, num_external_force_inputs=force_lists, visual=False)
        alloc = add_rotor_allocation(builder, "allocation", params)
        for _ in range(num_idle):
            system = builder.AddSystem(_IDLE[idle]())
            if system.num_input_ports():
                builder.Connect(m.state_output, system.get_input_port(0))
        if updates == 0 and outputs == 0:
            source = builder.AddSystem(ConstantVectorSource(hover)).get_output_port()
        else:
            # x -> (feedthrough -> update) ... : the first system reads x and emits the hover wrench.
            port, size = m.state_output, STATE_SIZE
            for k in range(max(updates, outputs)):
                if k < outputs:
                    f = builder.AddSystem(_Feedthrough(size, hover if k == 0 else None))
                    builder.Connect(port, f.u)
                    port, size = f.y, 6
                if k < updates:
                    u = builder.AddSystem(_Update(size))
                    builder.Connect(port, u.u)
                    port, size = u.y, 6
            if size != 6:
                raise AssertionError("the chain must end in a wrench")
            source = port
        builder.Connect(source, alloc.wrench_cmd_inputs[0])
        builder.Connect(alloc.rotor_command_output, m.rotor_command_input)
        for k in range(force_lists):
            builder.Connect(builder.AddSystem(_ForceList()).y, m.external_force_inputs[k])
        diagram = builder.Build()
        simulator = Simulator(diagram)
        apply_simulator_config(default_simulator_config(), simulator)
        x0 = np.zeros(STATE_SIZE)
        x0[P_W] = [0.0, 0.0, 1.0]
        m.set_thesis_state(simulator.get_mutable_context(), x0)
        if updates:
            # The updates start from the hover wrench, as the chain's first output gives it.
            for system in diagram.GetSystems():
                if isinstance(system, _Update):
                    system.GetMyMutableContextFromRoot(simulator.get_mutable_context()).SetDiscreteState(hover)
        simulator.Initialize()
        c0 = time.process_time()
        simulator.AdvanceTo(duration_s)
        best = min(best, (time.process_time() - c0) / duration_s)
    return best


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=positive_float, default=5.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=positive_int, default=3, help="runs per row (the fastest is reported)")
    args = parser.parse_args(argv)
    rows = [
        ("plant + C++ allocation, constant wrench (no Python)", 0, 0, 0),
        ("+ 1 update (a controller reading x through a feedthrough output)", 1, 1, 0),
        ("+ 4 updates", 4, 1, 0),
        ("+ 4 updates, 3 feedthrough outputs", 4, 3, 0),
        ("+ 1 per-stage force list, no other Python", 0, 0, 1),
        ("ch6 census: 4 updates, 3 feedthrough outputs, 1 per-stage force list", 4, 3, 1),
    ]
    print("| Python callbacks at 1 kHz | CPU ms per simulated s | real-time factor |")
    print("| --- | ---: | ---: |")
    for label, updates, outputs, lists in rows:
        cost = cpu_per_simulated_s(updates, outputs, lists, args.duration, args.repeats)
        print(f"| {label} | {1e3 * cost:.1f} | {1.0 / cost:.1f} |", flush=True)
    print()
    print("| the one-update loop with idle systems | CPU ms per simulated s | per system [us per simulated ms] |")
    print("| --- | ---: | ---: |")
    base = cpu_per_simulated_s(1, 1, 0, args.duration, args.repeats)
    print(f"| none | {1e3 * base:.1f} | |", flush=True)
    for idle, label in (("pass_through", "PassThrough on the state"), ("constant", "ConstantVectorSource"),
                        ("nested", "nested Diagram of one PassThrough on the state")):
        cost = cpu_per_simulated_s(1, 1, 0, args.duration, args.repeats, idle, 10)
        print(f"| + 10 x {label} | {1e3 * cost:.1f} | {1e2 * (cost - base):.2f} |", flush=True)


if __name__ == "__main__":
    main()
