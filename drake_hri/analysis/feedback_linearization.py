"""Chapter 5 scenarios: the fully actuated tilted-propeller hexarotor (sec 5.4.2, 5.5, 5.7).

Builders:

* ``ch5_tracking`` -- the vehicle of :class:`Ch5VehicleConfig` under :class:`FeedbackLinearizationController`
  (5.17)-(5.23) and :class:`RotorAllocation`, following one of the chapter's references, with scheduled
  external wrenches and optional measurement noise. Used by ``ch5_reorient_hover`` (sec 5.5.1),
  ``ch5_6dof_square`` (sec 5.5.2), their ``_feasible`` variants and ``ch5_prototype_*`` (sec 5.7).
* ``ch5_tilt_sweep`` -- the design study of sec 5.4.2: the det map (Fig. 5.6), the sign-pattern ranking on
  the 5.5.1 trajectory (table 5.1), the Fig. 5.7 amplitude sweep and the Fig. 5.8 landscape.

The thesis prints no mass or inertia for its sec 5.5 simulations: they use table 5.2's mass, inertia, k_f,
k_m with the arm length L = 0.4 m of sec 5.4/5.5 (preset ``sec_5_5``). The thesis' sec 5.5 tilts cannot
hold those trajectories with u >= 0 (rotors 3 and 6 need negative omega^2), so the thesis-tilt scenarios
lift the rotor lower bound and report every negative command; the ``_feasible`` ones fly the tilts
:func:`drake_hri.design.optimize_tilts` finds with the bounds enforced.

Metrics of ``ch5_tracking`` (errors from the logged plant state vs the reference):

* ``max_position_error_m``, ``max_orientation_error_rad`` (rotation angle of R_d^T R), their ``_free``
  versions before the first disturbance starts (the whole run without disturbances), ``rms_...``;
  ``final_position_error_m`` / ``final_orientation_error_rad`` (last second);
* ``rotor_command_min``, ``rotor_command_max``: u = omega^2 as commanded [(rad/s)^2];
  ``saturated_fraction``: fraction of samples where the allocation clipped some rotor;
* ``negative_command_min``, ``negative_command_rotor`` (1-based), ``negative_command_t_first_s``,
  ``negative_command_t_last_s``, ``negative_command_duration_s`` and ``negative_command_min_rotor<i>`` --
  present only when some command was negative;
* ``alpha_rad``, ``beta_rad`` flown, ``thesis_alpha_rad``, ``thesis_beta_rad``; ``optimization_wall_time_s``
  for ``_feasible``; ``real_time_factor``.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder

from drake_hri import design
from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.feedback_linearization import (FeedbackLinearizationController,
                                                      FeedbackLinearizationGains)
from drake_hri.disturbances import ExternalWrenchSchedule, WrenchStep, frame_rotation
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE
from drake_hri.scenarios import (Builder, ScenarioResult, collect_logs, default_simulator_config, log_port,
                                 simulate)
from drake_hri.sensors import MeasurementNoise, StateMeasurement
from drake_hri.trajectories import ReferenceSource, WaypointReference
from drake_hri.viz import AddMeshcatVisualizer, figure, plot_series

STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")
TRAJECTORIES = ("sec_5_5_1", "sec_5_5_2", "sec_5_7_1", "sec_5_7_2")
VEHICLES = ("sec_5_5", "table_5_2")
TILT_SOURCES = ("given", "optimized")


# --------------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Ch5VehicleConfig:
    """The hexarotor of a chapter-5 scenario.

    Args:
        preset: ``"sec_5_5"`` (table 5.2 mass, inertia, k_f, k_m with L = 0.4 m, sec 5.4/5.5) or
            ``"table_5_2"`` (the prototype, L = 0.355 m).
        alpha_deg, beta_deg: common tilts alpha_h, beta_h [deg] of configuration (b) (5.24), (5.25);
            ignored when ``tilt_source == "optimized"``.
        tilt_source: ``"given"`` or ``"optimized"`` (least-effort tilts of design.optimize_tilts for this
            scenario's trajectory and known disturbances, bounds enforced).
        lift_rotor_bounds: let u go negative and above the rotor's u_max (the thesis' sec 5.5 simulations
            evidently do: with its tilts u must go below 0 and, under the 5.5.1 force, above 3x the hover
            share) -- the bounds become +-10 u_max; the metrics report every command outside [0, u_max].
        optimizer_margin: u >= margin * (hover share of each rotor) in the optimisation, 0 <= margin < 1,
            so that transients stay producible.
        optimizer_sample_period_s: time sampling of the trajectory in the objective [s] (> 0).
    """

    preset: str = "sec_5_5"
    alpha_deg: float = 13.6
    beta_deg: float = 10.6
    tilt_source: str = "given"
    lift_rotor_bounds: bool = False
    optimizer_margin: float = 0.1
    optimizer_sample_period_s: float = 0.25

    def __post_init__(self):
        if self.preset not in VEHICLES:
            raise ValueError(f"Ch5VehicleConfig.preset = {self.preset!r}: must be one of {VEHICLES}")
        if self.tilt_source not in TILT_SOURCES:
            raise ValueError(f"Ch5VehicleConfig.tilt_source = {self.tilt_source!r}: must be one of "
                             f"{TILT_SOURCES}")
        for name in ("alpha_deg", "beta_deg"):
            v = getattr(self, name)
            if not 0 <= v < 90:
                raise ValueError(f"Ch5VehicleConfig.{name} = {v!r}: must lie in [0, 90) deg")
        if not 0 <= self.optimizer_margin < 1:
            raise ValueError(f"Ch5VehicleConfig.optimizer_margin = {self.optimizer_margin!r}: must lie in "
                             "[0, 1)")
        if not self.optimizer_sample_period_s > 0:
            raise ValueError(f"Ch5VehicleConfig.optimizer_sample_period_s = "
                             f"{self.optimizer_sample_period_s!r}: must be > 0")

    def physical_u_max(self) -> float:
        """The rotor's real u_max [(rad/s)^2] (3x the hover share, params.py), whatever the flown bounds."""
        return float(np.min(dataclasses.replace(self, lift_rotor_bounds=False).base_params().u_max))

    def base_params(self) -> MultirotorParams:
        """The vehicle with the configured (given) tilts and bounds."""
        if self.preset == "table_5_2":
            base = MultirotorParams.thesis_table_5_2()
        else:
            base = MultirotorParams.hexarotor(
                name="hexarotor_sec_5_5", mass_kg=2.925, inertia_diag=(0.099, 0.098, 0.191),
                arm_length_m=0.4, k_f=1.27e-3, k_m=2.45e-5, alpha_rad=0.0, beta_rad=0.0)
        params = design.with_pattern(base, math.radians(self.alpha_deg), math.radians(self.beta_deg),
                                     design.SignPattern.configuration_b())
        if self.lift_rotor_bounds:
            u_max = float(np.max(params.u_max))
            params = params.with_rotor_bounds(u_min=-10 * u_max, u_max=10 * u_max)
        return params


@dataclasses.dataclass
class Ch5TrackingConfig:
    """Settings of the ``ch5_tracking`` builder (see the module docstring).

    Args:
        duration_s: simulated time [s].
        trajectory: one of ``TRAJECTORIES``: ``sec_5_5_1`` (reorient in place), ``sec_5_5_2`` (V1..V7),
            ``sec_5_7_1`` / ``sec_5_7_2`` (the experiments' hover-and-reorient and 6-DoF tracking).
        vehicle: :class:`Ch5VehicleConfig`.
        gains: :class:`FeedbackLinearizationGains` of (5.20), (5.23).
        controller_period_s: controller period [s]; 0 evaluates the law continuously.
        disturbances: external wrench steps (frames W/H/B).
        noise: measurement noise; all zero = the plant state fed straight to the controller.
        measurement_period_s: period of the noisy state measurement [s] (used when noise is non-zero).
        log_period_s: sampling period of the logs [s].
    """

    duration_s: float = 25.0
    trajectory: str = "sec_5_5_1"
    vehicle: Ch5VehicleConfig = dataclasses.field(default_factory=Ch5VehicleConfig)
    gains: FeedbackLinearizationGains = dataclasses.field(default_factory=FeedbackLinearizationGains)
    controller_period_s: float = 1e-3
    disturbances: typing.List[WrenchStep] = dataclasses.field(default_factory=list)
    noise: MeasurementNoise = dataclasses.field(default_factory=MeasurementNoise)
    measurement_period_s: float = 0.01
    log_period_s: float = 0.01
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=default_simulator_config)

    def __post_init__(self):
        if self.trajectory not in TRAJECTORIES:
            raise ValueError(f"Ch5TrackingConfig.trajectory = {self.trajectory!r}: must be one of "
                             f"{TRAJECTORIES}")
        for name in ("duration_s", "measurement_period_s", "log_period_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"Ch5TrackingConfig.{name} = {getattr(self, name)!r}: must be > 0")
        if not self.controller_period_s >= 0:
            raise ValueError(f"Ch5TrackingConfig.controller_period_s = {self.controller_period_s!r}: "
                             "must be >= 0 (0 = continuous)")


def make_reference(name: str):
    """The chapter's references (see :data:`TRAJECTORIES`)."""
    if name == "sec_5_5_1":
        return WaypointReference.thesis_sec_5_5_1()
    if name == "sec_5_5_2":
        return WaypointReference.thesis_sec_5_5_2()
    deg = math.radians
    if name == "sec_5_7_1":
        # Fig. 5.12: hover at 1 m, roll 12 deg at 20 s, pitch -12 deg at 25 s, yaw -30 deg at 30 s, then back.
        rpys = [[0, 0, 0], [deg(12), 0, 0], [deg(12), deg(-12), 0], [deg(12), deg(-12), deg(-30)],
                [0, 0, 0]]
        return WaypointReference(np.tile([0.0, 0.0, 1.0], (5, 1)), rpys=rpys, rpy_rate_max=deg(15),
                                 rpy_accel_max=deg(10), dwell=2.0, start_time=2.0)
    if name == "sec_5_7_2":
        # Fig. 5.13: roll 0.2 rad, then x = 1, y = -1 m, then pitch and yaw while flying back (6-DoF).
        points = [[0, 0, 1], [0, 0, 1], [1, -1, 1], [0, 0, 1.5], [0, 0, 1]]
        rpys = [[0, 0, 0], [0.2, 0, 0], [0.2, 0, 0], [0.2, -0.2, -0.52], [0, 0, 0]]
        return WaypointReference(points, rpys=rpys, v_max=0.5, a_max=0.3, rpy_rate_max=deg(15),
                                 rpy_accel_max=deg(10), dwell=2.0, start_time=2.0)
    raise ValueError(f"trajectory = {name!r}: must be one of {TRAJECTORIES}")


def external_wrench_function(steps: typing.Sequence[WrenchStep], reference):
    """t -> [f_W; tau_B] of the steps, evaluated at the reference attitude (for design.required_wrenches)."""
    def wrench(t):
        R = reference.rotation(t)
        rpy = RollPitchYaw(R).vector()
        out = np.zeros(6)
        for s in steps:
            if s.t_start_s <= t < s.t_end_s:
                R_WF = frame_rotation(s.frame, rpy)
                f_W = R_WF.multiply(np.asarray(s.force_N, float))
                tau_W = R_WF.multiply(np.asarray(s.torque_Nm, float))
                out[:3] += f_W
                out[3:] += R.inverse().multiply(tau_W) + np.cross(s.point_B_m, R.inverse().multiply(f_W))
        return out
    return wrench


def optimized_vehicle(config: Ch5TrackingConfig, reference):
    """(params, TiltOptimizationResult): least-effort configuration-(b) tilts for the run, u bounds enforced."""
    base = config.vehicle.base_params()
    t = np.arange(0.0, config.duration_s + 1e-9, config.vehicle.optimizer_sample_period_s)
    # Sample just inside every disturbance window too, so that each window is seen by the constraints.
    edges = [s.t_start_s for s in config.disturbances] + [min(s.t_end_s, config.duration_s) - 1e-6
                                                          for s in config.disturbances]
    t = np.unique(np.concatenate([t, [e for e in edges if 0 <= e <= config.duration_s]]))
    samples = design.required_wrenches(base, reference, t,
                                       external_wrench_function(config.disturbances, reference))
    hover_share = base.weight_N / sum(r.k_f for r in base.rotors)
    result = design.optimize_tilts(base, samples, design.SignPattern.configuration_b(),
                                   u_lower=config.vehicle.optimizer_margin * hover_share)
    if not result.feasible:
        raise ValueError(f"trajectory {config.trajectory}: no configuration-(b) tilts keep every rotor "
                         f"command in bounds: {result.message}")
    return design.with_pattern(base, result.alpha_rad, result.beta_rad, result.pattern), result


# --------------------------------------------------------------------------------------------------
# Error measures
# --------------------------------------------------------------------------------------------------
def reference_samples(reference, t):
    """(p_d (N, 3), rpy_d ZYX (N, 3), defining Euler angles (N, 3)) of a reference at times t."""
    p = np.array([reference.position(tk)[0] for tk in t])
    att = np.array([reference.attitude(tk)[0] for tk in t])
    euler = np.array([reference.euler_angles(tk)[0] for tk in t])
    return p, att, euler


def orientation_errors(rpy, rpy_d) -> np.ndarray:
    """Rotation angle [rad] of R_d^T R per row, accurate for tiny angles (from |vee(skew)| and the trace)."""
    out = np.empty(len(rpy))
    for k, (a, b) in enumerate(zip(rpy, rpy_d)):
        M = RollPitchYaw(b).ToRotationMatrix().matrix().T @ RollPitchYaw(a).ToRotationMatrix().matrix()
        s = 0.5 * np.linalg.norm([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
        out[k] = math.atan2(s, 0.5 * (np.trace(M) - 1.0))
    return out


def euler_angles_in_order(rpy, order: str) -> np.ndarray:
    """Rows of ZYX rpy -> the angles of the same rotation in ``order`` ("ZYX" or "XYZ").

    ``R = Rx(a) Ry(b) Rz(c)`` iff ``R^T = Rz(-c) Ry(-b) Rx(-a)``, so XYZ angles are minus the RollPitchYaw
    of R^T.
    """
    if order == "ZYX":
        return np.asarray(rpy)
    if order != "XYZ":
        raise ValueError(f"order = {order!r}: 'ZYX' or 'XYZ'")
    return np.array([-RollPitchYaw(RollPitchYaw(r).ToRotationMatrix().inverse()).vector() for r in rpy])


# --------------------------------------------------------------------------------------------------
# ch5_tracking
# --------------------------------------------------------------------------------------------------
def run_tracking(config: Ch5TrackingConfig, meshcat=None) -> ScenarioResult:
    reference = make_reference(config.trajectory)
    metrics = {}
    if config.vehicle.tilt_source == "optimized":
        params, opt = optimized_vehicle(config, reference)
        metrics["optimization_wall_time_s"] = opt.wall_time_s
    else:
        params = config.vehicle.base_params()
    metrics["alpha_rad"] = abs(params.rotors[0].alpha_rad)
    metrics["beta_rad"] = abs(params.rotors[0].beta_rad)
    metrics["thesis_alpha_rad"] = math.radians(config.vehicle.alpha_deg)
    metrics["thesis_beta_rad"] = math.radians(config.vehicle.beta_deg)

    builder = DiagramBuilder()
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=1, name="hexarotor")
    source = builder.AddNamedSystem("reference", ReferenceSource(reference))
    controller = builder.AddNamedSystem("controller", FeedbackLinearizationController(
        params, config.gains, period_s=config.controller_period_s))
    allocation = builder.AddNamedSystem("allocation", RotorAllocation(params))
    schedule = builder.AddNamedSystem("disturbance", ExternalWrenchSchedule(vehicle.body.index(),
                                                                            config.disturbances))
    noisy = any(getattr(config.noise, f) > 0 for f in ("position_m", "attitude_rad", "velocity_mps",
                                                       "angular_velocity_radps"))
    if noisy:
        sensor = builder.AddNamedSystem("measurement", StateMeasurement(config.measurement_period_s,
                                                                        config.noise))
        builder.Connect(vehicle.state_output, sensor.x_input)
        builder.Connect(sensor.x_measured_output, controller.x_input)
    else:
        builder.Connect(vehicle.state_output, controller.x_input)
    builder.Connect(source.GetOutputPort("position_reference"), controller.position_reference_input)
    builder.Connect(source.GetOutputPort("attitude_reference"), controller.attitude_reference_input)
    builder.Connect(controller.wrench_cmd_output, allocation.wrench_cmd_input)
    builder.Connect(allocation.rotor_command_output, vehicle.rotor_command_input)
    # The schedule only needs the attitude for body-frame wrenches: a 1 kHz sample of it keeps the state
    # adapter out of every integrator stage (direction error ~ |w| 1 ms, below 1e-4 rad here).
    attitude_sample = builder.AddNamedSystem("disturbance_attitude_sample", StateMeasurement(1e-3))
    builder.Connect(vehicle.state_output, attitude_sample.x_input)
    builder.Connect(attitude_sample.x_measured_output, schedule.x_input)
    builder.Connect(schedule.spatial_forces_output, vehicle.external_force_inputs[0])
    n = params.num_rotors
    specs = {
        "x": log_port(builder, vehicle.state_output, labels=STATE_LABELS, unit="SI",
                      period_s=config.log_period_s),
        "rotor_command": log_port(builder, allocation.rotor_command_output,
                                  labels=[f"u{i + 1}" for i in range(n)], unit="(rad/s)^2",
                                  period_s=config.log_period_s),
        "saturation": log_port(builder, allocation.saturation_output,
                               labels=[f"sat{i + 1}" for i in range(n)], unit="-",
                               period_s=config.log_period_s),
        "wrench_true": log_port(builder, schedule.wrench_true_output,
                                labels=("fx_W", "fy_W", "fz_W", "tx_B", "ty_B", "tz_B"), unit="N, N m",
                                period_s=config.log_period_s),
    }
    visualizers = []
    if meshcat is not None:
        visualizers.append(AddMeshcatVisualizer(builder, vehicle.scene_graph, meshcat, prefix="hexarotor"))
    diagram = builder.Build()
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = reference.position(0.0)[0]
    x0[RPY] = reference.attitude(0.0)[0]

    sim = simulate(diagram, duration_s=config.duration_s, simulator_config=config.simulator_config,
                   initialize=lambda c: vehicle.set_thesis_state(c, x0), visualizers=visualizers,
                   label=config.trajectory)
    logs = collect_logs(specs, sim.simulator.get_context())
    metrics["real_time_factor"] = sim.real_time_factor
    metrics.update(_tracking_metrics(config, reference, logs))
    return ScenarioResult(name="ch5_tracking", metrics=metrics, logs=logs,
                          figures=_tracking_figures(config, reference, logs))


def _tracking_metrics(config, reference, logs) -> dict:
    t = logs["x"].t
    x = logs["x"].values
    p_d, rpy_d, euler_d = reference_samples(reference, t)
    e_p = np.linalg.norm(x[:, P_W] - p_d, axis=1)
    e_R = orientation_errors(x[:, RPY], rpy_d)
    t_free = min([s.t_start_s for s in config.disturbances], default=math.inf)
    free = t < t_free
    last = t >= t[-1] - 1.0
    logs["position_error"] = dataclasses.replace(logs["x"], values=(x[:, P_W] - p_d),
                                                 labels=("e_x", "e_y", "e_z"), unit="m")
    logs["orientation_error"] = dataclasses.replace(logs["x"], values=e_R[:, None], labels=("angle",),
                                                    unit="rad")
    logs["reference_euler"] = dataclasses.replace(logs["x"], values=euler_d, labels=("phi_d", "theta_d",
                                                                                     "psi_d"), unit="rad")
    m = {
        "max_position_error_m": float(e_p.max()),
        "max_orientation_error_rad": float(e_R.max()),
        "max_position_error_m_free": float(e_p[free].max()),
        "max_orientation_error_rad_free": float(e_R[free].max()),
        "rms_position_error_m": float(np.sqrt(np.mean(e_p ** 2))),
        "rms_orientation_error_rad": float(np.sqrt(np.mean(e_R ** 2))),
        "final_position_error_m": float(e_p[last].max()),
        "final_orientation_error_rad": float(e_R[last].max()),
    }
    u = logs["rotor_command"].values
    m["rotor_command_min"] = float(u.min())
    m["rotor_command_max"] = float(u.max())
    m["saturated_fraction"] = float(np.mean(np.any(logs["saturation"].values != 0, axis=1)))
    u_max = config.vehicle.physical_u_max()
    m["rotor_command_max_over_u_max"] = float(u.max() / u_max)
    m["above_u_max_duration_s"] = float(np.sum(np.any(u > u_max, axis=1)) * config.log_period_s)
    negative = u < 0
    if np.any(negative):
        k, i = np.unravel_index(np.argmin(u), u.shape)
        times = t[np.any(negative, axis=1)]
        m["negative_command_min"] = float(u[k, i])
        m["negative_command_rotor"] = float(i + 1)
        m["negative_command_t_min_s"] = float(t[k])
        m["negative_command_t_first_s"] = float(times[0])
        m["negative_command_t_last_s"] = float(times[-1])
        m["negative_command_duration_s"] = float(np.sum(np.any(negative, axis=1)) * config.log_period_s)
        for r in np.flatnonzero(negative.any(axis=0)):
            m[f"negative_command_min_rotor{r + 1}"] = float(u[:, r].min())
    return m


def _tracking_figures(config, reference, logs) -> dict:
    t = logs["x"].t
    x = logs["x"].values
    order = reference.euler_order
    euler = euler_angles_in_order(x[:, RPY], order)
    p_d = np.array([reference.position(tk)[0] for tk in t])
    fig, axes = figure(4, 1, title=f"{config.trajectory}: tracking (cf. Fig. 5.9 / 5.10 / 5.12 / 5.13)")
    plot_series(axes[0, 0], t, x[:, P_W], labels=["x", "y", "z"], ylabel="p [m]")
    plot_series(axes[0, 0], t, p_d, labels=["x_d", "y_d", "z_d"], ylabel="p [m]", styles=["--"] * 3)
    plot_series(axes[1, 0], t, np.rad2deg(euler), labels=[f"roll ({order})", "pitch", "yaw"],
                ylabel="angles [deg]")
    plot_series(axes[1, 0], t, np.rad2deg(logs["reference_euler"].values),
                labels=["roll_d", "pitch_d", "yaw_d"], ylabel="angles [deg]", styles=["--"] * 3)
    plot_series(axes[2, 0], t, logs["position_error"].values, labels=["e_x", "e_y", "e_z"],
                ylabel="e_p [m]")
    plot_series(axes[3, 0], t, logs["orientation_error"].values, labels=["angle(R_d^T R)"],
                ylabel="e_R [rad]")
    fig2, axes2 = figure(3, 1, title=f"{config.trajectory}: rotor commands and disturbance (cf. Fig. 5.14)")
    u = logs["rotor_command"]
    plot_series(axes2[0, 0], t, u.values, labels=list(u.labels), ylabel="u = omega^2 [(rad/s)^2]")
    axes2[0, 0].axhline(0.0, color="k", lw=0.8)
    w = logs["wrench_true"].values
    plot_series(axes2[1, 0], t, w[:, :3], labels=["f_x", "f_y", "f_z"], ylabel="f_ext (W) [N]")
    plot_series(axes2[2, 0], t, w[:, 3:], labels=["tau_x", "tau_y", "tau_z"], ylabel="tau_ext (B) [N m]")
    return {f"{config.trajectory}_tracking": fig, f"{config.trajectory}_rotors": fig2}


# --------------------------------------------------------------------------------------------------
# ch5_tilt_sweep
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Ch5TiltSweepConfig:
    """Settings of the ``ch5_tilt_sweep`` builder (sec 5.4.2, Figs. 5.6-5.8, table 5.1).

    Args:
        vehicle: the vehicle (its tilts are ignored; ``sec_5_5`` by default).
        max_amplitude_deg: largest roll = pitch amplitude of the Fig. 5.7 sweep [deg] (six steps from 0).
        num_steps: number of amplitudes (>= 2).
        sinusoid_period_s: period of the roll/pitch sinusoid [s] (not given by the thesis).
        sweep_samples: time samples of one period in the objective (>= 5).
        ranking_samples: time samples of the 5.5.1 trajectory (>= 5).
        grid_size: points per axis of the maps (>= 5).
    """

    vehicle: Ch5VehicleConfig = dataclasses.field(default_factory=Ch5VehicleConfig)
    max_amplitude_deg: float = 22.5
    num_steps: int = 6
    sinusoid_period_s: float = 5.0
    sweep_samples: int = 41
    ranking_samples: int = 60
    grid_size: int = 41

    def __post_init__(self):
        if not 0 < self.max_amplitude_deg < 90:
            raise ValueError(f"Ch5TiltSweepConfig.max_amplitude_deg = {self.max_amplitude_deg!r}: must lie in "
                             "(0, 90)")
        if not self.sinusoid_period_s > 0:
            raise ValueError(f"Ch5TiltSweepConfig.sinusoid_period_s = {self.sinusoid_period_s!r}: must be > 0")
        for name, low in (("num_steps", 2), ("sweep_samples", 5), ("ranking_samples", 5), ("grid_size", 5)):
            if not getattr(self, name) >= low:
                raise ValueError(f"Ch5TiltSweepConfig.{name} = {getattr(self, name)!r}: must be >= {low}")


def sweep_amplitudes_rad(config: Ch5TiltSweepConfig) -> np.ndarray:
    """Fig. 5.7: amplitudes 0 .. max in ``num_steps`` equal steps [rad]."""
    return np.linspace(0.0, math.radians(config.max_amplitude_deg), config.num_steps)


def run_tilt_sweep(config: Ch5TiltSweepConfig, meshcat=None) -> ScenarioResult:
    base = config.vehicle.base_params()
    pattern_b = design.SignPattern.configuration_b()
    metrics = {}
    # Table 5.1: rank the symmetric sign patterns on the 5.5.1 trajectory.
    ref551 = WaypointReference.thesis_sec_5_5_1()
    samples551 = design.required_wrenches(base, ref551, np.linspace(0.0, ref551.end_time,
                                                                    config.ranking_samples))
    ranking = design.rank_sign_patterns(base, samples551)
    best = next(r for r in ranking if r.feasible)
    for r in ranking:
        metrics[f"feasible_{r.pattern.name}"] = float(r.feasible)
        if r.feasible:
            metrics[f"objective_{r.pattern.name}"] = r.objective
            metrics[f"alpha_star_rad_{r.pattern.name}"] = r.alpha_rad
            metrics[f"beta_star_rad_{r.pattern.name}"] = r.beta_rad
    result_b = next(r for r in ranking if r.pattern == pattern_b)
    metrics["best_pattern_alternating"] = float(result_b.feasible
                                                and result_b.objective <= 1.01 * best.objective)
    metrics["best_pattern_rank_alternating"] = float(ranking.index(result_b) + 1)
    ipopt_b = design.optimize_tilts(base, samples551, pattern_b, solver="ipopt")
    metrics["snopt_alpha_rad_551"], metrics["snopt_beta_rad_551"] = result_b.alpha_rad, result_b.beta_rad
    metrics["ipopt_alpha_rad_551"], metrics["ipopt_beta_rad_551"] = ipopt_b.alpha_rad, ipopt_b.beta_rad
    metrics["optimization_wall_time_s"] = result_b.wall_time_s

    # Fig. 5.7: roll = pitch sinusoids of growing amplitude.
    amplitudes = sweep_amplitudes_rad(config)
    t = np.linspace(0.0, config.sinusoid_period_s, config.sweep_samples)
    stars = []
    for k, A in enumerate(amplitudes, start=1):
        ref = design.RollPitchSinusoidReference(float(A), config.sinusoid_period_s)
        r = design.optimize_tilts(base, design.required_wrenches(base, ref, t), pattern_b)
        metrics[f"alpha_star_rad_step{k}"] = r.alpha_rad
        metrics[f"beta_star_rad_step{k}"] = r.beta_rad
        metrics[f"amplitude_rad_step{k}"] = float(A)
        stars.append((r.alpha_rad, r.beta_rad))
    last = design.required_wrenches(base, design.RollPitchSinusoidReference(float(amplitudes[-1]),
                                                                           config.sinusoid_period_s), t)
    grid = np.linspace(design.TILT_MARGIN_RAD, math.pi / 2 - design.TILT_MARGIN_RAD, config.grid_size)
    det, cond = design.determinant_map(base, pattern_b, grid, grid)
    obj, feasible = design.objective_landscape(base, last, pattern_b, grid, grid)
    metrics["min_abs_det_on_grid"] = float(np.abs(det).min())
    return ScenarioResult(name="ch5_tilt_sweep", metrics=metrics, logs={},
                          figures=_sweep_figures(config, grid, det, cond, obj, feasible, amplitudes,
                                                 np.array(stars), ranking))


def _sweep_figures(config, grid, det, cond, obj, feasible, amplitudes, stars, ranking) -> dict:
    import matplotlib.pyplot as plt
    figs = {}
    deg = np.rad2deg(grid)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    im = axes[0].contourf(deg, deg, det.T, 30, cmap="RdBu_r")
    axes[0].contour(deg, deg, det.T, levels=[0.0], colors="k")
    fig.colorbar(im, ax=axes[0], label="det Jbar")
    im = axes[1].contourf(deg, deg, np.log10(np.minimum(cond, 1e6)).T, 30)
    fig.colorbar(im, ax=axes[1], label="log10 cond(Jbar)")
    for ax, title in zip(axes, ("det Jbar (Fig. 5.6), configuration (b)", "condition number")):
        ax.set_xlabel("alpha_h [deg]")
        ax.set_ylabel("beta_h [deg]")
        ax.set_title(title)
        ax.plot([], [], "k-", label="det = 0")
        ax.legend(loc="upper right", fontsize="small")
    figs["fig_5_6_determinant"] = fig

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    t = np.linspace(0, config.sinusoid_period_s, 200)
    for A in amplitudes:
        axes[0].plot(t, np.rad2deg(A * np.sin(2 * np.pi * t / config.sinusoid_period_s)),
                     label=f"{np.rad2deg(A):.1f} deg")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("roll = pitch [deg]")
    axes[0].set_title("Fig. 5.7(a): desired roll and pitch")
    axes[0].legend(fontsize="small")
    axes[1].plot(np.rad2deg(amplitudes), stars[:, 0], "o-", label="alpha_h*")
    axes[1].plot(np.rad2deg(amplitudes), stars[:, 1], "s-", label="beta_h*")
    axes[1].set_xlabel("amplitude [deg]")
    axes[1].set_ylabel("optimal tilt [rad]")
    axes[1].set_title("Fig. 5.7(b): optimal tilts")
    axes[1].legend()
    figs["fig_5_7_sweep"] = fig

    fig, ax = plt.subplots(figsize=(6.5, 5))
    masked = np.where(feasible, np.log10(obj), np.nan)
    im = ax.contourf(deg, deg, masked.T, 40)
    fig.colorbar(im, ax=ax, label="log10 int ||u|| dt [(rad/s)^2 s] (white: some u < 0)")
    ax.plot(np.rad2deg(stars[-1, 0]), np.rad2deg(stars[-1, 1]), "o", mfc="none", mec="r", ms=12,
            label="optimum")
    ax.set_xlabel("alpha_h [deg]")
    ax.set_ylabel("beta_h [deg]")
    ax.set_title(f"Fig. 5.8: objective, amplitude {config.max_amplitude_deg} deg")
    ax.legend()
    figs["fig_5_8_landscape"] = fig

    fig, ax = plt.subplots(figsize=(9, 4))
    names = [r.pattern.name for r in ranking]
    values = [r.objective if r.feasible else np.nan for r in ranking]
    ax.bar(range(len(names)), values, color=["tab:red" if r.pattern == design.SignPattern.configuration_b()
                                             else "tab:blue" for r in ranking], label="feasible")
    for i, r in enumerate(ranking):
        if not r.feasible:
            ax.text(i, 0, "infeasible", rotation=90, ha="center", va="bottom", fontsize="small")
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=60, fontsize="small")
    ax.set_ylabel("min int ||u|| dt [(rad/s)^2 s]")
    ax.set_title("Table 5.1: sign patterns on the 5.5.1 trajectory (red: configuration (b))")
    ax.legend()
    figs["table_5_1_ranking"] = fig
    return figs


BUILDERS = {
    "ch5_tracking": Builder(Ch5TrackingConfig, run_tracking,
                            "Tilted-propeller hexarotor under exact feedback linearisation (sec 5.5, 5.7)"),
    "ch5_tilt_sweep": Builder(Ch5TiltSweepConfig, run_tilt_sweep,
                              "Tilt-angle design study: det map, sign patterns, Fig. 5.7 sweep (sec 5.4)"),
}
