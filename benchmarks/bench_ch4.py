"""Chapter-4 benchmark: microseconds per ASTC update and the real-time factor of ch4_astc_robustness.

    python benchmarks/bench_ch4.py [--updates N] [--duration S]

The update is timed on the controller alone (its periodic discrete-update callback with fixed inputs on a
state along the sinusoid), so the number is the controller's own cost; the real-time factor is the whole
diagram (plant, propellers, noise, reference, allocation, disturbances, logs) under Drake's Simulator.
"""

import argparse
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri import scenarios
from drake_hri.control.astc import AdaptiveSuperTwistingController, AstcParams
from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.trajectories import ReferenceSource, SinusoidReference
from _cli import check_scenarios, positive_float, positive_int


def controller_update_us(n: int, params: AstcParams):
    model = MultirotorParams.thesis_table_4_1()
    ref = SinusoidReference([1.0, 1.0, 0.0], [1.9, 1.9, 0.0], [0.0, np.pi / 2, 0.0], [0.0, 0.0, 1.0],
                            yaw_amplitude=0.3, yaw_frequency=0.5)
    x = np.zeros(STATE_SIZE)
    x[P_W] = ref.position(1.0)[0] + 0.01
    x[V_W] = ref.position(1.0)[1]
    x[RPY] = [0.1, -0.2, 0.3]
    x[W_B] = [0.2, -0.1, 0.05]
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(AdaptiveSuperTwistingController(model, params))
    source = builder.AddSystem(ReferenceSource(ref))
    builder.Connect(source.GetOutputPort("position_reference"), ctrl.position_reference_input)
    builder.Connect(source.GetOutputPort("attitude_reference"), ctrl.attitude_reference_input)
    for value, port in ((x, ctrl.x_measured_input), (ref.position(1.0)[2], ctrl.pddot_input)):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), port)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    root.SetTime(1.0)
    context = ctrl.GetMyContextFromRoot(root)
    # The periodic event's callback, as the Simulator calls it: its output holds the context's state on entry.
    state = context.get_discrete_state().Clone()
    for _ in range(500):               # warm-up
        state.SetFrom(context.get_discrete_state())
        ctrl._update(context, state)
    samples = np.empty(n)
    for k in range(n):
        state.SetFrom(context.get_discrete_state())
        t0 = time.perf_counter()
        ctrl._update(context, state)
        samples[k] = time.perf_counter() - t0
    return 1e6 * samples


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=positive_int, default=5000)
    parser.add_argument("--duration", type=positive_float, default=30.0)
    args = parser.parse_args()
    check_scenarios(parser, ["ch4_astc_robustness"], args.duration)
    for name, params in (("ASTC", AstcParams()), ("STC", AstcParams.standard_stc())):
        us = controller_update_us(args.updates, params)
        print(f"{name} controller update: median {np.median(us):.1f} us, "
              f"p99 {np.percentile(us, 99):.1f} us over {args.updates} updates")
    result = scenarios.run("ch4_astc_robustness", duration_s=args.duration)
    print(f"ch4_astc_robustness ({args.duration:.0f} s simulated): real-time factor "
          f"{result.metrics['real_time_factor']:.2f}")
    print(f"  rms_position_error_m {result.metrics['rms_position_error_m']:.4f}, "
          f"chattering_index {result.metrics['chattering_index']:.3f}")


if __name__ == "__main__":
    main()
