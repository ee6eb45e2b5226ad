"""Foundation performance: real-time factor of the `hover` scenario, plant alone and with a Python
controller at 1 kHz, and the per-evaluation cost of RotorAllocation.

    python benchmarks/bench_foundation.py

Numbers are printed, not asserted (timing is not a test).
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_hri import scenarios
from drake_hri.control.allocation import RotorAllocation
from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, STATE_SIZE, V_W
from drake_hri.station.scenario import apply_simulator_config, default_simulator_config


class _PdHover(LeafSystem):
    """A 1 kHz Python PD hover (position only, attitude held by the wrench) to price a Python loop."""

    def __init__(self, params, period_s=1e-3):
        super().__init__()
        self._m = params.mass_kg
        self._g = params.gravity_mps2
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self._wrench = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        self.wrench_output = self.DeclareStateOutputPort("wrench_cmd", self._wrench)

    def _update(self, context, discrete_state):
        x = self.x_input.Eval(context)
        f_W = self._m * (self._g * np.array([0.0, 0.0, 1.0]) - 4.0 * (x[P_W] - [0, 0, 1]) - 3.0 * x[V_W])
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(np.concatenate([f_W, np.zeros(3)]))


def hover_rtf(repeats=3):
    rtf = [scenarios.run("hover", progress=False).metrics["real_time_factor"] for _ in range(repeats)]
    return float(np.median(rtf))


def python_controller_rtf(duration_s=10.0):
    params = MultirotorParams.thesis_table_5_2()
    builder = DiagramBuilder()
    m = AddMultirotor(builder, params, num_external_force_inputs=0, visual=False)
    ctrl = builder.AddSystem(_PdHover(params))
    alloc = builder.AddSystem(RotorAllocation(params))
    builder.Connect(m.state_output, ctrl.x_input)
    builder.Connect(ctrl.wrench_output, alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, m.rotor_command_input)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    apply_simulator_config(default_simulator_config(), simulator)   # the station's integrator settings
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = [0.1, 0, 0.9]
    m.set_thesis_state(simulator.get_mutable_context(), x0)
    simulator.Initialize()
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration_s)
    return duration_s / (time.perf_counter() - t0)


def allocation_cost_us(samples=20000):
    params = MultirotorParams.thesis_table_5_2()
    alloc = RotorAllocation(params)
    context = alloc.CreateDefaultContext()
    rng = np.random.default_rng(0)
    wrenches = allocation_matrix(params) @ rng.uniform(0, 1, (6, samples)) * params.u_max[:, None]
    times = np.empty(samples)
    for k in range(samples):
        t0 = time.perf_counter()
        alloc.wrench_cmd_input.FixValue(context, wrenches[:, k])
        alloc.rotor_command_output.Eval(context)
        times[k] = time.perf_counter() - t0
    return 1e6 * np.median(times), 1e6 * np.percentile(times, 99)


def main():
    print(f"hover scenario (2 plants, open loop, 10 s):     real-time factor {hover_rtf():.1f}")
    print(f"hexarotor + Python PD at 1 kHz + allocation:     real-time factor {python_controller_rtf():.1f}")
    med, p99 = allocation_cost_us()
    print(f"RotorAllocation FixValue + rotor_command Eval: median {med:.1f} us, p99 {p99:.1f} us")


if __name__ == "__main__":
    main()
