"""Chapter 4 scenarios: the adaptive super-twisting controller (ASTC) on the table-4.1 quadrotor.

Builders (see ``scenarios/ch4.yaml``):

* ``ch4_astc``: one closed-loop run of the ASTC (sec 4.4.2): a sinusoid in X and Y (about +-20 deg of
  roll and pitch), an initial position error, force steps applied and removed at different times, the
  controller's mass and inertia off by a fraction, Gaussian noise on p, p', p'' and omega_B.
* ``ch4_astc_vs_stc``: the same run with the ASTC and with the standard STC (adaptation off, fixed gains
  [20, 20, 20, 2], sec 4.4.3); every metric appears twice, suffixed ``_astc`` and ``_stc``.

Diagram: ReferenceSource -> AdaptiveSuperTwistingController -> RotorAllocation (true b, d, l: the thesis
treats them as known) -> plant; AdditiveNoise on the state (p, p', omega_B) and on p'' (the plant's
generalized acceleration), redrawn every T_e, feeds the controller with no sample of delay;
ExternalWrenchSchedule applies the force steps (world frame).

Metrics (window W = [transient_s, duration_s], the run after the initial transient; errors from the true
plant state against the reference, sampled every ``log_period_s``):

* ``rms_position_error_m``: sqrt(mean over W of |p - p_d|^2).
* ``max_position_error_m``: max over W of |p - p_d|.
* ``yaw_rms_error_rad``: sqrt(mean over W of wrap(psi - psi_d)^2).
* ``chattering_index`` [1/s]: total variation per second over W of the commanded thrust and torques,
  each normalised and summed: ``TV(rho)/(m g) + TV(tau_x)/tau_xy_max + TV(tau_y)/tau_xy_max +
  TV(tau_z)/tau_z_max``, TV = sum of |u_{k+1} - u_k| over the controller samples (logged at T_e) divided
  by the window's length; m g is the plant's hover thrust, tau_xy_max = k_f l u_max (one rotor at its
  bound, the opposite at 0) and tau_z_max = 2 k_m u_max the torque ranges of the rotor bounds.
* ``alpha_peak_<axis>`` (x, y, z, psi): max of the super-twisting gain alpha over W;
  ``alpha_baseline_<axis>``: its median over [transient_s, first force step) (the noise-driven level).
* ``max_tilt_deg``: max over W of |roll| and |pitch| (the thesis' trajectory reaches about 20 deg).
* ``position_error_hf_rms_m``: RMS over W of the norm of the high-frequency part of e_p = p - p_d (the
  "noisy tracking" of sec 4.4.3): e_p sampled every T_e minus its Savitzky-Golay smoothing (least-squares
  quadratic over a centred window of ``HF_WINDOW_S`` = 50 ms, 51 samples; the smoothing's gain is 0.98
  at 10 Hz, 0.5 at 25 Hz and below 0.21 in magnitude from 30 Hz up). The motion (the sinusoid, the
  force-step responses, below a few Hz) is removed; what the chattering leaves in the position above
  about 30 Hz remains (:func:`high_frequency_part`). The window drops the half-span at each end of W.
* ``real_time_factor``: simulated over wall-clock time.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.astc import AdaptiveSuperTwistingController, AstcParams, wrap_angle
from drake_hri.disturbances import ExternalWrenchSchedule, WrenchStep
from drake_hri.geometry import hover_command
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE
from drake_hri.scenarios import (Builder, ScenarioResult, collect_logs, default_simulator_config, log_port,
                                 simulate)
from drake_hri.sensors import AdditiveNoise, MeasurementNoise
from drake_hri.trajectories import HoverReference, ReferenceSource, SinusoidReference
from drake_hri.viz import AXIS_COLORS, AddMeshcatVisualizer, figure, plot_series

STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")
CHANNELS = ("x", "y", "z", "psi")
#: Span of the centred smoothing window that defines the high-frequency part of e_p [s].
HF_WINDOW_S = 0.05
REFERENCE_KINDS = ("sinusoid", "hover")


def _default_force_steps():
    """Sec 4.4.2: f_x = 2 N, f_y = 3 N, f_z = 1 N (world frame), applied and removed at different times."""
    return [WrenchStep(t_start_s=8.0, t_end_s=16.0, force_N=[2.0, 0.0, 0.0]),
            WrenchStep(t_start_s=10.0, t_end_s=18.0, force_N=[0.0, 3.0, 0.0]),
            WrenchStep(t_start_s=12.0, t_end_s=20.0, force_N=[0.0, 0.0, 1.0])]


@dataclasses.dataclass
class Ch4ReferenceConfig:
    """The desired trajectory: a ramped-in sinusoid (sec 4.4.2) or a hover.

    Args:
        kind: "sinusoid" (:class:`SinusoidReference`, continuous up to snap) or "hover" (at ``offset_m``,
            yaw ``yaw_offset_rad``).
        amplitude_m, frequency_radps, phase_rad, offset_m: per axis (3) in W [m, rad/s, rad, m]. The
            default A = 1 m at 1.9 rad/s in X and Y (90 deg apart) needs A w^2 = 3.6 m/s^2 of horizontal
            acceleration, i.e. atan(3.6 / 9.81) = 20 deg of tilt.
        yaw_amplitude_rad, yaw_frequency_radps, yaw_offset_rad: yaw sinusoid [rad, rad/s, rad].
        ramp_time_s: smooth ramp-in from rest [s] (>= 0).
    """

    kind: str = "sinusoid"
    amplitude_m: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0, 1.0, 0.0])
    frequency_radps: typing.List[float] = dataclasses.field(default_factory=lambda: [1.9, 1.9, 0.0])
    phase_rad: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, math.pi / 2, 0.0])
    offset_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    yaw_amplitude_rad: float = 0.3
    yaw_frequency_radps: float = 0.5
    yaw_offset_rad: float = 0.0
    ramp_time_s: float = 4.0

    def build(self):
        if self.kind not in REFERENCE_KINDS:
            raise ValueError(f"Ch4ReferenceConfig.kind = {self.kind!r}: must be one of {REFERENCE_KINDS}")
        if self.kind == "hover":
            return HoverReference(self.offset_m, yaw=self.yaw_offset_rad)
        return SinusoidReference(self.amplitude_m, self.frequency_radps, self.phase_rad, self.offset_m,
                                 yaw_amplitude=self.yaw_amplitude_rad,
                                 yaw_frequency=self.yaw_frequency_radps, yaw_offset=self.yaw_offset_rad,
                                 ramp_time=self.ramp_time_s)


def _default_noise():
    """Noise on p, p', omega_B (sec 4.4.1; the thesis gives no levels): 0.2 mm and 0.5 mm/s, gyro 1e-3 rad/s
    (with ``acceleration_noise_mps2`` = 2e-3 m/s^2); attitude noise-free (the thesis lists none).

    These are the levels of a filtered state estimate (motion capture fused with the IMU), not of raw
    sensors: 0.2 mm is a good motion-capture position and 1e-3 rad/s a MEMS gyro behind a ~100 Hz low-pass,
    but velocity and acceleration at 1 kHz are ~10x lower than differentiated motion capture (5-10 mm/s) or
    a raw accelerometer (0.02-0.1 m/s^2). They cannot be raised to raw levels without losing the thesis'
    chattering claim: the ASTC's gain rests where mu = 4 alpha T_e (4.28) equals the median of the
    sigma noise, alpha ~ 0.67 std(l1 n_p + l2 n_v + l3 n_a + g n_gyro) / (4 T_e), i.e. 3.3 here but 23 at
    0.5 mm, 5 mm/s, 2e-3 rad/s, 0.02 m/s^2, above the STC's 20, and the ASTC then chatters as much as the
    STC (ratio 0.9; measured sweep in docs/deviations.md, chapter 4)."""
    return MeasurementNoise(position_m=2e-4, attitude_rad=0.0, velocity_mps=5e-4,
                            angular_velocity_radps=1e-3, seed=4)


@dataclasses.dataclass
class Ch4Config:
    """Settings of the chapter-4 scenarios (table 4.1 and sec 4.4).

    Args:
        duration_s: simulated time [s].
        vehicle_preset: MultirotorParams preset of the plant (table 4.1).
        model_mass_error, model_inertia_error: the controller's m and I_B are the plant's times
            (1 + error) (sec 4.4.2: 10 %); each in (-1, 1).
        initial_position_error_m: p(0) - p_d(0) [m, W] (sec 4.4.2: [0, 0, 1]); the vehicle starts at rest,
            level, at the reference yaw.
        reference: the desired trajectory.
        force_steps: external force steps (sec 4.4.2).
        noise: Gaussian noise on the thesis state (p, p', omega_B; seeded; levels: see ``_default_noise``).
        acceleration_noise_mps2: standard deviation of the noise on p'' [m/s^2] (seed: noise.seed + 1).
        rotor_time_constant_s: first-order motor lag of the plant's rotors [s] (0: instantaneous, as the
            controller's model assumes); a robustness option, see docs/deviations.md.
        astc: controller parameters (table 4.1).
        stc_alpha: the standard STC's fixed gains (sec 4.4.3: [20, 20, 20, 2]).
        transient_s: start of the metrics window [s] (the initial error has decayed by then).
        log_period_s: sampling period of the logs [s] (the commanded wrench is logged every T_e).
        simulator_config: Drake SimulatorConfig (error-controlled RK3; max step = T_e).
    """

    duration_s: float = 30.0
    vehicle_preset: str = "thesis_table_4_1"
    model_mass_error: float = 0.1
    model_inertia_error: float = 0.1
    initial_position_error_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    reference: Ch4ReferenceConfig = dataclasses.field(default_factory=Ch4ReferenceConfig)
    force_steps: typing.List[WrenchStep] = dataclasses.field(default_factory=_default_force_steps)
    noise: MeasurementNoise = dataclasses.field(default_factory=_default_noise)
    acceleration_noise_mps2: float = 2e-3
    rotor_time_constant_s: float = 0.0
    astc: AstcParams = dataclasses.field(default_factory=AstcParams)
    stc_alpha: typing.List[float] = dataclasses.field(default_factory=lambda: [20.0, 20.0, 20.0, 2.0])
    transient_s: float = 6.0
    log_period_s: float = 0.01
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=default_simulator_config)

    def validate(self):
        for name in ("model_mass_error", "model_inertia_error"):
            value = getattr(self, name)
            if not (math.isfinite(value) and -1.0 < value < 1.0):
                raise ValueError(f"Ch4Config.{name} = {value!r}: must lie in (-1, 1)")
        if not 0.0 <= self.transient_s < self.duration_s:
            raise ValueError(f"Ch4Config.transient_s = {self.transient_s!r}: must lie in [0, duration_s = "
                             f"{self.duration_s!r})")
        if len(self.initial_position_error_m) != 3:
            raise ValueError(f"Ch4Config.initial_position_error_m = {self.initial_position_error_m!r}: "
                             "needs 3 entries")
        if len(self.stc_alpha) != 4:
            raise ValueError(f"Ch4Config.stc_alpha = {self.stc_alpha!r}: needs 4 entries (x, y, z, psi)")

    def plant_params(self) -> MultirotorParams:
        return MultirotorParams.preset(self.vehicle_preset)

    def model_params(self) -> MultirotorParams:
        """The controller's model: the plant's m and I_B scaled by (1 + error) (4.22)."""
        plant = self.plant_params()
        return dataclasses.replace(
            plant, name=f"{plant.name}_model", mass_kg=plant.mass_kg * (1.0 + self.model_mass_error),
            inertia_kgm2=tuple(v * (1.0 + self.model_inertia_error) for v in plant.inertia_kgm2))

    def stc_params(self) -> AstcParams:
        """The standard STC: the ASTC's surfaces, adaptation off, alpha fixed to ``stc_alpha``."""
        st = dataclasses.replace(self.astc.super_twisting, adaptive=False,
                                 alpha_initial=tuple(self.stc_alpha))
        return dataclasses.replace(self.astc, super_twisting=st)


@dataclasses.dataclass
class ClosedLoopRun:
    """Logs and metrics of one closed-loop run."""

    logs: dict
    metrics: dict
    real_time_factor: float


def simulate_closed_loop(config: Ch4Config, controller_params: AstcParams, meshcat=None,
                         label: str = "astc") -> ClosedLoopRun:
    """Builds the chapter-4 diagram with ``controller_params``, simulates it and evaluates the metrics."""
    config.validate()
    plant_params = config.plant_params()
    T_e = controller_params.sampling_time_s
    reference = config.reference.build()
    builder = DiagramBuilder()
    quad = AddMultirotor(builder, plant_params, num_external_force_inputs=1, name="quadrotor",
                         rotor_time_constant_s=config.rotor_time_constant_s)
    source = builder.AddNamedSystem("reference", ReferenceSource(reference))
    state_meas = builder.AddNamedSystem(
        "state_measurement", AdditiveNoise(config.noise.std_vector(), T_e, seed=config.noise.seed))
    # a_WB_W is rows 3..5 of the free body's generalized acceleration [alpha_WB_W; a_WB_W].
    select_a_W = builder.AddNamedSystem("select_a_W", MatrixGain(np.hstack([np.zeros((3, 3)), np.eye(3)])))
    accel_meas = builder.AddNamedSystem(
        "acceleration_measurement",
        AdditiveNoise(np.full(3, config.acceleration_noise_mps2), T_e, seed=config.noise.seed + 1))
    ctrl = builder.AddNamedSystem(
        "controller", AdaptiveSuperTwistingController(config.model_params(), controller_params))
    alloc = builder.AddNamedSystem("allocation", RotorAllocation(plant_params))
    disturbance = builder.AddNamedSystem(
        "force_steps", ExternalWrenchSchedule(quad.body.index(), config.force_steps))

    builder.Connect(quad.state_output, state_meas.u_input)
    builder.Connect(quad.plant.get_generalized_acceleration_output_port(), select_a_W.get_input_port())
    builder.Connect(select_a_W.get_output_port(), accel_meas.u_input)
    builder.Connect(state_meas.y_output, ctrl.x_measured_input)
    builder.Connect(accel_meas.y_output, ctrl.pddot_input)
    builder.Connect(source.GetOutputPort("position_reference"), ctrl.position_reference_input)
    builder.Connect(source.GetOutputPort("attitude_reference"), ctrl.attitude_reference_input)
    builder.Connect(ctrl.wrench_cmd_output, alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, quad.rotor_command_input)
    builder.Connect(quad.state_output, disturbance.x_input)
    builder.Connect(disturbance.spatial_forces_output, quad.external_force_inputs[0])

    period = config.log_period_s
    specs = {
        "x": log_port(builder, quad.state_output, labels=STATE_LABELS, unit="SI", period_s=period),
        "position_reference": log_port(
            builder, source.GetOutputPort("position_reference"), unit="m, s",
            labels=[f"{d}{a}_d" for d in ("", "v", "a", "j", "s") for a in "xyz"], period_s=period),
        "attitude_reference": log_port(
            builder, source.GetOutputPort("attitude_reference"), unit="rad, s",
            labels=[f"{d}{a}_d" for d in ("", "rate_", "acc_", "w_", "wdot_") for a in ("roll", "pitch", "yaw")],
            period_s=period),
        # p and p_d at every controller sample, for the high-frequency part of e_p.
        "x_fast": log_port(builder, quad.state_output, labels=STATE_LABELS, unit="SI", period_s=T_e),
        "position_reference_fast": log_port(
            builder, source.GetOutputPort("position_reference"), unit="m, s",
            labels=[f"{d}{a}_d" for d in ("", "v", "a", "j", "s") for a in "xyz"], period_s=T_e),
        "wrench_cmd": log_port(builder, ctrl.wrench_cmd_output, labels=("rho", "tau_x", "tau_y", "tau_z"),
                               unit="N, N m", period_s=T_e),
        "sigma": log_port(builder, ctrl.sigma_output, labels=[f"sigma_{c}" for c in CHANNELS],
                          unit="m/s^3, rad/s", period_s=period),
        "alpha": log_port(builder, ctrl.alpha_output, labels=[f"alpha_{c}" for c in CHANNELS], unit="-",
                          period_s=period),
        "u_ff": log_port(builder, ctrl.u_ff_output, labels=("zeta_dot_ff", "tau_x_ff", "tau_y_ff", "tau_z_ff"),
                         unit="N/s, N m", period_s=period),
        "saturation": log_port(builder, alloc.saturation_output,
                               labels=[f"rotor_{i + 1}" for i in range(plant_params.num_rotors)], unit="-",
                               period_s=T_e),
        "f_ext": log_port(builder, disturbance.wrench_true_output,
                          labels=("f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z"), unit="N (W), N m (B)",
                          period_s=period),
    }
    visualizers = []
    if meshcat is not None:
        visualizers.append(AddMeshcatVisualizer(builder, quad.scene_graph, meshcat, prefix=f"ch4_{label}"))
    diagram = builder.Build()

    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = reference.position(0.0)[0] + np.asarray(config.initial_position_error_m, dtype=float)
    x0[RPY][2] = reference.attitude(0.0)[0, 2]

    def initialize(context):
        quad.set_thesis_state(context, x0)
        quad.set_rotor_output(context, hover_command(plant_params))

    sim = simulate(diagram, duration_s=config.duration_s, simulator_config=config.simulator_config,
                   initialize=initialize, visualizers=visualizers, label=f"ch4 {label}")
    logs = collect_logs(specs, sim.simulator.get_context())
    metrics = evaluate_metrics(logs, config, plant_params)
    metrics["real_time_factor"] = sim.real_time_factor
    return ClosedLoopRun(logs=logs, metrics=metrics, real_time_factor=sim.real_time_factor)


def position_error(logs, fast: bool = False) -> np.ndarray:
    """(N, 3) p - p_d [m] at the log samples (``fast``: at every controller sample)."""
    suffix = "_fast" if fast else ""
    return logs["x" + suffix].values[:, P_W] - logs["position_reference" + suffix].values[:, 0:3]


def high_frequency_part(values, span_samples: int) -> np.ndarray:
    """``values`` minus its Savitzky-Golay smoothing (least-squares quadratic over ``span_samples``, odd).

    ``values`` (N, m) are uniformly sampled; the result (N - span + 1, m) is aligned with
    ``values[h:N - h]``, h = span // 2 (no padding at the ends). A quadratic fit is exact for every
    polynomial of degree <= 3 on a symmetric window, so the residual of a slow signal is of order
    h^4 times its fourth derivative, and a component whose period is much shorter than the span passes
    almost whole."""
    if not (isinstance(span_samples, (int, np.integer)) and span_samples >= 5 and span_samples % 2 == 1):
        raise ValueError(f"high_frequency_part span_samples = {span_samples!r}: must be an odd integer >= 5")
    values = np.asarray(values, dtype=float)
    values = values.reshape(len(values), -1)
    if len(values) < span_samples:
        raise ValueError(f"high_frequency_part: {len(values)} samples, fewer than span_samples = "
                         f"{span_samples}")
    h = span_samples // 2
    offsets = np.arange(-h, h + 1, dtype=float)
    kernel = np.linalg.pinv(np.vander(offsets, 3, increasing=True))[0]  # the fit's value at offset 0
    windows = np.lib.stride_tricks.sliding_window_view(values, span_samples, axis=0)  # (N - 2h, m, span)
    return values[h:len(values) - h] - windows @ kernel


def position_error_hf_rms(logs, t0: float, t1: float, period_s: float) -> float:
    """RMS over [t0, t1] of |high-frequency part of e_p| (module doc), e_p sampled every ``period_s``."""
    t = logs["x_fast"].t
    span = 2 * int(round(HF_WINDOW_S / (2.0 * period_s))) + 1
    hf = np.linalg.norm(high_frequency_part(position_error(logs, fast=True), span), axis=1)
    h = span // 2
    t_hf = t[h:len(t) - h]
    inside = (t_hf >= t0) & (t_hf <= t1)
    return float(np.sqrt(np.mean(hf[inside] ** 2)))


def yaw_error(logs) -> np.ndarray:
    """(N,) wrap(psi - psi_d) [rad] at the log samples."""
    return wrap_angle(logs["x"].values[:, RPY][:, 2] - logs["attitude_reference"].values[:, 2])


def chattering_index(wrench_cmd, plant_params: MultirotorParams, t0: float, t1: float) -> float:
    """Normalised total variation per second of [rho, tau_x, tau_y, tau_z] over [t0, t1] (module doc)."""
    w = wrench_cmd.window(t0, t1)
    rotor = plant_params.rotors[0]
    u_max = float(np.max(plant_params.u_max))
    scale = np.array([plant_params.weight_N, rotor.k_f * rotor.arm_length_m * u_max,
                      rotor.k_f * rotor.arm_length_m * u_max, 2.0 * rotor.k_m * u_max])
    tv = np.sum(np.abs(np.diff(w.values, axis=0)), axis=0)
    return float(np.sum(tv / scale) / (w.t[-1] - w.t[0]))


def evaluate_metrics(logs, config: Ch4Config, plant_params: MultirotorParams) -> dict:
    t = logs["x"].t
    mask = (t >= config.transient_s) & (t <= config.duration_s)
    e_p = np.linalg.norm(position_error(logs), axis=1)[mask]
    e_psi = yaw_error(logs)[mask]
    tilt = np.abs(logs["x"].values[mask][:, RPY][:, :2])
    metrics = {
        "rms_position_error_m": float(np.sqrt(np.mean(e_p ** 2))),
        "max_position_error_m": float(np.max(e_p)),
        "yaw_rms_error_rad": float(np.sqrt(np.mean(e_psi ** 2))),
        "chattering_index": chattering_index(logs["wrench_cmd"], plant_params, config.transient_s,
                                             config.duration_s),
        "max_tilt_deg": float(np.degrees(np.max(tilt))),
        "position_error_hf_rms_m": position_error_hf_rms(logs, config.transient_s, config.duration_s,
                                                          config.astc.sampling_time_s),
    }
    alpha = logs["alpha"]
    first_step = min([s.t_start_s for s in config.force_steps], default=config.duration_s)
    quiet = alpha.window(config.transient_s, max(first_step, config.transient_s))
    window = alpha.window(config.transient_s, config.duration_s)
    for k, c in enumerate(CHANNELS):
        metrics[f"alpha_peak_{c}"] = float(np.max(window.values[:, k]))
        metrics[f"alpha_baseline_{c}"] = (float(np.median(quiet.values[:, k])) if len(quiet.t)
                                          else float("nan"))
    return metrics


# --------------------------------------------------------------------------------------------------
# Figures in the style of figs 4.3 to 4.6
# --------------------------------------------------------------------------------------------------
def tracking_figure(logs, title: str):
    """Fig 4.3: p and p_d, psi and psi_d, e_p, e_psi."""
    fig, axes = figure(4, 1, title=title)
    t = logs["x"].t
    x = logs["x"].values
    ref = logs["position_reference"].values
    plot_series(axes[0, 0], t, x[:, P_W], labels=("x", "y", "z"), ylabel="p [m]")
    plot_series(axes[0, 0], t, ref[:, 0:3], labels=("x_d", "y_d", "z_d"), ylabel="p [m]",
                styles=("--", "--", "--"))
    plot_series(axes[1, 0], t, np.column_stack([x[:, 5], logs["attitude_reference"].values[:, 2]]),
                labels=("psi", "psi_d"), ylabel="yaw [rad]", styles=("-", "--"), colors=("tab:red", "k"))
    plot_series(axes[2, 0], t, position_error(logs), labels=("e_x", "e_y", "e_z"), ylabel="e_p [m]")
    plot_series(axes[3, 0], t, yaw_error(logs), labels=("e_psi",), ylabel="e_psi [rad]")
    return fig


def signals_figure(logs, title: str):
    """Fig 4.4: external force, sliding variables, adaptive gains, nominal feedforward."""
    fig, axes = figure(5, 1, title=title)
    colors = AXIS_COLORS[:3] + ("tab:purple",)
    plot_series(axes[0, 0], logs["f_ext"].t, logs["f_ext"].values[:, :3], labels=("f_x", "f_y", "f_z"),
                ylabel="f_ext (W) [N]")
    plot_series(axes[1, 0], logs["sigma"].t, logs["sigma"].values, labels=logs["sigma"].labels,
                ylabel="sigma [m/s^3, rad/s]", colors=colors)
    plot_series(axes[2, 0], logs["alpha"].t, logs["alpha"].values, labels=logs["alpha"].labels,
                ylabel="alpha [-]", colors=colors)
    plot_series(axes[3, 0], logs["u_ff"].t, logs["u_ff"].values[:, :1], labels=("zeta_dot_ff",),
                ylabel="u_ff thrust rate [N/s]")
    plot_series(axes[4, 0], logs["u_ff"].t, logs["u_ff"].values[:, 1:], labels=("tau_x", "tau_y", "tau_z"),
                ylabel="u_ff torque [N m]", colors=colors[1:])
    return fig


def inputs_figure(runs: dict, title: str):
    """Fig 4.5: thrust rho and torques tau_B of each run (one column per controller)."""
    fig, axes = figure(2, len(runs), title=title, width=6.0 * len(runs))
    for j, (name, logs) in enumerate(runs.items()):
        w = logs["wrench_cmd"]
        plot_series(axes[0, j], w.t, w.values[:, :1], labels=(f"rho ({name})",), ylabel="thrust [N]")
        plot_series(axes[1, j], w.t, w.values[:, 1:], labels=("tau_x", "tau_y", "tau_z"),
                    ylabel=f"torque ({name}) [N m]", colors=AXIS_COLORS[1:4])
    return fig


def errors_figure(runs: dict, title: str):
    """Fig 4.6: position error of each run."""
    fig, axes = figure(len(runs), 1, title=title)
    for j, (name, logs) in enumerate(runs.items()):
        plot_series(axes[j, 0], logs["x"].t, position_error(logs), labels=("e_x", "e_y", "e_z"),
                    ylabel=f"e_p {name} [m]")
    return fig


# --------------------------------------------------------------------------------------------------
# Builders
# --------------------------------------------------------------------------------------------------
def run_astc(config: Ch4Config, meshcat=None) -> ScenarioResult:
    run = simulate_closed_loop(config, config.astc, meshcat, label="astc")
    figures = {"tracking": tracking_figure(run.logs, "ASTC tracking (fig 4.3)"),
               "astc_signals": signals_figure(run.logs, "ASTC: f_ext, sigma, alpha, feedforward (fig 4.4)"),
               "inputs": inputs_figure({"ASTC": run.logs}, "ASTC thrust and torques (fig 4.5a)")}
    return ScenarioResult(name="ch4_astc", metrics=run.metrics, logs=run.logs, figures=figures)


def run_astc_vs_stc(config: Ch4Config, meshcat=None) -> ScenarioResult:
    runs = {"astc": simulate_closed_loop(config, config.astc, meshcat, label="astc"),
            "stc": simulate_closed_loop(config, config.stc_params(), meshcat, label="stc")}
    metrics, logs = {}, {}
    for name, run in runs.items():
        metrics.update({f"{k}_{name}": v for k, v in run.metrics.items()})
        logs.update({f"{k}_{name}": v for k, v in run.logs.items()})
    by_name = {name.upper(): run.logs for name, run in runs.items()}
    figures = {"inputs_astc_vs_stc": inputs_figure(by_name, "Thrust and torques: ASTC vs STC (fig 4.5)"),
               "errors_astc_vs_stc": errors_figure(by_name, "Position error: ASTC vs STC (fig 4.6)"),
               "tracking_stc": tracking_figure(runs["stc"].logs, "STC tracking"),
               "stc_signals": signals_figure(runs["stc"].logs, "STC: f_ext, sigma, alpha, feedforward")}
    return ScenarioResult(name="ch4_astc_vs_stc", metrics=metrics, logs=logs, figures=figures)


BUILDERS = {
    "ch4_astc": Builder(Ch4Config, run_astc,
                        "ASTC tracking a sinusoid under initial error, force steps, model error and noise"),
    "ch4_astc_vs_stc": Builder(Ch4Config, run_astc_vs_stc,
                               "The ch4_astc run with the ASTC and with the standard STC"),
}
