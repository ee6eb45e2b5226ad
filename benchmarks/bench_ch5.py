"""Chapter-5 benchmark: real-time factor of the sec 5.5 scenarios and wall time of one tilt optimisation.

Run: ``python benchmarks/bench_ch5.py [--duration 10] [--tilt-only]`` (simulated seconds per scenario;
``--tilt-only`` skips the scenarios).
"""

import argparse
import time

import numpy as np

from drake_hri import design, scenarios
from drake_hri.station.config import TiltedHexarotor
from drake_hri.station.parts import physical_params
from drake_hri.trajectories import WaypointReference
from _cli import check_scenarios, positive_float


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=positive_float, default=10.0, help="simulated seconds per scenario")
    parser.add_argument("--tilt-only", action="store_true", help="only the tilt optimisations")
    args = parser.parse_args()
    names = () if args.tilt_only else ("ch5_reorient_hover", "ch5_6dof_square")
    check_scenarios(parser, names, args.duration)
    for name in names:
        for period in (1e-3, 0.0):
            r = scenarios.run(name, duration_s=args.duration, progress=False,
                              overrides_yaml=f"{{vehicles: {{hexarotor: {{controller: {{period_s: {period}}}}}}}}}")
            label = "1 kHz" if period else "continuous"
            print(f"{name:24s} controller {label:10s}: real-time factor "
                  f"{r.metrics['real_time_factor']:.2f} ({args.duration:.0f} s simulated)")
    base = physical_params(TiltedHexarotor(base="sec_5_5", alpha_deg=13.6, beta_deg=10.6))
    ref = WaypointReference.thesis_sec_5_5_1()
    t0 = time.perf_counter()
    samples = design.required_wrenches(base, ref, np.linspace(0.0, ref.end_time, 60))
    print(f"required wrenches along 5.5.1, 60 samples: {1e3 * (time.perf_counter() - t0):.1f} ms")
    pattern = design.SignPattern.configuration_b()
    for solver in ("snopt", "ipopt"):
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            result = design.optimize_tilts(base, samples, pattern, solver=solver)
            walls.append(time.perf_counter() - t0)
        print(f"tilt optimisation 5.5.1, 60 samples, {solver:5s}: {1e3 * min(walls):.0f}-{1e3 * max(walls):.0f} ms "
              f"(alpha* = {result.alpha_rad:.4f} rad, beta* = {result.beta_rad:.4f} rad)")
    t0 = time.perf_counter()
    design.rank_sign_patterns(base, samples)
    print(f"ranking of the 16 symmetric sign patterns: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
