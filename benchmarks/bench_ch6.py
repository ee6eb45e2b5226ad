"""Chapter-6 benchmark: microseconds per fully actuated ASTC update and per orientation-admittance output,
and the real-time factors of the two chapter-6 scenarios.

    python benchmarks/bench_ch6.py [--updates N] [--duration S]

The updates are timed on the systems alone (the ASTC's periodic discrete-update callback with fixed inputs,
the admittance's output calculation), so the numbers are their own cost; the real-time factors are the whole
diagrams (plant, propellers, measurement, observer, admittances, controller, allocation, schedule, logs)
under Drake's Simulator.
"""

import argparse
import time

import numpy as np

from drake_hri import scenarios
from drake_hri.admittance import OrientationAdmittance
from drake_hri.control.astc import FullyActuatedAstcController
from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.trajectories import WaypointReference
from _cli import check_scenarios, positive_float, positive_int

SCENARIOS = ("ch6_hri_fully_actuated", "ch6_fully_vs_underactuated")


def _reference():
    return WaypointReference([[0, 0, 1], [4, 3, 1]], rpys=[[0, 0, 0], [0.1, 0.2, 0.3]], v_max=2.0,
                             a_max=1.0, rpy_rate_max=0.3, rpy_accel_max=0.3, start_time=2.0)


def _time(n, f, before=lambda: None):
    """``n`` timings [us] of ``f()``, each after an untimed ``before()``."""
    for _ in range(200):   # warm-up
        before()
        f()
    samples = np.empty(n)
    for k in range(n):
        before()
        t0 = time.perf_counter()
        f()
        samples[k] = time.perf_counter() - t0
    return 1e6 * samples


def astc_update_us(n: int) -> np.ndarray:
    ref = _reference()
    ctrl = FullyActuatedAstcController(MultirotorParams.thesis_table_6_1())
    context = ctrl.CreateDefaultContext()
    context.SetTime(4.0)
    x = np.zeros(STATE_SIZE)
    x[P_W] = ref.position(4.0)[0] + 0.01
    x[V_W] = ref.position(4.0)[1]
    x[RPY] = ref.attitude(4.0)[0] + 0.01
    x[W_B] = [0.02, -0.01, 0.03]
    ctrl.x_measured_input.FixValue(context, x)
    ctrl.position_reference_input.FixValue(context, ref.position(4.0).reshape(-1))
    ctrl.attitude_reference_input.FixValue(context, ref.attitude(4.0).reshape(-1))
    state = context.get_discrete_state().Clone()
    # The periodic event's callback, as the Simulator calls it: its output holds the context's state on entry.
    return _time(n, lambda: ctrl._update(context, state), lambda: state.SetFrom(context.get_discrete_state()))


def admittance_output_us(n: int) -> np.ndarray:
    ref = _reference()
    adm = OrientationAdmittance()
    context = adm.CreateDefaultContext()
    adm.attitude_reference_input.FixValue(context, ref.attitude(4.0).reshape(-1))
    adm.tau_a_input.FixValue(context, [0.1, 0.15, 0.2])
    out = adm.admittance_attitude_reference_output.Allocate()
    return _time(n, lambda: adm._calc_reference(context, out.get_mutable_value()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=positive_int, default=5000)
    parser.add_argument("--duration", type=positive_float, default=None,
                        help="simulated time of each scenario [s] (default: as in ch6.yaml)")
    args = parser.parse_args()
    check_scenarios(parser, SCENARIOS, args.duration)
    for name, us in (("fully actuated ASTC update", astc_update_us(args.updates)),
                     ("orientation admittance output", admittance_output_us(args.updates))):
        print(f"{name}: median {np.median(us):.1f} us, p99 {np.percentile(us, 99):.1f} us over "
              f"{args.updates} calls")
    for scenario in SCENARIOS:
        overrides = {} if args.duration is None else {"duration_s": args.duration}
        result = scenarios.run(scenario, **overrides)
        print(f"{scenario}: real-time factor {result.metrics['real_time_factor']:.2f}")


if __name__ == "__main__":
    main()
