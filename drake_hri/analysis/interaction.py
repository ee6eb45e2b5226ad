"""Chapter 6 scenarios: human-UAV physical interaction with the fully actuated hexarotor (sec 6.4).

Builders (see ``scenarios/ch6.yaml``):

* ``ch6_hri`` (sec 6.4.1, Figs. 6.5, 6.6): the table-6.1 hexarotor under the fully actuated ASTC
  (:class:`FullyActuatedAstcController`, (6.27)-(6.35)) tracks a reference shaped by the position
  admittance (6.15) and the orientation admittance (6.16), both driven by the momentum observer's
  interaction wrench estimate (6.10)-(6.14). Interaction wrenches are scheduled steps.
* ``ch6_fully_vs_underactuated`` (sec 6.4.2, Fig. 6.7): the same loop, and a quadrotor with the same
  mass, inertia, k_f, k_m and arm length under the chapter-4 ASTC with the same position admittance and
  observer, both pushed by the same force.
* ``ch6_astc_vs_stc`` (sec 6.4.1's chattering, as sec 4.4.3 for chapter 4): the ``ch6_hri`` run with the
  ASTC, then with the same controller with adaptation off and its gains fixed to the ASTC's peak alpha.

Beyond the thesis, ``Ch6Config.wrench_limit`` limits the admittances to the rotors' wrench set
(:mod:`drake_hri.wrench_set`) and ``Ch6Config.allocation`` picks the hexarotor's saturation; the
``*_bounded`` scenarios of ch6.yaml fly the thesis timelines with the rotor bounds enforced.

Diagram (each vehicle)::

    ReferenceSource -> Admittance (p) ---------------> controller -> RotorAllocation -> plant
                    -> OrientationAdmittance (Theta) ->     ^             | produced_wrench_B
    plant x -> StateMeasurement (T_e) -> MomentumObserver <----------------+
                                            | F_ext_W -> Admittance.F_a,  tau_ext_B -> OrientationAdmittance.tau_a

The controllers read the plant state at their samples (no noise, no delay); the observer reads a
zero-order-held StateMeasurement at its own period (``x_measured_delay_steps = 1``).

Metrics (times in s, angles in rad, forces in N, torques in N m):

* per interaction window ``w`` (``force``, ``torque``, ``both``: the configured windows in order of
  start): ``<w>_estimate_t95_s`` -- first time after the onset at which every applied component is
  estimated to >= 95 %; ``<w>_estimate_rel_error_after_1s`` -- max over the window's remaining time after
  onset + 1 s of |estimate - applied| / |applied| (wrench norm of the applied components);
* ``<w>_delta_p_ref_m`` / ``<w>_delta_theta_ref_rad``: norm of the change of the admittance deviation
  (p_a - p_d, Theta_a - Theta_d) over the window; ``<w>_max_position_error_m``,
  ``<w>_max_orientation_error_rad``: tracking errors (|p - p_a|, angle of R_a^T R) in the window;
* ``<w>_max_position_error_after_1s_m``, ``<w>_max_orientation_error_after_1s_rad``: the same from onset
  + 1 s (the observer's convergence); ``<w>_window_max_force_input_N``, ``<w>_window_max_torque_input_Nm``:
  max norm of the force / torque that drives the position / orientation admittance (the estimate, or its
  limited version) from onset + 1 s to the end of the window (so ``force_window_max_torque_input_Nm`` and
  ``torque_window_max_force_input_N`` measure the decoupling); ``<w>_displacement_along_force_m`` and
  ``<w>_displacement_force_cosine``: the vehicle's displacement over the window projected on the window's
  mean applied force (W) and the cosine of their angle; ``<w>_outside_bounds_s``: time in the window
  with a requested rotor command outside the real rotors' bounds, ``<w>_outside_bounds_last_s``: the last
  such time after the onset (0 if none);
* ``max_position_error_m``, ``max_orientation_error_rad``, ``rms_...`` over the whole run after the
  first second, ``saturated_fraction`` (samples where the allocation saturated); ``rotor_command_min``,
  ``rotor_command_max_over_u_max`` and ``outside_physical_bounds_fraction`` (fraction of samples with some
  u < 0 or u > u_max of the real rotors, whatever bounds are flown: see ``Ch6Config.lift_rotor_bounds``)
  of the rotor commands the controller *requests* (``A^+ w_cmd``, before the allocation saturates them);
  ``flown_rotor_command_min``, ``flown_rotor_command_max_over_u_max``: the same for the commands sent to the
  rotors; ``max_position_error_within_bounds_m``, ``max_orientation_error_within_bounds_rad``: the
  tracking errors over the samples after the first second with no request outside the bounds in the
  previous 0.5 s; ``chattering_index`` [1/s]: total variation per second of the commanded wrench (every
  T_e, after the first second), each component divided by its range over the real rotors' box
  (:func:`chattering_index`);
* comparison: every metric above prefixed ``hexarotor_`` / ``quadrotor_`` (the quadrotor's orientation
  error is against its reference roll = pitch = 0, i.e. its tilt), and ``<vehicle>_max_roll_change_rad``,
  ``<vehicle>_max_pitch_change_rad``, ``<vehicle>_max_tilt_change_rad`` -- max over the interaction
  windows and the 5 s after them of |roll - roll(t_on)|, |pitch - pitch(t_on)| and the larger of the two;
* ``ch6_astc_vs_stc``: the loop metrics of the ASTC run and of the STC run suffixed ``_astc`` / ``_stc``,
  and ``stc_alpha_<k>`` (k = 0..5: x, y, z, then the body axes), the STC's fixed gains;
* ``real_time_factor``.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from drake_hri.admittance import (Admittance, AdmittanceParams, OrientationAdmittance,
                                  OrientationAdmittanceParams, TiltLimit)
from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.astc import (AdaptiveSuperTwistingController, AstcParams,
                                    FullyActuatedAstcController, FullyActuatedAstcParams)
from drake_hri.disturbances import ExternalWrenchSchedule, WrenchStep
from drake_hri.geometry import allocation_matrix
from drake_hri.observers import MomentumObserver, MomentumObserverParams
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE
from drake_hri.scenarios import (Builder, ScenarioResult, collect_logs, default_simulator_config, log_port,
                                 simulate)
from drake_hri.analysis.feedback_linearization import orientation_errors
from drake_hri.sensors import StateMeasurement
from drake_hri.trajectories import HoverReference, ReferenceSource, WaypointReference
from drake_hri.viz import AddMeshcatVisualizer, figure, plot_series
from drake_hri.wrench_set import RotorWrenchSet, ThrustTiltSet, TorquePriorityAllocation

STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")
WRENCH_LABELS = ("f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z")
REF_LABELS = [f"{d}{a}" for d in ("", "d_", "dd_", "ddd_", "dddd_") for a in "xyz"]
ATT_LABELS = [f"{d}{a}" for d in ("", "rate_", "acc_", "w_", "wdot_") for a in ("roll", "pitch", "yaw")]


# --------------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Ch6ReferenceConfig:
    """The desired trajectory p_d, Theta_d before admittance (sec 6.4.1: hover, then a new hover pose).

    Args:
        start_p_m: initial hover position [m, W] (the thesis' take-off to z = 1 m is not simulated).
        goal_p_m, goal_rpy_rad: the new hover pose (sec 6.4.1: [4, 3, 1] m, [0.1, 0.2, 0.3] rad); equal to
            the start (and zero angles) for a plain hover.
        move_start_s: when the move starts [s] (2 s).
        v_max_mps, a_max_mps2, rate_max_radps, accel_max_radps2: rest-to-rest limits of the move (the
            thesis gives none; the defaults finish it before the first interaction at 10 s).
    """

    start_p_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    goal_p_m: typing.List[float] = dataclasses.field(default_factory=lambda: [4.0, 3.0, 1.0])
    goal_rpy_rad: typing.List[float] = dataclasses.field(default_factory=lambda: [0.1, 0.2, 0.3])
    move_start_s: float = 2.0
    v_max_mps: float = 2.0
    a_max_mps2: float = 1.0
    rate_max_radps: float = 0.3
    accel_max_radps2: float = 0.3

    def build(self):
        start = np.asarray(self.start_p_m, dtype=float)
        goal = np.asarray(self.goal_p_m, dtype=float)
        rpy = np.asarray(self.goal_rpy_rad, dtype=float)
        if np.allclose(start, goal) and np.allclose(rpy, 0.0):
            return HoverReference(start)
        return WaypointReference(np.array([start, goal]), rpys=np.array([np.zeros(3), rpy]),
                                 v_max=self.v_max_mps, a_max=self.a_max_mps2,
                                 rpy_rate_max=self.rate_max_radps, rpy_accel_max=self.accel_max_radps2,
                                 start_time=self.move_start_s)


ALLOCATIONS = ("clip", "torque_priority")


def _default_interactions():
    return [WrenchStep(t_start_s=10.0, t_end_s=15.0, force_N=[3.0, 4.0, 5.0], frame="B"),
            WrenchStep(t_start_s=20.0, t_end_s=23.0, torque_Nm=[0.1, 0.15, 0.2], frame="B"),
            WrenchStep(t_start_s=30.0, t_end_s=33.0, force_N=[3.0, 4.0, 5.0], torque_Nm=[0.1, 0.15, 0.2],
                       frame="B")]


@dataclasses.dataclass
class Ch6Config:
    """Settings of the chapter-6 builders (table 6.1 by default).

    Args:
        duration_s: simulated time [s].
        reference: :class:`Ch6ReferenceConfig`.
        interactions: the human's interaction wrenches (steps at the centre of mass, frames W/H/B).
        astc: :class:`FullyActuatedAstcParams` of the hexarotor (table 6.1).
        quadrotor_astc: :class:`AstcParams` of the comparison quadrotor (chapter 4's law; its position
            surface shares lambda_1 = 15 with the hexarotor's).
        admittance_mass_kg, admittance_damping_Nspm, admittance_stiffness_Npm: M_F, D_F, S_F (1, 1, 0).
        admittance_inertia_kgm2, admittance_damping_Nmsprad, admittance_stiffness_Nmprad: M_tau, D_tau,
            S_tau (1, 1, 0).
        observer_gain_per_s: K_h (5).
        estimator_period_s: period of the state measurement, observer and admittances [s] (T_e).
        quadrotor_arm_length_m: arm length of the comparison quadrotor (table 6.1's l = 0.4 m).
        wrench_limit: limit both admittances so that the reference never needs a wrench outside the rotor
            bounds flown (beyond the thesis; :mod:`drake_hri.wrench_set`): the hexarotor's position
            admittance with :class:`RotorWrenchSet` and its orientation admittance with a
            :class:`TiltLimit` at the largest roll/pitch box where hover stays inside the set of margin
            ``tilt_limit_margin``; the quadrotor's with :class:`ThrustTiltSet`.
        wrench_limit_margin: fraction of each rotor's range kept free for the feedback, in [0, 0.5).
        tilt_limit_margin: the margin of the hover set that bounds the hexarotor's reference roll and pitch
            (larger than ``wrench_limit_margin``, so the position keeps room at the tilt bound).
        tilt_brake_accel_radps2: the deceleration with which the reference attitude stops at that bound.
        quadrotor_max_tilt_rad: the quadrotor's tilt bound of its :class:`ThrustTiltSet`.
        allocation: the hexarotor's allocation, ``"clip"`` (:class:`RotorAllocation`, each rotor clipped to
            its bounds) or ``"torque_priority"`` (:class:`TorquePriorityAllocation`: a request outside the
            rotor box gives up force before torque); the quadrotor always clips.
        lift_rotor_bounds: fly with the rotor bounds lifted to +-10 u_max (u_max = 3x the hover share,
            params.py), as the thesis' Matlab simulations evidently do (table 6.1 prints no bound; with
            u in [0, u_max] the 40-deg-tilt hexarotor can produce only 4.2-5.5 N of horizontal force at
            hover, less than the admittance's damping force D |p_a'| needs at the 5-7 m/s the push of
            sec 6.4.1 drives the reference to). The metrics report the commands flown
            (``rotor_command_min``, ``rotor_command_max_over_u_max``).
        log_period_s: sampling period of the logs [s].
    """

    duration_s: float = 40.0
    reference: Ch6ReferenceConfig = dataclasses.field(default_factory=Ch6ReferenceConfig)
    interactions: typing.List[WrenchStep] = dataclasses.field(default_factory=_default_interactions)
    astc: FullyActuatedAstcParams = dataclasses.field(default_factory=FullyActuatedAstcParams)
    quadrotor_astc: AstcParams = dataclasses.field(default_factory=AstcParams)
    admittance_mass_kg: float = 1.0
    admittance_damping_Nspm: float = 1.0
    admittance_stiffness_Npm: float = 0.0
    admittance_inertia_kgm2: float = 1.0
    admittance_damping_Nmsprad: float = 1.0
    admittance_stiffness_Nmprad: float = 0.0
    observer_gain_per_s: float = 5.0
    estimator_period_s: float = 1e-3
    quadrotor_arm_length_m: float = 0.4
    wrench_limit: bool = False
    wrench_limit_margin: float = 0.1
    tilt_limit_margin: float = 0.1
    tilt_brake_accel_radps2: float = 1.0
    quadrotor_max_tilt_rad: float = 0.5
    allocation: str = "clip"
    lift_rotor_bounds: bool = True
    log_period_s: float = 0.01
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=default_simulator_config)

    def validate(self):
        for name in ("duration_s", "estimator_period_s", "log_period_s", "observer_gain_per_s",
                     "quadrotor_arm_length_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"Ch6Config.{name} = {v!r}: must be a finite number > 0")
        for name, minimum in (("admittance_mass_kg", None), ("admittance_inertia_kgm2", None),
                              ("admittance_damping_Nspm", 0.0), ("admittance_damping_Nmsprad", 0.0),
                              ("admittance_stiffness_Npm", 0.0), ("admittance_stiffness_Nmprad", 0.0)):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 if minimum is None else v >= 0)
            if not ok:
                raise ValueError(f"Ch6Config.{name} = {v!r}: must be a finite number "
                                 f"{'> 0' if minimum is None else '>= 0'} (M > 0, D >= 0, S >= 0 of (6.15), (6.16))")
        try:
            self.observer_params()
        except ValueError as e:
            raise ValueError(f"Ch6Config.observer_gain_per_s = {self.observer_gain_per_s!r} with "
                             f"estimator_period_s = {self.estimator_period_s!r} (K_h T = "
                             f"{self.observer_gain_per_s * self.estimator_period_s:.4g}) is outside the "
                             f"observer's range: {e}") from e
        if self.allocation not in ALLOCATIONS:
            raise ValueError(f"Ch6Config.allocation = {self.allocation!r}: must be one of {ALLOCATIONS}")
        for s in self.interactions:
            s.validate()
        self.admittance_params()
        self.orientation_admittance_params()

    def _bounds(self, params: MultirotorParams) -> MultirotorParams:
        if not self.lift_rotor_bounds:
            return params
        u_max = float(np.max(params.u_max))
        return params.with_rotor_bounds(u_min=-10 * u_max, u_max=10 * u_max)

    def hexarotor(self) -> MultirotorParams:
        return self._bounds(MultirotorParams.thesis_table_6_1())

    def quadrotor(self) -> MultirotorParams:
        """A '+' quadrotor with the hexarotor's mass, inertia, k_f, k_m and arm length (sec 6.4.2)."""
        hexa = MultirotorParams.thesis_table_6_1()
        r = hexa.rotors[0]
        return self._bounds(MultirotorParams.quadrotor(
            name="quadrotor_table_6_1", mass_kg=hexa.mass_kg, inertia_diag=tuple(np.diag(hexa.inertia_matrix)),
            arm_length_m=self.quadrotor_arm_length_m, k_f=r.k_f, k_m=r.k_m))

    def admittance_params(self) -> AdmittanceParams:
        return AdmittanceParams(mass_kg=self.admittance_mass_kg, damping_Nspm=self.admittance_damping_Nspm,
                                stiffness_Npm=self.admittance_stiffness_Npm, period_s=self.estimator_period_s)

    def orientation_admittance_params(self) -> OrientationAdmittanceParams:
        return OrientationAdmittanceParams(
            inertia_kgm2=self.admittance_inertia_kgm2, damping_Nmsprad=self.admittance_damping_Nmsprad,
            stiffness_Nmprad=self.admittance_stiffness_Nmprad, period_s=self.estimator_period_s)

    def observer_params(self) -> MomentumObserverParams:
        return MomentumObserverParams(period_s=self.estimator_period_s,
                                      gains_per_s=[self.observer_gain_per_s] * 6, x_measured_delay_steps=1)


# --------------------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------------------
def add_interaction_loop(builder, config: Ch6Config, params: MultirotorParams, reference, *, name: str,
                         fully_actuated: bool, steps) -> typing.Tuple[typing.Any, dict]:
    """Adds one vehicle with its observer, admittance(s), controller and interaction schedule.

    Returns ``(vehicle, log_specs)``; every system is named ``<name>_<role>``."""
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=1, name=name)
    add = lambda role, system: builder.AddNamedSystem(f"{name}_{role}", system)  # noqa: E731
    source = add("reference", ReferenceSource(reference))
    measurement = add("measurement", StateMeasurement(config.estimator_period_s))
    observer = add("observer", MomentumObserver(params, config.observer_params()))
    allocation = add("allocation", TorquePriorityAllocation(params) if fully_actuated and
                     config.allocation == "torque_priority" else RotorAllocation(params))
    limit = None
    if config.wrench_limit:
        limit = (RotorWrenchSet(params, config.wrench_limit_margin) if fully_actuated else
                 ThrustTiltSet(params, config.wrench_limit_margin, config.quadrotor_max_tilt_rad))
    position_admittance = add("admittance", Admittance(config.admittance_params(), limit=limit))
    schedule = add("interaction", ExternalWrenchSchedule(vehicle.body.index(), steps))
    builder.Connect(vehicle.state_output, measurement.x_input)
    builder.Connect(measurement.x_measured_output, observer.x_measured_input)
    builder.Connect(allocation.produced_wrench_output, observer.produced_wrench_input)
    builder.Connect(source.GetOutputPort("position_reference"), position_admittance.position_reference_input)
    builder.Connect(observer.F_ext_W_output, position_admittance.F_a_input)   # (6.14): F_a = R_WB F_int_B
    if fully_actuated:
        controller = add("controller", FullyActuatedAstcController(params, config.astc))
        tilt = None
        if config.wrench_limit:
            tilt = TiltLimit(RotorWrenchSet(params, config.tilt_limit_margin).max_hover_tilt_rad(),
                             config.tilt_brake_accel_radps2)
        orientation = add("orientation_admittance",
                          OrientationAdmittance(config.orientation_admittance_params(), tilt_limit=tilt))
        builder.Connect(source.GetOutputPort("attitude_reference"), orientation.attitude_reference_input)
        builder.Connect(observer.tau_ext_B_output, orientation.tau_a_input)
        attitude_port = orientation.admittance_attitude_reference_output
        if limit is not None:
            builder.Connect(attitude_port, position_admittance.attitude_reference_input)
            builder.Connect(observer.tau_ext_B_output, position_admittance.tau_a_input)
    else:
        controller = add("controller", AdaptiveSuperTwistingController(params, config.quadrotor_astc))
        select_a_W = add("select_a_W", MatrixGain(np.hstack([np.zeros((3, 3)), np.eye(3)])))
        builder.Connect(vehicle.plant.get_generalized_acceleration_output_port(), select_a_W.get_input_port())
        builder.Connect(select_a_W.get_output_port(), controller.pddot_input)
        attitude_port = source.GetOutputPort("attitude_reference")
    builder.Connect(vehicle.state_output, controller.x_measured_input)
    builder.Connect(position_admittance.admittance_reference_output, controller.position_reference_input)
    builder.Connect(attitude_port, controller.attitude_reference_input)
    builder.Connect(controller.wrench_cmd_output, allocation.wrench_cmd_input)
    builder.Connect(allocation.rotor_command_output, vehicle.rotor_command_input)
    attitude_sample = add("interaction_attitude_sample", StateMeasurement(1e-3))
    builder.Connect(vehicle.state_output, attitude_sample.x_input)
    builder.Connect(attitude_sample.x_measured_output, schedule.x_input)
    builder.Connect(schedule.spatial_forces_output, vehicle.external_force_inputs[0])
    period = config.log_period_s
    specs = {
        "x": log_port(builder, vehicle.state_output, labels=STATE_LABELS, unit="SI", period_s=period),
        "position_reference": log_port(builder, position_admittance.admittance_reference_output,
                                       labels=[f"{s}_a" for s in REF_LABELS], unit="m, s", period_s=period),
        "position_deviation": log_port(builder, position_admittance.deviation_output,
                                       labels=("e_x", "e_y", "e_z", "edot_x", "edot_y", "edot_z"),
                                       unit="m, m/s", period_s=period),
        "attitude_reference": log_port(builder, attitude_port, labels=[f"{s}_a" for s in ATT_LABELS],
                                       unit="rad, s", period_s=period),
        "desired_attitude": log_port(builder, source.GetOutputPort("attitude_reference"),
                                     labels=[f"{s}_d" for s in ATT_LABELS], unit="rad, s", period_s=period),
        "estimate_B": log_port(builder, observer.wrench_ext_B_output, labels=WRENCH_LABELS,
                               unit="N (B), N m (B)", period_s=period),
        "applied_W": log_port(builder, schedule.wrench_true_output, labels=WRENCH_LABELS,
                              unit="N (W), N m (B)", period_s=period),
        "saturation": log_port(builder, allocation.saturation_output,
                               labels=[f"rotor_{i + 1}" for i in range(params.num_rotors)], unit="-",
                               period_s=period),
        "rotor_command": log_port(builder, allocation.rotor_command_output,
                                  labels=[f"u{i + 1}" for i in range(params.num_rotors)], unit="(rad/s)^2",
                                  period_s=period),
        "alpha": log_port(builder, controller.alpha_output,
                          labels=[f"alpha_{i}" for i in range(controller.alpha_output.size())], unit="-",
                          period_s=period),
        "wrench_cmd": log_port(builder, controller.wrench_cmd_output,
                               labels=[f"w{i}" for i in range(controller.wrench_cmd_output.size())],
                               unit="N, N m (B)", period_s=period),
        "wrench_cmd_fast": log_port(builder, controller.wrench_cmd_output,
                                    labels=[f"w{i}" for i in range(controller.wrench_cmd_output.size())],
                                    unit="N, N m (B)", period_s=controller.sampling_time_s),
        "alpha_fast": log_port(builder, controller.alpha_output,
                               labels=[f"alpha_{i}" for i in range(controller.alpha_output.size())], unit="-",
                               period_s=controller.sampling_time_s),
        # What drives each admittance: the estimate, or its limited version.
        "force_input": log_port(builder, (position_admittance.F_a_limited_output if limit is not None
                                          else observer.F_ext_W_output),
                                labels=("F_x", "F_y", "F_z"), unit="N (W)", period_s=period),
    }
    if fully_actuated:
        specs["torque_input"] = log_port(
            builder, orientation.tau_a_limited_output if tilt is not None else observer.tau_ext_B_output,
            labels=("tau_x", "tau_y", "tau_z"), unit="N m (B)", period_s=period)
    return vehicle, specs


def run_loops(config: Ch6Config, vehicles, meshcat=None, label="ch6"):
    """Simulates one diagram holding every ``(name, params, fully_actuated)`` loop; returns (logs, rtf)."""
    config.validate()
    reference = config.reference.build()
    builder = DiagramBuilder()
    loops = []
    specs = {}
    for name, params, fully in vehicles:
        vehicle, s = add_interaction_loop(builder, config, params, reference, name=name, fully_actuated=fully,
                                          steps=config.interactions)
        loops.append((name, params, vehicle))
        specs.update({f"{name}/{k}": v for k, v in s.items()})
    visualizers = []
    if meshcat is not None:
        for name, _, vehicle in loops:
            visualizers.append(AddMeshcatVisualizer(builder, vehicle.scene_graph, meshcat, prefix=name))
    diagram = builder.Build()
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = reference.position(0.0)[0]

    def initialize(context):
        for _, params, vehicle in loops:
            vehicle.set_thesis_state(context, x0)

    sim = simulate(diagram, duration_s=config.duration_s, simulator_config=config.simulator_config,
                   initialize=initialize, visualizers=visualizers, label=label)
    logs = collect_logs(specs, sim.simulator.get_context())
    return logs, sim.real_time_factor


# --------------------------------------------------------------------------------------------------
# Metrics
# --------------------------------------------------------------------------------------------------
def applied_wrench_B(logs, name: str) -> np.ndarray:
    """(N, 6) applied interaction wrench [f_B; tau_B] from the logged [f_W; tau_B] and the attitude."""
    x = logs[f"{name}/x"].values
    w = logs[f"{name}/applied_W"].values
    out = w.copy()
    for k in range(len(x)):
        out[k, :3] = RollPitchYaw(x[k, RPY]).ToRotationMatrix().inverse().multiply(w[k, :3])
    return out


def window_names(steps) -> typing.List[str]:
    """``force`` / ``torque`` / ``both`` per step (by which parts are non-zero), suffixed when repeated."""
    names = []
    for s in steps:
        f, tau = np.any(np.asarray(s.force_N) != 0), np.any(np.asarray(s.torque_Nm) != 0)
        base = "both" if f and tau else ("force" if f else "torque")
        n = sum(1 for m in names if m.split("_")[0] == base)
        names.append(base if n == 0 else f"{base}_{n + 1}")
    return names


def tracking_errors(logs, name: str):
    """(|p - p_a| (N,), angle of R_a^T R (N,)) from the logs."""
    x = logs[f"{name}/x"].values
    p_a = logs[f"{name}/position_reference"].values[:, :3]
    rpy_a = logs[f"{name}/attitude_reference"].values[:, :3]
    return np.linalg.norm(x[:, P_W] - p_a, axis=1), orientation_errors(x[:, RPY], rpy_a)


def physical_u_max(config: Ch6Config, fully_actuated: bool) -> np.ndarray:
    """u_max [(rad/s)^2] of the real rotors (whatever bounds are flown)."""
    plain = dataclasses.replace(config, lift_rotor_bounds=False)
    return (plain.hexarotor() if fully_actuated else plain.quadrotor()).u_max


def requested_rotor_commands(wrench_cmd, params: MultirotorParams) -> np.ndarray:
    """(N, n) rotor commands the controller asks for, ``A^+ w`` before the allocation clips them."""
    allocation = RotorAllocation(params)
    return np.array([allocation.unclipped_command(w) for w in np.asarray(wrench_cmd, dtype=float)])


def wrench_ranges(params: MultirotorParams, rows: slice) -> np.ndarray:
    """Range (max - min) of each body-wrench component over the rotor box ``Jbar [u_min, u_max]^n``:
    ``sum_i |Jbar_ci| (u_max_i - u_min_i)`` (each component is linear in u, extreme at a corner)."""
    return np.abs(allocation_matrix(params)[rows]) @ (params.u_max - params.u_min)


def chattering_index(t, wrench_cmd, ranges, t0: float, t1: float) -> float:
    """Total variation per second over [t0, t1] of the commanded wrench, each component divided by its
    range over the real rotors' box (:func:`wrench_ranges`) and summed [1/s] (chapter 4's index, with
    the six wrench components of a fully actuated vehicle)."""
    inside = (t >= t0) & (t <= t1)
    w, tw = np.asarray(wrench_cmd)[inside], np.asarray(t)[inside]
    tv = np.sum(np.abs(np.diff(w, axis=0)), axis=0)
    return float(np.sum(tv / ranges) / (tw[-1] - tw[0]))


def settled_mask(t, outside, hold_s: float) -> np.ndarray:
    """True at the samples with no request outside the bounds in the last ``hold_s`` seconds (inclusive)."""
    t_out = np.asarray(t)[outside]
    if len(t_out) == 0:
        return np.ones(len(t), dtype=bool)
    k = np.searchsorted(t_out, t, side="right") - 1     # last outside sample at or before each t
    last = np.where(k >= 0, t_out[np.maximum(k, 0)], -np.inf)
    return np.asarray(t) - last > hold_s


def window_input_peaks(t, force_input, torque_input, t_on: float, t_off: float) -> typing.Tuple[float, float]:
    """(max |force input| [N], max |torque input| [N m]) of the admittances over [t_on + 1 s, t_off), after
    the observer's 1 s convergence (nan if the window is shorter; torque nan without orientation)."""
    late = (t >= t_on + 1.0) & (t < t_off)
    if not np.any(late):
        return math.nan, math.nan
    force = float(np.linalg.norm(force_input[late], axis=1).max())
    torque = math.nan if torque_input is None else float(np.linalg.norm(torque_input[late], axis=1).max())
    return force, torque


def displacement_along_force(t, p_W, force_W, t_on: float, t_off: float) -> typing.Tuple[float, float]:
    """(displacement p(t_off) - p(t_on) projected on the window's mean applied force direction [m], cosine
    of the angle between the two) (nan if no force is applied)."""
    inside = (t >= t_on) & (t < t_off)
    direction = np.mean(force_W[inside], axis=0)
    if not np.any(inside) or np.linalg.norm(direction) == 0.0:
        return math.nan, math.nan
    k_on = int(np.argmax(t >= t_on))
    k_off = int(np.argmax(t >= t_off)) if t[-1] >= t_off else len(t) - 1
    d = p_W[k_off] - p_W[k_on]
    unit = direction / np.linalg.norm(direction)
    along = float(d @ unit)
    return along, along / float(np.linalg.norm(d))


def loop_metrics(logs, config: Ch6Config, name: str, *, fully_actuated: bool) -> dict:
    t = logs[f"{name}/x"].t
    m = {}
    est = logs[f"{name}/estimate_B"].values
    applied = applied_wrench_B(logs, name)
    e_p, e_R = tracking_errors(logs, name)
    dev_p = logs[f"{name}/position_deviation"].values[:, :3]
    dev_theta = (logs[f"{name}/attitude_reference"].values[:, :3]
                 - logs[f"{name}/desired_attitude"].values[:, :3])
    after = t >= 1.0
    m["max_position_error_m"] = float(e_p[after].max())
    m["max_orientation_error_rad"] = float(e_R[after].max())
    m["rms_position_error_m"] = float(np.sqrt(np.mean(e_p[after] ** 2)))
    m["rms_orientation_error_rad"] = float(np.sqrt(np.mean(e_R[after] ** 2)))
    m["saturated_fraction"] = float(np.mean(np.any(logs[f"{name}/saturation"].values != 0, axis=1)))
    flown = config.hexarotor() if fully_actuated else config.quadrotor()
    u = requested_rotor_commands(logs[f"{name}/wrench_cmd"].values, flown)
    u_phys = float(np.min(physical_u_max(config, fully_actuated)))
    m["rotor_command_min"] = float(u.min())
    m["rotor_command_max_over_u_max"] = float(u.max() / u_phys)
    outside = np.any((u < 0) | (u > u_phys), axis=1)
    m["outside_physical_bounds_fraction"] = float(np.mean(outside))
    settled = after & settled_mask(t, outside, 0.5)
    m["max_position_error_within_bounds_m"] = float(e_p[settled].max()) if np.any(settled) else math.nan
    m["max_orientation_error_within_bounds_rad"] = float(e_R[settled].max()) if np.any(settled) else math.nan
    flown_u = logs[f"{name}/rotor_command"].values
    m["flown_rotor_command_min"] = float(flown_u.min())
    m["flown_rotor_command_max_over_u_max"] = float(flown_u.max() / u_phys)
    plain = dataclasses.replace(config, lift_rotor_bounds=False)
    fast = logs[f"{name}/wrench_cmd_fast"]
    m["chattering_index"] = chattering_index(
        fast.t, fast.values, wrench_ranges(plain.hexarotor() if fully_actuated else plain.quadrotor(),
                                           slice(0, 6) if fully_actuated else slice(2, 6)), 1.0, t[-1])
    force_input = logs[f"{name}/force_input"].values
    torque_input = logs[f"{name}/torque_input"].values if fully_actuated else None
    p_W = logs[f"{name}/x"].values[:, P_W]
    applied_W = logs[f"{name}/applied_W"].values
    for wname, s in zip(window_names(config.interactions), config.interactions):
        t_on, t_off = s.t_start_s, min(s.t_end_s, t[-1])
        inside = (t >= t_on) & (t < t_off)
        if not np.any(inside):
            continue
        k_on = int(np.argmax(t >= t_on))
        k_off = int(np.argmax(t >= t_off)) if t[-1] >= t_off else len(t) - 1
        m[f"{wname}_delta_p_ref_m"] = float(np.linalg.norm(dev_p[k_off] - dev_p[k_on]))
        m[f"{wname}_delta_theta_ref_rad"] = float(np.linalg.norm(dev_theta[k_off] - dev_theta[k_on]))
        m[f"{wname}_max_position_error_m"] = float(e_p[inside].max())
        m[f"{wname}_max_orientation_error_rad"] = float(e_R[inside].max())
        late = inside & (t >= t_on + 1.0)
        if np.any(late):
            m[f"{wname}_max_position_error_after_1s_m"] = float(e_p[late].max())
            m[f"{wname}_max_orientation_error_after_1s_rad"] = float(e_R[late].max())
        dt = float(np.median(np.diff(t)))
        m[f"{wname}_outside_bounds_s"] = float(np.count_nonzero(outside & inside) * dt)
        m[f"{wname}_outside_bounds_last_s"] = (float(t[outside & inside][-1] - t_on)
                                               if np.any(outside & inside) else 0.0)
        f_peak, tau_peak = window_input_peaks(t, force_input, torque_input, t_on, t_off)
        if math.isfinite(f_peak):
            m[f"{wname}_window_max_force_input_N"] = f_peak
        if math.isfinite(tau_peak):
            m[f"{wname}_window_max_torque_input_Nm"] = tau_peak
        along, cosine = displacement_along_force(t, p_W, applied_W[:, :3], t_on, t_off)
        if math.isfinite(along):
            m[f"{wname}_displacement_along_force_m"] = along
            m[f"{wname}_displacement_force_cosine"] = cosine
        # Estimate vs applied: components the step applies (in B; its B-frame steps are constant in B).
        ref = applied[inside]
        cols = [c for c in range(6) if np.max(np.abs(ref[:, c])) > 0]
        if not fully_actuated:
            cols = [c for c in cols if c < 3]
        if not cols:
            continue
        ratio = est[inside][:, cols] / ref[:, cols]
        reached = np.all(ratio >= 0.95, axis=1)
        m[f"{wname}_estimate_t95_s"] = float(t[inside][np.argmax(reached)] - t_on) if reached.any() else math.inf
        late = t[inside] >= t_on + 1.0
        if not np.any(late):
            continue
        norm = np.linalg.norm(ref[late][:, cols], axis=1)
        err = np.linalg.norm(est[inside][late][:, cols] - ref[late][:, cols], axis=1)
        m[f"{wname}_estimate_rel_error_after_1s"] = float(np.max(err / norm))
    return m


# --------------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------------
def reference_figure(logs, name: str, title: str):
    """Fig. 6.5: admittance reference position, orientation and their first two derivatives."""
    t = logs[f"{name}/x"].t
    p = logs[f"{name}/position_reference"].values
    a = logs[f"{name}/attitude_reference"].values
    fig, axes = figure(3, 2, title=title, width=12)
    for row, (k, unit) in enumerate(((0, "m"), (3, "m/s"), (6, "m/s^2"))):
        plot_series(axes[row, 0], t, p[:, k:k + 3], labels=["x_a", "y_a", "z_a"],
                    ylabel=["p_a", "p_a'", "p_a''"][row] + f" [{unit}]")
    for row, (k, unit) in enumerate(((0, "rad"), (3, "rad/s"), (6, "rad/s^2"))):
        plot_series(axes[row, 1], t, a[:, k:k + 3], labels=["phi_a", "theta_a", "psi_a"],
                    ylabel=["Theta_a", "Theta_a'", "Theta_a''"][row] + f" [{unit}]")
    return fig


def response_figure(logs, name: str, title: str):
    """Fig. 6.6: position, orientation, tracking errors, applied (dashed) and estimated wrench (B)."""
    t = logs[f"{name}/x"].t
    x = logs[f"{name}/x"].values
    p_a = logs[f"{name}/position_reference"].values[:, :3]
    rpy_a = logs[f"{name}/attitude_reference"].values[:, :3]
    est = logs[f"{name}/estimate_B"].values
    applied = applied_wrench_B(logs, name)
    fig, axes = figure(3, 2, title=title, width=12)
    plot_series(axes[0, 0], t, x[:, P_W], labels=["x", "y", "z"], ylabel="p [m]")
    plot_series(axes[0, 1], t, x[:, RPY], labels=["roll", "pitch", "yaw"], ylabel="Theta [rad]")
    plot_series(axes[1, 0], t, x[:, P_W] - p_a, labels=["e_x", "e_y", "e_z"], ylabel="e_p [m]")
    plot_series(axes[1, 1], t, x[:, RPY] - rpy_a, labels=["e_phi", "e_theta", "e_psi"], ylabel="e_Theta [rad]")
    plot_series(axes[2, 0], t, est[:, :3], labels=["f_x est", "f_y est", "f_z est"], ylabel="F_int (B) [N]")
    plot_series(axes[2, 0], t, applied[:, :3], labels=["f_x", "f_y", "f_z"], ylabel="F_int (B) [N]",
                styles=["--"] * 3)
    plot_series(axes[2, 1], t, est[:, 3:], labels=["tau_x est", "tau_y est", "tau_z est"],
                ylabel="tau_int (B) [N m]")
    plot_series(axes[2, 1], t, applied[:, 3:], labels=["tau_x", "tau_y", "tau_z"], ylabel="tau_int (B) [N m]",
                styles=["--"] * 3)
    return fig


def comparison_figure(logs, names, title: str):
    """Fig. 6.7: position and orientation of each vehicle under the same force."""
    fig, axes = figure(len(names), 2, title=title, width=12)
    for row, name in enumerate(names):
        t = logs[f"{name}/x"].t
        x = logs[f"{name}/x"].values
        plot_series(axes[row, 0], t, x[:, P_W], labels=["x", "y", "z"], ylabel=f"{name} p [m]")
        plot_series(axes[row, 1], t, x[:, RPY], labels=["roll", "pitch", "yaw"], ylabel=f"{name} Theta [rad]")
    # One attitude scale for all vehicles, so that a still attitude looks still (as in Fig. 6.7).
    low = min(ax.get_ylim()[0] for ax in axes[:, 1])
    high = max(ax.get_ylim()[1] for ax in axes[:, 1])
    for ax in axes[:, 1]:
        ax.set_ylim(low, high)
    return fig


# --------------------------------------------------------------------------------------------------
# Builders
# --------------------------------------------------------------------------------------------------
def run_hri(config: Ch6Config, meshcat=None) -> ScenarioResult:
    logs, rtf = run_loops(config, [("hexarotor", config.hexarotor(), True)], meshcat, label="ch6 hri")
    metrics = loop_metrics(logs, config, "hexarotor", fully_actuated=True)
    metrics["real_time_factor"] = rtf
    figures = {
        "fig_6_5_admittance_reference": reference_figure(
            logs, "hexarotor", "Fig. 6.5: admittance reference (6.15), (6.16)"),
        "fig_6_6_response": response_figure(
            logs, "hexarotor", "Fig. 6.6: pose, tracking errors, applied (dashed) / estimated wrench"),
    }
    return ScenarioResult(name="ch6_hri", metrics=metrics, logs=logs, figures=figures)


def tilt_changes(logs, name: str, t_on: float, t_until: float) -> typing.Tuple[float, float]:
    """(max |roll - roll(t_on)|, max |pitch - pitch(t_on)|) over [t_on, t_until] [rad]."""
    t = logs[f"{name}/x"].t
    rpy = logs[f"{name}/x"].values[:, RPY]
    k_on = int(np.argmax(t >= t_on))
    win = (t >= t_on) & (t <= t_until)
    if not np.any(win):
        return math.nan, math.nan
    d = np.abs(rpy[win] - rpy[k_on])
    return float(d[:, 0].max()), float(d[:, 1].max())


def run_comparison(config: Ch6Config, meshcat=None) -> ScenarioResult:
    names = ("hexarotor", "quadrotor")
    logs, rtf = run_loops(config, [("hexarotor", config.hexarotor(), True),
                                   ("quadrotor", config.quadrotor(), False)], meshcat, label="ch6 compare")
    metrics = {"real_time_factor": rtf}
    t_on = min(s.t_start_s for s in config.interactions)
    t_off = max(s.t_end_s for s in config.interactions)
    t_until = min(t_off + 5.0, config.duration_s)
    for name in names:
        m = loop_metrics(logs, config, name, fully_actuated=(name == "hexarotor"))
        metrics.update({f"{name}_{k}": v for k, v in m.items()})
        roll, pitch = tilt_changes(logs, name, t_on, t_until)
        metrics[f"{name}_max_roll_change_rad"] = roll
        metrics[f"{name}_max_pitch_change_rad"] = pitch
        metrics[f"{name}_max_tilt_change_rad"] = max(roll, pitch)
    figures = {"fig_6_7_comparison": comparison_figure(
        logs, names, "Fig. 6.7: fully actuated hexarotor vs underactuated quadrotor, same force")}
    return ScenarioResult(name="ch6_fully_vs_underactuated", metrics=metrics, logs=logs, figures=figures)


def stc_params(astc: FullyActuatedAstcParams, alpha) -> FullyActuatedAstcParams:
    """The same controller with adaptation off and the super-twisting gains fixed to ``alpha`` (6)."""
    st = dataclasses.replace(astc.super_twisting, adaptive=False, alpha_initial=tuple(float(a) for a in alpha))
    return dataclasses.replace(astc, super_twisting=st)


def run_astc_vs_stc(config: Ch6Config, meshcat=None) -> ScenarioResult:
    """The sec 6.4.1 run with the ASTC, then with the STC whose fixed gains are the ASTC's peak alpha per
    channel (max over every controller sample of that run); metrics suffixed ``_astc`` / ``_stc``, and
    ``stc_alpha_<k>`` the gains used."""
    logs_astc, rtf_astc = run_loops(config, [("hexarotor", config.hexarotor(), True)], meshcat, label="ch6 astc")
    peak = logs_astc["hexarotor/alpha_fast"].values.max(axis=0)
    stc_config = dataclasses.replace(config, astc=stc_params(config.astc, peak))
    logs_stc, rtf_stc = run_loops(stc_config, [("hexarotor", stc_config.hexarotor(), True)], None, label="ch6 stc")
    metrics, logs = {}, {}
    for suffix, lg, rtf in (("astc", logs_astc, rtf_astc), ("stc", logs_stc, rtf_stc)):
        m = loop_metrics(lg, config, "hexarotor", fully_actuated=True)
        m["real_time_factor"] = rtf
        metrics.update({f"{k}_{suffix}": v for k, v in m.items()})
        logs.update({f"{k}_{suffix}": v for k, v in lg.items()})
    metrics.update({f"stc_alpha_{k}": float(a) for k, a in enumerate(peak)})
    return ScenarioResult(name="ch6_astc_vs_stc", metrics=metrics, logs=logs)


BUILDERS = {
    "ch6_hri": Builder(Ch6Config, run_hri,
                       "Fully actuated hexarotor: interaction wrench observer, 6-DoF admittance, ASTC (sec 6.4.1)"),
    "ch6_fully_vs_underactuated": Builder(
        Ch6Config, run_comparison,
        "Hexarotor vs quadrotor (same dynamics, comparable gains) under the same interaction force (sec 6.4.2)"),
    "ch6_astc_vs_stc": Builder(
        Ch6Config, run_astc_vs_stc,
        "The sec 6.4.1 run with the fully actuated ASTC and with the STC fixed at the ASTC's peak gains"),
}
