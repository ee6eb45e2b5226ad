"""Chapter 3 performance: WrenchSplitter update time per active-sensor count, and ch3_hil's real-time factor.

    python benchmarks/bench_ch3.py [--updates 2000] [--skip-hil]

The thesis solved the split at 125 Hz (8 ms per estimator step); the goal is well under 1 % of it (80 us).
Each timed update is the system's whole discrete update (inputs, split, rotations into H and W), with a new
residual every call so that nothing is cached.
"""

import argparse
import time

import numpy as np

from drake_hri.sensors import ContactSensorLayout
from drake_hri.splitter import WrenchSplitter
from _cli import positive_int


def time_updates(num_active: int, updates: int, seed: int = 0) -> np.ndarray:
    splitter = WrenchSplitter(ContactSensorLayout.ring())
    context = splitter.CreateDefaultContext()
    buttons = np.zeros(8)
    buttons[:num_active] = 1.0
    splitter.buttons_input.FixValue(context, buttons)
    splitter.x_measured_input.FixValue(context, np.zeros(12))
    rng = np.random.default_rng(seed)
    residuals = rng.normal(size=(updates, 6)) * [2, 2, 2, 0.1, 0.1, 0.1]
    times = np.empty(updates)
    for k, r in enumerate(residuals):
        splitter.wrench_ext_input.FixValue(context, r)
        t0 = time.perf_counter()
        splitter.EvalUniquePeriodicDiscreteUpdate(context)
        times[k] = time.perf_counter() - t0
    return times * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=positive_int, default=2000)
    parser.add_argument("--skip-hil", action="store_true")
    args = parser.parse_args()
    solver = WrenchSplitter(ContactSensorLayout.ring()).splitter_params.solver
    print(f"WrenchSplitter discrete update [us] (solver {solver}, 8-button ring)")
    print(f"{'active':>7} {'median':>9} {'p99':>9} {'% of 8 ms (median)':>20}")
    for n in (0, 1, 2, 8):
        t = time_updates(n, args.updates)[50:]  # drop the warm-up
        print(f"{n:>7} {np.median(t):>9.1f} {np.percentile(t, 99):>9.1f} {np.median(t) / 8000 * 100:>19.2f}%")
    if not args.skip_hil:
        from drake_hri import scenarios
        result = scenarios.run("ch3_hil", progress=False)
        m = result.metrics
        print(f"ch3_hil: real-time factor {m['real_time_factor']:.2f} (86 s simulated), QP solve "
              f"median {m['qp_solve_time_us_median']:.1f} us, p99 {m['qp_solve_time_us_p99']:.1f} us, "
              f"failures {m['solver_failures']:.0f}")


if __name__ == "__main__":
    main()
