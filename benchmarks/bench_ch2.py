"""Chapter 2 benchmark: real-time factor of ch2_track_constant_wind (each controller alone in its diagram) and
microseconds per observer update.

Run: python benchmarks/bench_ch2.py  (plain script, prints the numbers).
"""

import argparse
import time

import numpy as np
from pydrake.systems.analysis import Simulator

import drake_hri.scenarios as scenarios
from drake_hri.observers import MomentumObserver
from drake_hri.params import MultirotorParams


def observer_update_us(n: int = 20000) -> np.ndarray:
    """Wall time of single observer update computations (the discrete-update callback) [us]."""
    obs = MomentumObserver(MultirotorParams.thesis_table_2_1())
    context = obs.CreateDefaultContext()
    x = np.zeros(12)
    x[3:6] = [0.05, -0.03, 0.4]
    x[6:12] = [0.2, -0.1, 0.05, 0.1, 0.2, -0.3]
    obs.x_measured_input.FixValue(context, x)
    obs.produced_wrench_input.FixValue(context, [0, 0, 9.9, 0.01, 0.0, -0.01])
    state = context.get_discrete_state().Clone()
    times = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        obs._update(context, state)  # the periodic event's callback, as the Simulator calls it
        times[k] = time.perf_counter() - t0
        context.SetDiscreteState(state)
    return times * 1e6


def periodic_observer_update_us(n: int = 20000) -> np.ndarray:
    """The same through the Simulator (event dispatch included): observer alone, fixed inputs [us]."""
    obs = MomentumObserver(MultirotorParams.thesis_table_2_1())
    sim = Simulator(obs)
    context = sim.get_mutable_context()
    x = np.zeros(12)
    x[6:12] = [0.2, -0.1, 0.05, 0.1, 0.2, -0.3]
    obs.x_measured_input.FixValue(context, x)
    obs.produced_wrench_input.FixValue(context, [0, 0, 9.9, 0.01, 0.0, -0.01])
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(n * 0.008)
    return (time.perf_counter() - t0) / n * 1e6


def track_rtf(vehicle: str) -> float:
    """Real-time factor of ch2_track_constant_wind with only ``vehicle``'s loop in the diagram."""
    scenario = scenarios.load("ch2_track_constant_wind")
    scenario.vehicles = {vehicle: scenario.vehicles[vehicle]}
    return scenarios.run_scenario(scenario, progress=False).metrics["real_time_factor"]


def main():
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()  # --help, and no stray arguments
    u = observer_update_us()
    print(f"observer update callback: median {np.median(u):.1f} us, p99 {np.percentile(u, 99):.1f} us "
          f"({len(u)} updates)")
    t = periodic_observer_update_us()
    print(f"observer update via Simulator (dispatch included): {t:.1f} us/update (mean of 20000)")
    for c in ("compensated", "uncompensated"):
        print(f"ch2_track_constant_wind {c}: real-time factor {track_rtf(c):.2f} (60 s simulated)")


if __name__ == "__main__":
    main()
