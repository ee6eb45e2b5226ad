"""Soak: one simulated hour of hover under measurement noise, for two loops, with the process' memory watched.

    python benchmarks/bench_soak.py [--duration-s 3600] [--loop quadrotor_ring|hexarotor_fl ...]

* ``quadrotor_ring``: the table-3.1 quadrotor with the chapter-3 loop (sampled noisy state, observer, ring,
  wrench split (3.19), low-pass (3.20), admittance (3.21), geometric control), hovering at 1 m.
* ``hexarotor_fl``: the table-5.2 hexarotor under feedback linearisation (5.17)-(5.23) with the prototype's
  gains and a noisy 100 Hz state, hovering at 1 m.

For each: no NaN in any log, every position error within :func:`position_error_bound` (six standard
deviations of the loop's linear response to the noise), the resident memory's growth from a warmed-up
process to the end of the hour, and the splitter's solve-time record at its bound. ``tests/test_soak.py``
runs the same checks (``-m slow``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import threading
import time

import numpy as np

from drake_hri.plant import P_W
from drake_hri.scenarios.loading import load_raw
from drake_hri.station import BuildScenario, Simulate

#: The chapter-2/3 sensor's noise (ch2's measurement) and the chapter-5 prototype's (ch5.yaml).
_QUAD_NOISE = {"position_m": 0.0005, "attitude_rad": 0.002, "velocity_mps": 0.005,
               "angular_velocity_radps": 0.005, "seed": 7}
_HEXA_NOISE = {"position_m": 0.002, "attitude_rad": 0.002, "velocity_mps": 0.01, "angular_velocity_radps": 0.01,
               "seed": 5}

LOOPS = {
    "quadrotor_ring": {
        "log_period_s": 0.5,
        "simulator_config": {"integration_scheme": "runge_kutta3", "max_step_size": 0.008, "accuracy": 1e-8,
                             "use_error_control": True, "target_realtime_rate": 0.0,
                             "publish_every_time_step": False},
        "vehicles": {"quadrotor": {
            "vehicle": {"_tag": "!Preset", "name": "thesis_table_3_1"},
            "reference": {"_tag": "!Hover", "position_m": [0.0, 0.0, 1.0]},
            "measurement": {"_tag": "!SampledState", "period_s": 0.008, "noise": _QUAD_NOISE},
            "observer": {"period_s": 0.008, "gains_per_s": [5.0] * 6},
            "ring": {"num_sensors": 8, "activation_threshold_N": 0.1},
            "splitter": {"period_s": 0.008, "disturbance_weight": 50.0, "force_direction": "horizontal"},
            "interaction_filter": {"time_constant_s": 0.35, "period_s": 0.008},
            "admittance": {"mass_kg": 1.5, "damping_Nspm": 1.0, "stiffness_Npm": 0.5, "period_s": 0.008},
            "controller": {"_tag": "!Geometric", "gains": {"period_s": 0.008}},
            # s1 and s5 (opposite) held pressed all along: the split (3.19) solves every tick, the two least
            # forces cancel, and the stiffness (Fig. 3.10's S = 0.5 N/m) anchors the admittance's reference.
            "disturbances": [{"_tag": "!Press", "t_start_s": 0.0, "t_end_s": 1e9, "sensors": [1, 5]}]}},
    },
    "hexarotor_fl": {
        "log_period_s": 0.5,
        "simulator_config": {"integration_scheme": "runge_kutta3", "max_step_size": 0.001, "accuracy": 1e-8,
                             "use_error_control": True, "target_realtime_rate": 0.0,
                             "publish_every_time_step": False},
        "vehicles": {"hexarotor": {
            "vehicle": {"_tag": "!TiltedHexarotor", "base": "table_5_2", "alpha_deg": 25.0, "beta_deg": 15.0},
            "reference": {"_tag": "!Hover", "position_m": [0.0, 0.0, 1.0]},
            "measurement": {"_tag": "!SampledState", "period_s": 0.01, "noise": _HEXA_NOISE},
            "controller": {"_tag": "!FeedbackLinearization", "period_s": 0.001,
                           "gains": {"k_p1": [8, 8, 5], "k_p2": [10, 10, 10], "k_p3": [1, 1, 2],
                                     "k_r1": [14, 16, 12], "k_r2": [30, 37, 20], "k_r3": [4, 8, 5]}},
            "disturbance_frame_sample_s": 0.001}},
    },
}


def soak_scenario(loop: str, duration_s: float):
    """The :class:`~drake_hri.station.Scenario` of soak ``loop`` (a key of ``LOOPS``) for ``duration_s``."""
    return load_raw({**LOOPS[loop], "duration_s": float(duration_s)}, where=f"soak {loop}")


def _pid_error_std(k_d, k_p, k_i, noise_std, noise_gain, period_s) -> float:
    """Stationary standard deviation of e in z' = e + a n_p, e' = v, v' = -k_i z - k_p e - k_d v + B n for
    the measurement noise ``n`` sampled every ``period_s`` and held (white with intensity sigma^2 T for loop
    poles far below 1/T), from the Lyapunov equation A P + P A^T + B Q B^T = 0."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-k_i, -k_p, -k_d]])
    B = np.asarray(noise_gain, float)
    Q = np.diag(np.square(noise_std) * period_s)
    n = 3
    lhs = np.kron(np.eye(n), A) + np.kron(A, np.eye(n))
    P = np.linalg.solve(lhs, -(B @ Q @ B.T).reshape(-1)).reshape(n, n)
    return float(np.sqrt(P[1, 1]))


def position_error_bound(loop: str, scenario, handles) -> np.ndarray:
    """Per axis, six standard deviations of the position error the measurement noise alone causes.

    The position loop, linearised about hover, is a PID on the measured error: the integral state z
    integrates e + n_p, the acceleration gets -k_p (e + n_p) - k_d (v + n_v) plus, for the quadrotor, g times
    the attitude jitter (the attitude loop follows at most its noise sigma_a + (K_w / K_r) sigma_w) and the
    observer's force estimate, fed forward, which passes velocity noise as K m n_v (a high-pass; taken white,
    which overestimates it). Gains per unit mass: the geometric controller's K/m (3.22), the feedback
    linearisation's k_p1..k_p3 (5.20).
    """
    config = next(iter(scenario.vehicles.values()))
    noise = config.measurement.noise
    T = config.measurement.period_s
    g = 9.81
    bounds = np.empty(3)
    for axis in range(3):
        if loop == "quadrotor_ring":
            gains = config.controller.gains
            m = handles.loops["quadrotor"].params.mass_kg
            k_p, k_d, k_i = gains.K_p_Npm[axis] / m, gains.K_d_Nspm[axis] / m, gains.K_i_Npms[axis] / m
            jitter = noise.attitude_rad + gains.K_w_Nms[axis] / gains.K_r_Nm[axis] * noise.angular_velocity_radps
            observer_gain = config.observer.gains_per_s[axis]
            stds = [noise.position_m, noise.velocity_mps, g * jitter if axis < 2 else 0.0,
                    observer_gain * noise.velocity_mps]
        else:
            gains = config.controller.gains
            k_d, k_p, k_i = gains.k_p1[axis], gains.k_p2[axis], gains.k_p3[axis]
            stds = [noise.position_m, noise.velocity_mps, 0.0, 0.0]
        B = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [-k_p, -k_d, 1.0, 1.0]])
        bounds[axis] = 6.0 * _pid_error_std(k_d, k_p, k_i, stds, B, T)
    return bounds


def rss_mb() -> float:
    """Resident set size of this process [MB] (Linux /proc)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


@dataclasses.dataclass
class SoakResult:
    loop: str
    simulated_s: float
    wall_time_s: float
    finite: bool
    max_abs_error_m: np.ndarray
    bound_m: np.ndarray
    max_abs_excursion_m: np.ndarray
    rss_start_mb: float
    rss_peak_mb: float
    rss_end_mb: float
    splitter_record: int = 0
    splitter_solves: int = 0
    splitter_capacity: int = 0

    @property
    def rss_growth_mb(self) -> float:
        return self.rss_end_mb - self.rss_start_mb


def soak(loop: str, duration_s: float = 3600.0, warmup_s: float = 20.0) -> SoakResult:
    """Flies ``loop`` for ``duration_s`` after a ``warmup_s`` run of the same loop (compiled kernels, caches)
    in the same process; the memory is sampled every 0.5 s of wall time."""
    warm = soak_scenario(loop, warmup_s)
    diagram, handles = BuildScenario(warm)
    Simulate(warm, diagram, handles, progress=False)
    del diagram, handles
    scenario = soak_scenario(loop, duration_s)
    diagram, handles = BuildScenario(scenario)
    start = rss_mb()
    peak = [start]
    done = threading.Event()

    def sample():
        while not done.wait(0.5):
            peak[0] = max(peak[0], rss_mb())

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    t0 = time.perf_counter()
    run = Simulate(scenario, diagram, handles, label=f"soak {loop}")
    wall = time.perf_counter() - t0
    done.set()
    sampler.join()
    end = rss_mb()
    if run.error:
        raise RuntimeError(f"soak {loop}: the run failed at t = {run.simulated_s} s: {run.error}")
    name = next(iter(scenario.vehicles))
    finite = all(np.all(np.isfinite(series.values)) for series in run.logs.values())
    x = run.logs[f"{name}/x"].values[:, P_W]
    # The error against what the controller tracks: the admittance's reference when there is one.
    tracked = next(f"{name}/{s}" for s in ("position_reference", "desired_position") if f"{name}/{s}" in run.logs)
    reference = run.logs[tracked].values[:, :3]
    result = SoakResult(loop=loop, simulated_s=run.simulated_s, wall_time_s=wall, finite=finite,
                        max_abs_error_m=np.max(np.abs(x - reference), axis=0),
                        bound_m=position_error_bound(loop, scenario, handles),
                        max_abs_excursion_m=np.max(np.abs(x - run.logs[f"{name}/desired_position"].values[:, :3]),
                                                   axis=0),
                        rss_start_mb=start, rss_peak_mb=max(peak[0], end), rss_end_mb=end)
    splitter = handles.loops[name].systems.get("splitter")
    if splitter is not None:
        result.splitter_record = splitter.solve_times_s().size
        result.splitter_solves = splitter.num_solves
        result.splitter_capacity = scenario.vehicles[name].splitter.solve_time_record
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=3600.0)
    parser.add_argument("--loop", action="append", choices=sorted(LOOPS), help="default: both")
    args = parser.parse_args()
    if not (math.isfinite(args.duration_s) and args.duration_s > 0):
        parser.error(f"--duration-s {args.duration_s}: need a finite number of seconds > 0")
    for loop in args.loop or sorted(LOOPS):
        r = soak(loop, args.duration_s)
        print(f"{loop}: {r.simulated_s:.0f} s simulated in {r.wall_time_s:.0f} s wall "
              f"(real-time factor {r.simulated_s / r.wall_time_s:.1f}); finite: {r.finite}")
        print(f"  max |position error| [mm] {np.round(r.max_abs_error_m * 1e3, 2).tolist()}, "
              f"bound {np.round(r.bound_m * 1e3, 2).tolist()}")
        print(f"  max |position - hover point| [mm] {np.round(r.max_abs_excursion_m * 1e3, 1).tolist()}")
        print(f"  RSS {r.rss_start_mb:.1f} MB after warm-up -> {r.rss_end_mb:.1f} MB at the end "
              f"(growth {r.rss_growth_mb:+.1f} MB, peak {r.rss_peak_mb:.1f} MB)")
        if r.splitter_capacity:
            print(f"  splitter: {r.splitter_solves} solves, {r.splitter_record} solve times kept "
                  f"(record {r.splitter_capacity})")


if __name__ == "__main__":
    main()
