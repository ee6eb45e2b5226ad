"""Chapter 2 scenarios: the momentum observer and disturbance-compensated near-hovering control.

One builder, ``ch2_near_hover``, serves every experiment of sec 2.5 and 2.6 (scenarios/ch2.yaml): the
table-2.1 quadrotor hovers at, or flies waypoints from, ``start_position_m`` under
:class:`~drake_hri.control.near_hover.NearHoverController`, fed by
:class:`~drake_hri.observers.MomentumObserver` through a seeded
:class:`~drake_hri.sensors.StateMeasurement`, while wind steps (:class:`ExternalWrenchSchedule`) and/or a
gust (:class:`WindGust`) push it. Each controller named in ``controllers`` ("compensated",
"uncompensated") is run from the same initial state with the same gains and the same disturbances::

    ReferenceSource ──► NearHoverController ──► RotorAllocation ──► multirotor plant ──► x
         (p_d, psi_d)        ▲          ▲          │ produced_wrench_B   ▲ wind forces   │
                              │ x_meas   │ wrench_ext_H                   │              ▼
                              │          └──────── MomentumObserver ◄─────┼──── StateMeasurement
                              └────────────────────────────────────────────────────────┘

Metrics (per controller ``c``; errors ``|p - p_d|`` in m, Euclidean, from ``disturbance_start_s`` on):

* ``max_position_error_<c>_m``: largest error.
* ``settling_time_<c>_s``: time after ``disturbance_start_s`` from which the error stays within
  ``settle_tolerance_m`` (0 if it never leaves it; inf, written as null, if it is outside at the end).
* observer, from the first run: ``estimate_steady_error_N`` / ``_Nm``: over the steady segments of the
  step schedule (from ``steady_after_s`` after a change to the next change), the largest component of
  the segment-mean of (estimate - truth), force in W and torque in B; ``estimate_peak_steady_error_N`` /
  ``_Nm``: the largest instantaneous component error in those segments; ``estimate_time_constant_s``:
  the fitted time constant of the first step's largest component; with a gust,
  ``estimate_rms_error_N`` (over the gust window, after ``steady_after_s``).
* ``real_time_factor`` of each run (``real_time_factor_<c>``).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.near_hover import NearHoverController, NearHoverGains
from drake_hri.disturbances import ExternalWrenchSchedule, WindGust, WindGustConfig, WrenchStep
from drake_hri.observers import MomentumObserver, MomentumObserverParams
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, STATE_SIZE
from drake_hri.scenarios import (Builder, ScenarioResult, collect_logs, default_simulator_config,
                                 log_port, simulate)
from drake_hri.sensors import MeasurementNoise, StateMeasurement
from drake_hri.trajectories import HoverReference, ReferenceSource, WaypointReference
from drake_hri.viz import AddMeshcatVisualizer, figure, plot_series

CONTROLLERS = ("compensated", "uncompensated")
STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")
WRENCH_LABELS = ("F_x", "F_y", "F_z", "tau_x", "tau_y", "tau_z")


def ch2_simulator_config() -> SimulatorConfig:
    """RK3 with error control, steps up to the 8 ms control period (the plant is smooth between updates)."""
    return default_simulator_config(max_step_s=0.008, accuracy=1e-6)


@dataclasses.dataclass
class Ch2Config:
    """Settings of the chapter-2 scenarios (vehicle: table 2.1; the thesis' K_I = 10).

    Args:
        duration_s: simulated time [s].
        vehicle_preset: MultirotorParams preset.
        start_position_m: initial position = hover reference [m, W].
        waypoints_m: if not empty, the rest-to-rest waypoints flown after ``trajectory_start_s``, flat
            ``[x0, y0, z0, x1, y1, z1, ...]`` (the first should be the start position) [m, W].
        max_speed_mps, max_acceleration_mps2, dwell_s, trajectory_start_s: WaypointReference limits
            [m/s, m/s^2], rest at each waypoint [s] and start of the first move [s].
        wind_steps: piecewise-constant force/torque steps (frames W, H, B; at body points).
        gust: optional varying wind.
        noise: measurement noise (standing in for the thesis' EKF / Vicon estimate).
        observer: MomentumObserver settings (period = measurement period).
        gains: NearHoverController gains and period, the same for every controller run.
        controllers: which runs to make: "compensated" and/or "uncompensated".
        disturbance_start_s: start of the window of the tracking metrics [s].
        settle_tolerance_m: error band of the settling time [m].
        steady_after_s: time after a change of the applied wrench before a segment counts as steady [s].
        log_period_s: logging period [s].
        simulator_config: Drake SimulatorConfig.
    """

    duration_s: float = 12.0
    vehicle_preset: str = "thesis_table_2_1"
    start_position_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    waypoints_m: typing.List[float] = dataclasses.field(default_factory=list)
    max_speed_mps: float = 0.5
    max_acceleration_mps2: float = 0.5
    dwell_s: float = 2.0
    trajectory_start_s: float = 5.0
    wind_steps: typing.List[WrenchStep] = dataclasses.field(default_factory=list)
    gust: typing.Optional[WindGustConfig] = None
    noise: MeasurementNoise = dataclasses.field(default_factory=MeasurementNoise)
    observer: MomentumObserverParams = dataclasses.field(default_factory=MomentumObserverParams)
    gains: NearHoverGains = dataclasses.field(default_factory=NearHoverGains)
    controllers: typing.List[str] = dataclasses.field(default_factory=lambda: list(CONTROLLERS))
    disturbance_start_s: float = 2.0
    settle_tolerance_m: float = 0.02
    steady_after_s: float = 1.0
    log_period_s: float = 0.008
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=ch2_simulator_config)

    def __post_init__(self):
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ValueError(f"Ch2Config.duration_s = {self.duration_s!r}: must be finite and > 0")
        bad = [c for c in self.controllers if c not in CONTROLLERS]
        if bad or not self.controllers:
            raise ValueError(f"Ch2Config.controllers = {self.controllers!r}: a non-empty list of {CONTROLLERS}")
        for name in ("settle_tolerance_m", "log_period_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"Ch2Config.{name} = {getattr(self, name)!r}: must be > 0")
        if len(self.waypoints_m) % 3 or len(self.waypoints_m) == 3:
            raise ValueError(f"Ch2Config.waypoints_m = {self.waypoints_m!r}: empty, or 3 numbers per "
                             "waypoint and at least 2 waypoints")
        if not self.steady_after_s >= 0:
            raise ValueError(f"Ch2Config.steady_after_s = {self.steady_after_s!r}: must be >= 0")

    def reference(self):
        if not self.waypoints_m:
            return HoverReference(self.start_position_m)
        return WaypointReference(np.asarray(self.waypoints_m, float).reshape(-1, 3), v_max=self.max_speed_mps,
                                 a_max=self.max_acceleration_mps2, dwell=self.dwell_s,
                                 start_time=self.trajectory_start_s)


def _build_and_run(config: Ch2Config, params: MultirotorParams, controller: str, meshcat):
    """One closed-loop run; returns (logs, SimulationRun)."""
    builder = DiagramBuilder()
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=1 + (config.gust is not None),
                            name=f"{controller}")
    alloc = builder.AddNamedSystem("allocation", RotorAllocation(params))
    measurement = builder.AddNamedSystem("measurement",
                                         StateMeasurement(config.observer.period_s, config.noise))
    observer = builder.AddNamedSystem("observer", MomentumObserver(params, config.observer))
    control = builder.AddNamedSystem(
        "near_hover", NearHoverController(params, config.gains, compensate=controller == "compensated"))
    reference = builder.AddNamedSystem("reference", ReferenceSource(config.reference()))
    steps = builder.AddNamedSystem("wind_steps", ExternalWrenchSchedule(vehicle.body.index(),
                                                                        config.wind_steps))
    sources = [steps]
    if config.gust is not None:
        sources.append(builder.AddNamedSystem("gust", WindGust(vehicle.body.index(), config.gust)))
    truth = builder.AddNamedSystem("wrench_true", Adder(len(sources), 6))
    # The sources need the attitude only to express H- and B-frame loads; a noise-free sample held over
    # the estimator period keeps the (Python) state conversion out of every integrator stage.
    attitude_sample = builder.AddNamedSystem("load_frame_sample", StateMeasurement(config.observer.period_s))
    builder.Connect(vehicle.state_output, attitude_sample.x_input)
    for k, source in enumerate(sources):
        builder.Connect(attitude_sample.x_measured_output, source.x_input)
        builder.Connect(source.spatial_forces_output, vehicle.external_force_inputs[k])
        builder.Connect(source.wrench_true_output, truth.get_input_port(k))
    builder.Connect(vehicle.state_output, measurement.x_input)
    builder.Connect(measurement.x_measured_output, observer.x_measured_input)
    builder.Connect(alloc.produced_wrench_output, observer.produced_wrench_input)
    builder.Connect(measurement.x_measured_output, control.x_measured_input)
    builder.Connect(reference.GetOutputPort("position_reference"), control.position_reference_input)
    builder.Connect(reference.GetOutputPort("attitude_reference"), control.attitude_reference_input)
    builder.Connect(observer.wrench_ext_H_output, control.wrench_ext_H_input)
    builder.Connect(control.wrench_cmd_output, alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, vehicle.rotor_command_input)
    period = config.log_period_s
    specs = {
        "x": log_port(builder, vehicle.state_output, labels=STATE_LABELS, unit="SI", period_s=period),
        "reference": log_port(builder, reference.GetOutputPort("position_reference"),
                              labels=[f"{d}_{a}" for d in ("p", "v", "a", "j", "s") for a in "xyz"],
                              unit="SI", period_s=period),
        "wrench_true": log_port(builder, truth.get_output_port(), labels=("f_x_W", "f_y_W", "f_z_W",
                                "tau_x_B", "tau_y_B", "tau_z_B"), unit="N, N m", period_s=period),
        "F_ext_W": log_port(builder, observer.F_ext_W_output, labels=("F_x_W", "F_y_W", "F_z_W"),
                            unit="N", period_s=period),
        "wrench_ext_H": log_port(builder, observer.wrench_ext_H_output,
                                 labels=("F_x_H", "F_y_H", "F_z_H", "tau_x_B", "tau_y_B", "tau_z_B"),
                                 unit="N, N m", period_s=period),
        "saturation": log_port(builder, alloc.saturation_output,
                               labels=[f"u{i + 1}" for i in range(params.num_rotors)], unit="-",
                               period_s=period),
    }
    visualizers = []
    if meshcat is not None:
        visualizers.append(AddMeshcatVisualizer(builder, vehicle.scene_graph, meshcat, prefix=controller))
    diagram = builder.Build()
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = config.start_position_m
    run = simulate(diagram, duration_s=config.duration_s, simulator_config=config.simulator_config,
                   initialize=lambda context: vehicle.set_thesis_state(context, x0),
                   visualizers=visualizers, label=f"ch2 {controller}")
    return collect_logs(specs, run.simulator.get_context()), run


# --------------------------------------------------------------------------------------------------
# Metrics
# --------------------------------------------------------------------------------------------------
def position_error(logs) -> np.ndarray:
    """|p - p_d| [m] at the log samples."""
    return np.linalg.norm(logs["x"].values[:, P_W] - logs["reference"].values[:, :3], axis=1)


def settling_time(t: np.ndarray, error: np.ndarray, t0: float, tolerance: float) -> float:
    """Time after t0 from which ``error`` stays within ``tolerance`` (inf if it ends outside)."""
    k = t >= t0
    t, error = t[k], error[k]
    if error[-1] > tolerance:
        return math.inf
    outside = np.nonzero(error > tolerance)[0]
    return 0.0 if len(outside) == 0 else float(t[outside[-1] + 1] - t0)


def change_times(config: Ch2Config) -> typing.List[float]:
    """Times at which the stepped wrench changes, within the run, sorted."""
    times = {s.t_start_s for s in config.wind_steps} | {s.t_end_s for s in config.wind_steps}
    return sorted(t for t in times if 0 <= t < config.duration_s)


def steady_segments(config: Ch2Config) -> typing.List[typing.Tuple[float, float]]:
    """Windows [change + steady_after_s, next change) of a piecewise-constant applied wrench."""
    edges = change_times(config) + [config.duration_s]
    return [(a + config.steady_after_s, b) for a, b in zip(edges[:-1], edges[1:])
            if b > a + config.steady_after_s]


def fitted_time_constant(t, estimate, truth, t_step, guess_s) -> float:
    """-1 / slope of log|truth - estimate| over [t_step, t_step + 3 guess] where the gap exceeds 5 %."""
    k = (t > t_step) & (t < t_step + 3 * guess_s)
    gap = np.abs(truth[k] - estimate[k])
    use = gap > 0.05 * np.abs(truth[k]).max()
    if use.sum() < 3:
        return math.nan
    return float(-1.0 / np.polyfit(t[k][use], np.log(gap[use]), 1)[0])


def observer_metrics(config: Ch2Config, logs) -> typing.Dict[str, float]:
    t = logs["F_ext_W"].t
    estimate = np.hstack([logs["F_ext_W"].values, logs["wrench_ext_H"].values[:, 3:]])
    truth = logs["wrench_true"].values
    metrics = {}
    segments = steady_segments(config)
    if config.gust is None and segments:
        mean_err, peak_err = [], []
        for a, b in segments:
            k = (t >= a) & (t < b)
            err = estimate[k] - truth[k]
            mean_err.append(np.abs(err.mean(axis=0)))
            peak_err.append(np.abs(err).max(axis=0))
        mean_err, peak_err = np.max(mean_err, axis=0), np.max(peak_err, axis=0)
        metrics.update(estimate_steady_error_N=float(mean_err[:3].max()),
                       estimate_steady_error_Nm=float(mean_err[3:].max()),
                       estimate_peak_steady_error_N=float(peak_err[:3].max()),
                       estimate_peak_steady_error_Nm=float(peak_err[3:].max()))
    changes = change_times(config)
    if changes:
        t_step = changes[0]
        jump = truth[t >= t_step + config.steady_after_s][0] - truth[t < t_step][-1] if np.any(t < t_step) \
            else truth[t >= t_step][0]
        axis = int(np.argmax(np.abs(jump) / np.array([1, 1, 1, 0.1, 0.1, 0.1])))
        metrics["estimate_time_constant_s"] = fitted_time_constant(
            t, estimate[:, axis] - truth[t < t_step][-1, axis] if np.any(t < t_step) else estimate[:, axis],
            truth[:, axis] - (truth[t < t_step][-1, axis] if np.any(t < t_step) else 0.0), t_step,
            1.0 / config.observer.gains_per_s[axis])
    if config.gust is not None:
        k = t >= config.gust.t_start_s + config.steady_after_s
        metrics["estimate_rms_error_N"] = float(np.sqrt(np.mean(np.sum((estimate[k, :3] - truth[k, :3]) ** 2,
                                                                       axis=1))))
    return metrics


def truth_in_H(logs) -> np.ndarray:
    """The applied wrench with the force rotated into H (yaw of the logged state) (N x 6)."""
    truth = logs["wrench_true"].values
    out = truth.copy()
    for k, yaw in enumerate(logs["x"].values[:, 5]):
        out[k, :3] = RollPitchYaw(0, 0, yaw).ToRotationMatrix().inverse().multiply(truth[k, :3])
    return out


# --------------------------------------------------------------------------------------------------
# Run and figures
# --------------------------------------------------------------------------------------------------
def run_ch2(config: Ch2Config, meshcat=None) -> ScenarioResult:
    config.__post_init__()
    params = MultirotorParams.preset(config.vehicle_preset)
    runs = {}
    metrics = {}
    for controller in config.controllers:
        logs, run = _build_and_run(config, params, controller, meshcat)
        runs[controller] = logs
        error = position_error(logs)
        t = logs["x"].t
        window = t >= config.disturbance_start_s
        metrics[f"max_position_error_{controller}_m"] = float(error[window].max())
        metrics[f"settling_time_{controller}_s"] = settling_time(
            t, error, config.disturbance_start_s, config.settle_tolerance_m)
        metrics[f"real_time_factor_{controller}"] = run.real_time_factor
    first = runs[config.controllers[0]]
    metrics.update(observer_metrics(config, first))
    logs = {f"{name}_{c}": series for c, run_logs in runs.items() for name, series in run_logs.items()}
    return ScenarioResult(name="ch2", metrics=metrics, logs=logs, figures=_figures(config, runs))


def _figures(config: Ch2Config, runs) -> dict:
    first = runs[config.controllers[0]]
    truth_H = truth_in_H(first)
    estimate = first["wrench_ext_H"].values
    t = first["x"].t
    show_torque = np.abs(truth_H[:, 3:]).max() > 0
    rows = [0, 1, 2] + ([3, 4, 5] if show_torque else [])
    fig, axes = figure(len(rows) + 1, 1, title=f"Applied and estimated external wrench "
                                                f"({config.controllers[0]} run); position")
    names = ("F_ext,x (X_H)", "F_ext,y (Y_H)", "F_ext,z (Z_H)", "tau_ext,x (X_B)", "tau_ext,y (Y_B)",
             "tau_ext,z (Z_B)")
    for ax, i in zip(axes[:, 0], rows):
        unit = "N" if i < 3 else "N m"
        ax.plot(t, truth_H[:, i], "k--", label="applied")
        plot_series(ax, t, estimate[:, i], labels=["estimated"], ylabel=f"{names[i]} [{unit}]",
                    colors=(("tab:red", "tab:green", "tab:blue")[i % 3],))
    ax = axes[-1, 0]
    for controller, logs in runs.items():
        style = "-" if controller == "compensated" else "--"
        plot_series(ax, logs["x"].t, logs["x"].values[:, P_W],
                    labels=[f"{a} {controller}" for a in "xyz"], ylabel="p_W [m]", styles=[style] * 3)
    ax.plot(t, first["reference"].values[:, :3], ":", color="0.5", lw=0.8)
    fig2, axes2 = figure(1, 1, title="Position error |p - p_d|")
    for controller, logs in runs.items():
        plot_series(axes2[0, 0], logs["x"].t, position_error(logs), labels=[controller],
                    ylabel="|p - p_d| [m]", colors=("tab:blue" if controller == "compensated" else "tab:orange",))
    axes2[0, 0].axhline(config.settle_tolerance_m, color="0.5", ls=":", lw=0.8)
    return {"wrench_and_position": fig, "position_error": fig2}


BUILDERS = {"ch2_near_hover": Builder(
    Ch2Config, run_ch2,
    "Sec 2.5/2.6: momentum observer + near-hovering control with and without compensation")}
