"""Chapter 3 scenarios: human-UAV physical interaction through the sensor ring (sec 3.7, 3.8).

One diagram serves every experiment (thesis Fig. 3.3)::

    wind / constant force ─┐                      ┌──────── SensorRing ◄── HumanContact (pushes, presses)
    HumanContact ──────────┴► plant (table 3.1) ──┤ x
                                 ▲                └─► StateMeasurement ─► x_measured
                     RotorAllocation ◄── GeometricController ◄── Admittance ◄── InteractionLowPass
                          │ produced_wrench_B        ▲ wrench_dis_B   ▲ reference     ▲ F_int_W
                          └──► MomentumObserver ──► WrenchSplitter ───┴───────────────┘ (buttons)

Builders:

* ``ch3_hil`` (sec 3.7, Fig. 3.6): hover; a constant force in H from ``force_start_s``; buttons pressed by
  a timeline independent of the force (``ButtonPress``). Metrics ``hil_<window>_F_int_<axis>_N`` and
  ``hil_<window>_F_dis_<axis>_N``: mean estimated interaction and disturbance force in H over the last half
  of each button window (window ``none`` is the time before the first press, after the force starts);
  ``hil_<window>_F_int_B_<axis>_N`` the interaction force in B, ``hil_<window>_max_tilt_rad`` the largest
  tilt of z_B in that half window.
* ``ch3_push_hover`` (sec 3.8.1, Fig. 3.8): hover, S = 0, real pushes (continuous, impacts, two points);
  buttons from the ring model. Metrics per push group k (pushes sharing a window): ``push<k>_displacement_
  along_m`` / ``_across_m`` (from the push's start to ``settle_s`` after its end, along / across the push
  direction), ``push<k>_drift_after_m`` (from then to the next push); ``max_step_pddot_a_mps2`` (largest
  per-period change of the admittance acceleration), ``max_step_rpy_d_rad_at_button_change`` and
  ``max_step_rpy_d_rad_elsewhere`` (of the commanded roll/pitch).
* ``ch3_circle_stiffness`` (sec 3.8.2, Fig. 3.10): a 3 m circle at 0.3 m/s, the same pushes for each
  stiffness S. Metrics ``offset_after_push_m_S<s>``: distance [m] of the vehicle from where the original
  circle puts it (p_d(t)) ``settle_after_push_s`` after the last push; ``return_time_s_S<s>`` (S > 0): time
  after the last push's end from which that distance stays below ``return_tolerance_m`` (inf, None in
  metrics.json, if not within the run); ``max_offset_m_S<s>``.

Every scenario also reports ``solver_failures`` and the QP solve time (``qp_solve_time_us_median``,
``qp_solve_time_us_p99``) and ``real_time_factor``.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from drake_hri.admittance import Admittance, AdmittanceParams, InteractionLowPass, InteractionLowPassParams
from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.geometric import GeometricController, GeometricControllerParams
from drake_hri.disturbances import ButtonPress, ExternalWrenchSchedule, HumanContact, RingPush, WrenchStep
from drake_hri.observers import MomentumObserver, MomentumObserverParams
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, STATE_SIZE
from drake_hri.scenarios import (Builder, ScenarioResult, collect_logs, default_simulator_config, log_port,
                                 simulate)
from drake_hri.sensors import ContactSensorLayout, SensorRing, StateMeasurement
from drake_hri.splitter import WrenchSplitter, WrenchSplitterParams
from drake_hri.trajectories import CircleReference, HoverReference, ReferenceSource
from drake_hri.viz import AddMeshcatVisualizer, InteractionOverlay, figure, plot_series

STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")
XYZ = ("x", "y", "z")
HIL_WINDOWS = ("none", "s3", "s4", "s5", "s4s5", "s7")


@dataclasses.dataclass
class InteractionConfig:
    """The estimation and control chain of Fig. 3.3, table 3.1 values by default.

    Args:
        vehicle_preset: MultirotorParams preset (table 3.1: m = 1.5 kg, L = 0.34 m).
        estimator_period_s: t_step [s] of the measurement, observer, split, filter, admittance and
            controller (table 3.1: 8 ms).
        observer_gain_per_s: K_I [1/s] (table 3.1: 5).
        num_sensors: buttons on the ring (sec 3.4: 8).
        activation_threshold_N: F_sa [N] (not in the thesis; see docs/deviations.md).
        disturbance_weight: w of (3.12) (50).
        interaction_force_direction: constraint 2 of the split: "horizontal" (default: the person stands on
            the ground and pushes horizontally; a button reports contact, not direction) or
            "body_normal" (the thesis' (3.13)-(3.15) literally); see docs/deviations.md.
        filter_time_constant_s: t_fi [s] of (3.20) (0.35 s).
        virtual_mass_kg, damping_Nspm, stiffness_Npm: M, D, S of (3.21) (M not printed: the vehicle
            mass; D = 1; S = 0).
        altitude_m: hover height [m].
        log_period_s: sampling period of the logs [s].
    """

    vehicle_preset: str = "thesis_table_3_1"
    estimator_period_s: float = 0.008
    observer_gain_per_s: float = 5.0
    num_sensors: int = 8
    activation_threshold_N: float = 0.1
    disturbance_weight: float = 50.0
    interaction_force_direction: str = "horizontal"
    filter_time_constant_s: float = 0.35
    virtual_mass_kg: float = 1.5
    damping_Nspm: float = 1.0
    stiffness_Npm: float = 0.0
    altitude_m: float = 1.0
    log_period_s: float = 0.02


def _thesis_hil_presses() -> typing.List[ButtonPress]:
    """Fig. 3.6's button timeline with ~5 s holds and 0.2 s impacts every 3 s between 60 and 75 s."""
    presses = [ButtonPress(25.0, 30.0, [3]), ButtonPress(33.0, 38.0, [4]), ButtonPress(43.0, 48.0, [5]),
               ButtonPress(52.0, 57.0, [4, 5])]
    presses += [ButtonPress(t, t + 0.2, [3]) for t in (60.0, 63.0, 66.0, 69.0, 72.0)]
    presses.append(ButtonPress(78.0, 83.0, [7]))
    return presses


@dataclasses.dataclass
class HilConfig:
    """``ch3_hil`` (sec 3.7): hover under a constant force in H with an independent button timeline.

    Args:
        duration_s: simulated time [s].
        force_start_s: when the external force starts [s] (thesis: 8.5 s, after take-off).
        force_H_N: the force in the horizontal frame H [N] (thesis: [2, -2, 0]).
        presses: the button timeline (Fig. 3.6).
        windows: names of the metric windows, one per press group in ``presses`` order with "none" first;
            a press not named here gets no metric.
        interaction: the estimation and control chain.
        simulator_config: Drake SimulatorConfig.
    """

    duration_s: float = 86.0
    force_start_s: float = 8.5
    force_H_N: typing.List[float] = dataclasses.field(default_factory=lambda: [2.0, -2.0, 0.0])
    presses: typing.List[ButtonPress] = dataclasses.field(default_factory=_thesis_hil_presses)
    interaction: InteractionConfig = dataclasses.field(default_factory=InteractionConfig)
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=lambda: default_simulator_config(
        max_step_s=0.008))


def _thesis_hover_pushes() -> typing.List[RingPush]:
    """Sec 3.8.1 style: continuous pushes at s2, s6, s4, sudden impacts at s5, s3, and a two-point push at
    s4 and s6, 10 s apart so that each one's rest position can be seen (D = 1: velocity time constant M/D)."""
    return [
        RingPush(3.0, 6.0, angle_deg=45.0, inward_N=2.0, ramp_s=0.5),     # continuous push at s2
        RingPush(16.0, 19.0, angle_deg=225.0, inward_N=2.0, ramp_s=0.5),  # continuous push at s6
        RingPush(29.0, 29.3, angle_deg=180.0, inward_N=4.0, ramp_s=0.1),  # sudden impact at s5
        RingPush(38.0, 38.3, angle_deg=90.0, inward_N=4.0, ramp_s=0.1),   # sudden impact at s3
        RingPush(47.0, 50.0, angle_deg=135.0, inward_N=2.0, ramp_s=0.5),  # continuous push at s4
        RingPush(60.0, 63.0, angle_deg=135.0, inward_N=1.5, ramp_s=0.5),  # two points: s4 ...
        RingPush(60.0, 63.0, angle_deg=225.0, inward_N=1.5, ramp_s=0.5),  # ... and s6 together
    ]


@dataclasses.dataclass
class PushHoverConfig:
    """``ch3_push_hover`` (sec 3.8.1): hover with S = 0 while a human pushes the ring.

    Args:
        duration_s: simulated time [s].
        pushes: the human's pushes (real forces; buttons follow from the ring model).
        settle_s: time after each push's end at which the vehicle's rest position is measured [s]; the
            drift after a push is measured from then to the next push's start (or the end of the run).
        interaction, simulator_config: as in :class:`HilConfig`.
    """

    duration_s: float = 73.0
    pushes: typing.List[RingPush] = dataclasses.field(default_factory=_thesis_hover_pushes)
    settle_s: float = 8.0
    interaction: InteractionConfig = dataclasses.field(default_factory=InteractionConfig)
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=lambda: default_simulator_config(
        max_step_s=0.008))


def _circle_pushes() -> typing.List[RingPush]:
    return [RingPush(15.0, 17.0, angle_deg=90.0, inward_N=2.0, ramp_s=0.4),
            RingPush(30.0, 32.0, angle_deg=0.0, inward_N=2.0, ramp_s=0.4)]


@dataclasses.dataclass
class CircleStiffnessConfig:
    """``ch3_circle_stiffness`` (sec 3.8.2): circle tracking under pushes, one run per stiffness S.

    Args:
        duration_s: simulated time of each run [s].
        stiffness_values_Npm: the S values [N/m] (thesis: 0, 0.1, 0.5).
        radius_m, speed_mps, ramp_s: the circle (3 m diameter at 0.3 m/s) and its smooth start [s].
        pushes: the human's pushes, the same for every S.
        settle_after_push_s: when, after the last push's end, the offset metric is taken [s] (20 s).
        return_tolerance_m: "back on the circle" distance [m] (0.05 m).
        interaction, simulator_config: as in :class:`HilConfig` (its stiffness is replaced per run).
    """

    duration_s: float = 75.0
    stiffness_values_Npm: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.1, 0.5])
    radius_m: float = 1.5
    speed_mps: float = 0.3
    ramp_s: float = 5.0
    pushes: typing.List[RingPush] = dataclasses.field(default_factory=_circle_pushes)
    settle_after_push_s: float = 20.0
    return_tolerance_m: float = 0.05
    interaction: InteractionConfig = dataclasses.field(default_factory=InteractionConfig)
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=lambda: default_simulator_config(
        max_step_s=0.008))


# --------------------------------------------------------------------------------------------------
# The diagram
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class InteractionDiagram:
    """Handles of :func:`MakeInteractionDiagram`."""

    diagram: typing.Any
    vehicle: typing.Any
    x0: np.ndarray
    splitter: WrenchSplitter
    ring: SensorRing
    logs: dict
    visualizers: list


def MakeInteractionDiagram(interaction: InteractionConfig, *, reference, force_steps=(), pushes=(),
                           presses=(), meshcat=None) -> InteractionDiagram:
    """Builds the diagram of Fig. 3.3 for one vehicle (see the module docstring)."""
    c = interaction
    params = MultirotorParams.preset(c.vehicle_preset)
    T = c.estimator_period_s
    builder = DiagramBuilder()
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=2, name="quadrotor")
    x = vehicle.state_output
    body = vehicle.body.index()
    wind = builder.AddNamedSystem("external_force", ExternalWrenchSchedule(body, list(force_steps)))
    human = builder.AddNamedSystem("human", HumanContact(
        body, ring_radius_m=params.ring_radius_m, pushes=list(pushes), button_presses=list(presses),
        num_sensors=c.num_sensors))
    layout = ContactSensorLayout.ring(radius_m=params.ring_radius_m, num_sensors=c.num_sensors,
                                      activation_threshold_N=c.activation_threshold_N)
    ring = builder.AddNamedSystem("sensor_ring", SensorRing(layout))
    measurement = builder.AddNamedSystem("measurement", StateMeasurement(T))
    allocation = builder.AddNamedSystem("allocation", RotorAllocation(params))
    observer = builder.AddNamedSystem("observer", MomentumObserver(
        params, MomentumObserverParams(period_s=T, gains_per_s=[c.observer_gain_per_s] * 6)))
    splitter = builder.AddNamedSystem("splitter", WrenchSplitter(
        layout, WrenchSplitterParams(period_s=T, disturbance_weight=c.disturbance_weight,
                                     force_direction=c.interaction_force_direction)))
    demux = builder.AddNamedSystem("int_force_torque", Demultiplexer([3, 3]))
    lowpass = builder.AddNamedSystem("lowpass", InteractionLowPass(InteractionLowPassParams(
        time_constant_s=c.filter_time_constant_s, period_s=T)))
    admittance = builder.AddNamedSystem("admittance", Admittance(AdmittanceParams(
        mass_kg=c.virtual_mass_kg, damping_Nspm=c.damping_Nspm, stiffness_Npm=c.stiffness_Npm, period_s=T)))
    source = builder.AddNamedSystem("reference", ReferenceSource(reference))
    controller = builder.AddNamedSystem("controller", GeometricController(
        params, GeometricControllerParams(period_s=T)))

    for port, system in ((wind.x_input, wind), (human.x_input, human), (ring.x_input, ring),
                         (measurement.x_input, measurement)):
        builder.Connect(x, port)
    builder.Connect(wind.spatial_forces_output, vehicle.external_force_inputs[0])
    builder.Connect(human.spatial_forces_output, vehicle.external_force_inputs[1])
    builder.Connect(human.spatial_forces_output, ring.contact_forces_input)
    builder.Connect(human.buttons_override_output, ring.buttons_override_input)
    x_meas = measurement.x_measured_output
    builder.Connect(x_meas, observer.x_measured_input)
    builder.Connect(allocation.produced_wrench_output, observer.produced_wrench_input)
    builder.Connect(observer.wrench_ext_B_output, splitter.wrench_ext_input)
    builder.Connect(ring.buttons_output, splitter.buttons_input)
    builder.Connect(x_meas, splitter.x_measured_input)
    builder.Connect(splitter.wrench_int_W_output, demux.get_input_port())
    builder.Connect(demux.get_output_port(0), lowpass.F_int_input)
    builder.Connect(lowpass.F_a_output, admittance.F_a_input)
    builder.Connect(lowpass.F_a_derivatives_output, admittance.F_a_derivatives_input)
    builder.Connect(source.get_output_port(0), admittance.position_reference_input)
    builder.Connect(admittance.admittance_reference_output, controller.position_reference_input)
    builder.Connect(source.get_output_port(1), controller.attitude_reference_input)
    builder.Connect(x_meas, controller.x_measured_input)
    builder.Connect(splitter.wrench_dis_B_output, controller.wrench_dis_input)
    builder.Connect(controller.wrench_cmd_output, allocation.wrench_cmd_input)
    builder.Connect(allocation.rotor_command_output, vehicle.rotor_command_input)

    lp = c.log_period_s
    n = c.num_sensors
    specs = {
        "x": log_port(builder, x, labels=STATE_LABELS, unit="SI", period_s=lp),
        "buttons": log_port(builder, ring.buttons_output, labels=[f"s{i + 1}" for i in range(n)], unit="-",
                            period_s=T),
        "wrench_true": log_port(builder, human.wrench_true_output, labels=XYZ + ("tx", "ty", "tz"),
                                unit="N, N m", period_s=lp),
        "F_ext_true": log_port(builder, wind.wrench_true_output, labels=XYZ + ("tx", "ty", "tz"),
                               unit="N, N m", period_s=lp),
        "wrench_ext_H": log_port(builder, observer.wrench_ext_H_output, labels=XYZ + ("tx", "ty", "tz"),
                                 unit="N, N m", period_s=lp),
        "wrench_dis_H": log_port(builder, splitter.wrench_dis_H_output, labels=XYZ + ("tx", "ty", "tz"),
                                 unit="N, N m", period_s=lp),
        "wrench_int_H": log_port(builder, splitter.wrench_int_H_output, labels=XYZ + ("tx", "ty", "tz"),
                                 unit="N, N m", period_s=lp),
        "wrench_int_W": log_port(builder, splitter.wrench_int_W_output, labels=XYZ + ("tx", "ty", "tz"),
                                 unit="N, N m", period_s=lp),
        "F_a": log_port(builder, lowpass.F_a_output, labels=XYZ, unit="N", period_s=lp),
        "reference": log_port(builder, admittance.admittance_reference_output,
                              labels=[f"{k}_{a}" for k in ("p", "v", "a", "j", "s") for a in XYZ],
                              unit="m, s", period_s=lp),
        "desired": log_port(builder, source.get_output_port(0),
                            labels=[f"{k}_{a}" for k in ("p", "v", "a", "j", "s") for a in XYZ],
                            unit="m, s", period_s=lp),
        "rpy_d": log_port(builder, controller.rpy_d_output, labels=("roll_d", "pitch_d", "yaw_d"), unit="rad",
                          period_s=T),
        "reference_T": log_port(builder, admittance.admittance_reference_output,
                        labels=[f"{k}_{a}" for k in ("p", "v", "a", "j", "s") for a in XYZ], unit="m, s",
                        period_s=T),
        "solver_failures": log_port(builder, splitter.solver_failures_output, labels=("failures",), unit="-",
                                    period_s=1.0),
    }
    visualizers = []
    if meshcat is not None:
        visualizers.append(AddMeshcatVisualizer(builder, vehicle.scene_graph, meshcat, prefix="ch3"))
        overlay = builder.AddNamedSystem("overlay", InteractionOverlay(meshcat, layout))
        builder.Connect(x, overlay.x_input)
        builder.Connect(ring.buttons_output, overlay.buttons_input)
        builder.Connect(demux.get_output_port(0), overlay.F_int_input)
    diagram = builder.Build()
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = reference.position(0.0)[0]
    return InteractionDiagram(diagram=diagram, vehicle=vehicle, x0=x0, splitter=splitter, ring=ring,
                              logs=specs, visualizers=visualizers)


def _run(handles: InteractionDiagram, duration_s: float, simulator_config, label: str):
    sim = simulate(handles.diagram, duration_s=duration_s, simulator_config=simulator_config,
                   initialize=lambda context: handles.vehicle.set_thesis_state(context, handles.x0),
                   visualizers=handles.visualizers, label=label)
    logs = collect_logs(handles.logs, sim.simulator.get_context())
    return sim, logs


def _solver_metrics(handles: InteractionDiagram, logs, sim, suffix: str = "") -> dict:
    times = handles.splitter.solve_times_s() * 1e6
    return {
        f"solver_failures{suffix}": float(logs["solver_failures"].values[-1, 0]),
        f"qp_solve_time_us_median{suffix}": float(np.median(times)) if times.size else 0.0,
        f"qp_solve_time_us_p99{suffix}": float(np.percentile(times, 99)) if times.size else 0.0,
        f"real_time_factor{suffix}": sim.real_time_factor,
    }


def _interaction_figure(logs, title: str):
    """Thesis-style panels (Figs. 3.6, 3.8): buttons, estimated interaction/disturbance force, admittance."""
    fig, axes = figure(4, 1, title=title, height_per_row=2.2)
    b = logs["buttons"]
    offsets = b.values + 1.2 * np.arange(b.values.shape[1])
    plot_series(axes[0, 0], b.t, offsets, labels=b.labels, ylabel="button state (offset) [-]",
                colors=("tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple", "tab:brown",
                        "tab:pink", "black"))
    i, d = logs["wrench_int_H"], logs["wrench_dis_H"]
    plot_series(axes[1, 0], i.t, i.values[:, :3], labels=["F_int x (H)", "F_int y (H)", "F_int z (H)"],
                ylabel="F_int [N]")
    plot_series(axes[2, 0], d.t, d.values[:, :3], labels=["F_dis x (H)", "F_dis y (H)", "F_dis z (H)"],
                ylabel="F_dis [N]")
    r = logs["reference"]
    dev = r.values[:, :3] - logs["desired"].values[:, :3]
    plot_series(axes[3, 0], r.t, dev, labels=["x_a - x_d", "y_a - y_d", "z_a - z_d"],
                ylabel="admittance offset [m]")
    return fig


# --------------------------------------------------------------------------------------------------
# ch3_hil
# --------------------------------------------------------------------------------------------------
def hil_windows(presses: typing.Sequence[ButtonPress], force_start_s: float):
    """{name: (t0, t1)} of the HIL metric windows: "none" (force on, no button) and one per held press,
    named by its sensors (s4s5); the short impacts (< 1 s) get none."""
    held = [p for p in presses if p.t_end_s - p.t_start_s >= 1.0]
    windows = {"none": (force_start_s, min(p.t_start_s for p in presses) if presses else math.inf)}
    for p in held:
        windows["".join(f"s{s}" for s in sorted(p.sensors))] = (p.t_start_s, p.t_end_s)
    return windows


def run_hil(config: HilConfig, meshcat=None) -> ScenarioResult:
    steps = [WrenchStep(t_start_s=config.force_start_s, force_N=list(config.force_H_N), frame="H")]
    reference = HoverReference([0.0, 0.0, config.interaction.altitude_m])
    handles = MakeInteractionDiagram(config.interaction, reference=reference, force_steps=steps,
                                     presses=config.presses, meshcat=meshcat)
    sim, logs = _run(handles, config.duration_s, config.simulator_config, "ch3_hil")
    metrics = _solver_metrics(handles, logs, sim)
    x = logs["x"]
    for name, (t0, t1) in hil_windows(config.presses, config.force_start_s).items():
        t1 = min(t1, config.duration_s)
        if t1 - t0 < 2 * config.interaction.log_period_s:
            continue  # window outside the run
        half = 0.5 * (t0 + t1)
        for key, log in (("F_int", logs["wrench_int_H"]), ("F_dis", logs["wrench_dis_H"])):
            mean = log.window(half, t1).values[:, :3].mean(axis=0)
            for axis, value in zip(XYZ, mean):
                metrics[f"hil_{name}_{key}_{axis}_N"] = float(value)
        # The same interaction force in B (the frame of the sensors), and the tilt that separates B from H.
        states = x.window(half, t1).values
        F_W = logs["wrench_int_W"].window(half, t1).values[:, :3]
        F_B = np.mean([RollPitchYaw(s_[3:6]).ToRotationMatrix().inverse().multiply(f)
                       for s_, f in zip(states, F_W)], axis=0)
        for axis, value in zip(XYZ, F_B):
            metrics[f"hil_{name}_F_int_B_{axis}_N"] = float(value)
        metrics[f"hil_{name}_max_tilt_rad"] = float(np.max(np.arccos(
            np.cos(states[:, 3]) * np.cos(states[:, 4]))))
    fig = _interaction_figure(logs, "HIL: constant force [2, -2, 0] N in H, buttons pressed by hand (Fig. 3.6)")
    return ScenarioResult(name="ch3_hil", metrics=metrics, logs=logs, figures={"ch3_hil": fig})


# --------------------------------------------------------------------------------------------------
# ch3_push_hover
# --------------------------------------------------------------------------------------------------
def push_groups(pushes: typing.Sequence[RingPush]):
    """Pushes grouped by identical windows (a multi-contact push is one group), in time order."""
    groups: typing.Dict[tuple, list] = {}
    for p in pushes:
        groups.setdefault((p.t_start_s, p.t_end_s), []).append(p)
    return sorted(groups.items())


def continuity_metrics(logs, guard_steps: int = 2) -> dict:
    """Largest per-period step of the admittance acceleration pddot_a [m/s^2] and of the commanded roll and
    pitch [rad], the latter separately within ``guard_steps`` periods of a button change (where the split,
    hence the disturbance feedforward, switches) and elsewhere."""
    a = logs["reference_T"].values[:, 6:9]
    rpy = logs["rpy_d"]
    steps = np.max(np.abs(np.diff(rpy.values[:, :2], axis=0)), axis=1)
    b = logs["buttons"]
    changes = b.t[1:][np.any(np.diff(b.values, axis=0) != 0, axis=1)]
    T = rpy.t[1] - rpy.t[0]
    near = np.zeros(len(steps), dtype=bool)
    for t in changes:
        near |= np.abs(rpy.t[1:] - t) <= guard_steps * T + 1e-9
    return {"max_step_pddot_a_mps2": float(np.max(np.linalg.norm(np.diff(a, axis=0), axis=1))),
            "max_step_rpy_d_rad_at_button_change": float(steps[near].max()) if near.any() else 0.0,
            "max_step_rpy_d_rad_elsewhere": float(steps[~near].max())}


def run_push_hover(config: PushHoverConfig, meshcat=None) -> ScenarioResult:
    reference = HoverReference([0.0, 0.0, config.interaction.altitude_m])
    handles = MakeInteractionDiagram(config.interaction, reference=reference, pushes=config.pushes,
                                     meshcat=meshcat)
    sim, logs = _run(handles, config.duration_s, config.simulator_config, "ch3_push_hover")
    metrics = _solver_metrics(handles, logs, sim)
    x = logs["x"]
    groups = push_groups(config.pushes)
    for k, ((t0, t1), group) in enumerate(groups):
        total = sum(p.force(0.5 * (t0 + t1)) for p in group)  # in H; H = W at the reference's zero yaw
        direction = np.array([total[0], total[1], 0.0]) / np.linalg.norm(total[:2])
        t_next = groups[k + 1][0][0] if k + 1 < len(groups) else config.duration_s
        p_before = x.at(t0)[P_W]
        p_rest = x.at(min(t1 + config.settle_s, t_next))[P_W]
        moved = p_rest - p_before
        metrics[f"push{k + 1}_displacement_along_m"] = float(moved @ direction)
        metrics[f"push{k + 1}_displacement_across_m"] = float(np.linalg.norm(moved[:2] - (moved @ direction)
                                                                             * direction[:2]))
        metrics[f"push{k + 1}_drift_after_m"] = float(np.linalg.norm(x.at(t_next)[P_W] - p_rest))
    metrics.update(continuity_metrics(logs))
    fig = _interaction_figure(logs, "Hover with pushes, impacts and a two-point push, S = 0 (Fig. 3.8)")
    fig_xy, ax = figure(1, 1, title="XY path during the interaction (Fig. 3.8(b))", width=5.0,
                        height_per_row=4.5, sharex=False)
    ax = ax[0, 0]
    ax.plot(x.values[:, 0], x.values[:, 1], color="tab:red", label="vehicle")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ScenarioResult(name="ch3_push_hover", metrics=metrics, logs=logs,
                          figures={"ch3_push_hover": fig, "ch3_push_hover_xy": fig_xy})


# --------------------------------------------------------------------------------------------------
# ch3_circle_stiffness
# --------------------------------------------------------------------------------------------------
def stiffness_suffix(S: float) -> str:
    """Metric suffix of a stiffness: 0 -> S0, 0.1 -> S0_1, 0.5 -> S0_5."""
    return "S" + f"{S:g}".replace(".", "_")


def return_time(t, distance, t_from: float, tolerance: float) -> float:
    """Time after ``t_from`` from which ``distance`` stays <= ``tolerance`` to the end (inf if it never settles,
    i.e. it is still outside at the last sample)."""
    outside = np.flatnonzero((t >= t_from) & (distance > tolerance))
    if not outside.size:
        return 0.0
    if outside[-1] == len(t) - 1:
        return math.inf
    return float(t[outside[-1] + 1] - t_from)


def run_circle_stiffness(config: CircleStiffnessConfig, meshcat=None) -> ScenarioResult:
    reference = CircleReference([0.0, 0.0, config.interaction.altitude_m], config.radius_m, config.speed_mps,
                                ramp_time=config.ramp_s)
    t_last = max(p.t_end_s for p in config.pushes)
    metrics, logs_all = {}, {}
    fig_xy, axes_xy = figure(1, len(config.stiffness_values_Npm), title="Circle under pushes (Fig. 3.10(a-c))",
                             width=4.2 * len(config.stiffness_values_Npm), height_per_row=4.2, sharex=False)
    fig_f, axes_f = figure(2, len(config.stiffness_values_Npm), title="Estimated forces (Fig. 3.10(d-i))",
                           width=4.2 * len(config.stiffness_values_Npm))
    for k, S in enumerate(config.stiffness_values_Npm):
        interaction = dataclasses.replace(config.interaction, stiffness_Npm=float(S))
        handles = MakeInteractionDiagram(interaction, reference=reference, pushes=config.pushes,
                                         meshcat=meshcat if k == 0 else None)
        sim, logs = _run(handles, config.duration_s, config.simulator_config, f"ch3_circle S={S:g}")
        tag = stiffness_suffix(S)
        metrics.update(_solver_metrics(handles, logs, sim, "_" + tag))
        x, desired = logs["x"], logs["desired"]
        offset = np.linalg.norm(x.values[:, :3] - desired.values[:, :3], axis=1)
        t_eval = min(t_last + config.settle_after_push_s, config.duration_s)
        metrics[f"offset_after_push_m_{tag}"] = float(np.interp(t_eval, x.t, offset))
        after = x.t >= t_last
        if S > 0:
            metrics[f"return_time_s_{tag}"] = return_time(x.t, offset, t_last, config.return_tolerance_m)
        metrics[f"max_offset_m_{tag}"] = float(offset[after].max()) if after.any() else 0.0
        for name, log in logs.items():
            logs_all[f"{name}_{tag}"] = log
        ax = axes_xy[0, k]
        ax.plot(desired.values[:, 0], desired.values[:, 1], color="tab:blue", label="original circle p_d")
        ax.plot(x.values[:, 0], x.values[:, 1], color="tab:red", label="vehicle")
        ax.set_title(f"S = {S:g} N/m")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.axis("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        i, d = logs["wrench_int_H"], logs["wrench_dis_H"]
        plot_series(axes_f[0, k], i.t, i.values[:, :2], labels=["F_int x (H)", "F_int y (H)"], ylabel="F_int [N]")
        plot_series(axes_f[1, k], d.t, d.values[:, :2], labels=["F_dis x (H)", "F_dis y (H)"], ylabel="F_dis [N]")
    return ScenarioResult(name="ch3_circle_stiffness", metrics=metrics, logs=logs_all,
                          figures={"ch3_circle_xy": fig_xy, "ch3_circle_forces": fig_f})


BUILDERS = {
    "ch3_hil": Builder(HilConfig, run_hil, "Sec 3.7 hardware-in-the-loop: constant force, buttons by hand"),
    "ch3_push_hover": Builder(PushHoverConfig, run_push_hover,
                              "Sec 3.8.1: hover, pushes, impacts and a two-point push on the ring (S = 0)"),
    "ch3_circle_stiffness": Builder(CircleStiffnessConfig, run_circle_stiffness,
                                    "Sec 3.8.2: circle tracking under pushes for several stiffnesses S"),
}
