"""The schema of one vehicle's closed loop: what :func:`~drake_hri.station.AddVehicleLoop` wires.

Every polymorphic part is a ``typing.Union`` of dataclasses chosen in YAML by its tag, as in Drake's
``examples/hardware_sim``::

    vehicle: !Preset {name: thesis_table_3_1}
    reference: !Circle {center_m: [0, 0, 1], radius_m: 1.5, speed_mps: 0.3, ramp_s: 5.0}
    measurement: !SampledState {period_s: 0.008}
    observer: {period_s: 0.008, gains_per_s: [5, 5, 5, 5, 5, 5]}
    ring: {num_sensors: 8}
    splitter: {period_s: 0.008}
    interaction_filter: {time_constant_s: 0.35, period_s: 0.008}
    admittance: {mass_kg: 1.5, damping_Nspm: 1.0, stiffness_Npm: 0.0, period_s: 0.008}
    controller: !Geometric {gains: {period_s: 0.008}}
    disturbances:
      - !Push {t_start_s: 15, t_end_s: 17, angle_deg: 90, inward_N: 2, ramp_s: 0.4}

The parts embed the systems' own parameter dataclasses (``MomentumObserverParams``, ``AstcParams``, ...);
their defaults are the thesis tables. Units are SI and in every field name.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from drake_hri.admittance import AdmittanceParams, InteractionLowPassParams, OrientationAdmittanceParams
from drake_hri.control.astc import AstcParams, FullyActuatedAstcParams
from drake_hri.control.feedback_linearization import FeedbackLinearizationGains
from drake_hri.control.geometric import GeometricControllerParams
from drake_hri.control.near_hover import NearHoverGains
from drake_hri.disturbances import ButtonPress, RingPush, WindGustConfig, WrenchStep
from drake_hri.observers import MomentumObserverParams
from drake_hri.sensors import MeasurementNoise
from drake_hri.splitter import WrenchSplitterParams


def _vec(n, *values):
    return dataclasses.field(default_factory=lambda: list(values) if values else [0.0] * n)


# --------------------------------------------------------------------------------------------------
# Vehicles
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Preset:
    """A vehicle preset of :class:`~drake_hri.params.MultirotorParams` (``thesis_table_2_1``, ...).

    Args:
        name: the preset (``MultirotorParams.preset``).
        lift_rotor_bounds: fly with u in [-10 u_max, 10 u_max] instead of the preset's [u_min, u_max], as the
            thesis' Matlab simulations evidently do for chapters 5 and 6 (docs/deviations.md); the analyses
            still report the commands against the real bounds.
    """

    name: str = "thesis_table_2_1"
    lift_rotor_bounds: bool = False


@dataclasses.dataclass
class SameDynamicsQuadrotor:
    """A '+' quadrotor with the mass, inertia, k_f and k_m of ``like`` and the given arm length (sec 6.4.2).

    Args:
        like: the preset whose dynamics it copies.
        arm_length_m: its arm length [m].
        lift_rotor_bounds: as in :class:`Preset`.
    """

    like: str = "thesis_table_6_1"
    arm_length_m: float = 0.4
    lift_rotor_bounds: bool = False


@dataclasses.dataclass
class TiltedHexarotor:
    """The chapter-5 hexarotor in configuration (b) with tilts ``alpha_deg``, ``beta_deg`` (sec 5.4-5.7).

    Args:
        base: ``sec_5_5`` (table 5.2's mass, inertia, k_f, k_m with L = 0.4 m, the sec 5.5 simulations) or
            ``table_5_2`` (the prototype).
        alpha_deg, beta_deg: the tilts [deg] (``tilt_source: given``).
        tilt_source: ``given``, or ``optimized``: the least-effort configuration-(b) tilts that keep every
            rotor command in [optimizer_margin x hover share, u_max] along the loop's reference and
            disturbances (drake_hri.design.optimize_tilts, (5.26)-(5.29)).
        lift_rotor_bounds: as in :class:`Preset`.
        optimizer_margin: lower rotor bound of the optimisation as a fraction of the hover share.
        optimizer_sample_period_s: time step of the trajectory samples the optimisation sees [s].
    """

    base: str = "sec_5_5"
    alpha_deg: float = 13.6
    beta_deg: float = 10.6
    tilt_source: str = "given"
    lift_rotor_bounds: bool = False
    optimizer_margin: float = 0.1
    optimizer_sample_period_s: float = 0.25


VehicleSpec = typing.Union[Preset, SameDynamicsQuadrotor, TiltedHexarotor]


# --------------------------------------------------------------------------------------------------
# References
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Hover:
    """Hold ``position_m`` [m, W] at roll, pitch, yaw ``rpy_rad`` [rad]."""

    position_m: typing.List[float] = _vec(3, 0.0, 0.0, 1.0)
    rpy_rad: typing.List[float] = _vec(3)


@dataclasses.dataclass
class Waypoints:
    """Rest-to-rest minimum-snap moves through ``points_m`` (:class:`~drake_hri.trajectories.WaypointReference`).

    Args:
        points_m: the waypoints [m, W], at least two.
        rpys_rad: Euler angles per waypoint [rad] in ``euler_order`` (empty: level, zero yaw).
        v_max_mps, a_max_mps2: speed and acceleration limits (0: nothing moves in position).
        rate_max_radps, accel_max_radps2: Euler-angle rate and acceleration limits (0: no rotation).
        dwell_s: rest at each intermediate waypoint [s]; start_s: start of the first move [s].
        euler_order: "ZYX" (thesis (2.2)) or "XYZ" (sec 5.5.1).
    """

    points_m: typing.List[typing.List[float]] = dataclasses.field(default_factory=list)
    rpys_rad: typing.List[typing.List[float]] = dataclasses.field(default_factory=list)
    v_max_mps: float = 0.0
    a_max_mps2: float = 0.0
    rate_max_radps: float = 0.0
    accel_max_radps2: float = 0.0
    dwell_s: float = 0.0
    start_s: float = 0.0
    euler_order: str = "ZYX"


@dataclasses.dataclass
class Circle:
    """A horizontal circle of ``radius_m`` around ``center_m`` at ``speed_mps``, ramped in over ``ramp_s``."""

    center_m: typing.List[float] = _vec(3, 0.0, 0.0, 1.0)
    radius_m: float = 1.5
    speed_mps: float = 0.3
    ramp_s: float = 5.0


@dataclasses.dataclass
class Sinusoid:
    """Per-axis sinusoid ``offset + A sin(w t + phase)`` [m, W] and a yaw sinusoid, ramped in over ``ramp_s``."""

    amplitude_m: typing.List[float] = _vec(3, 1.0, 1.0, 0.0)
    frequency_radps: typing.List[float] = _vec(3, 1.9, 1.9, 0.0)
    phase_rad: typing.List[float] = _vec(3, 0.0, math.pi / 2, 0.0)
    offset_m: typing.List[float] = _vec(3, 0.0, 0.0, 1.0)
    yaw_amplitude_rad: float = 0.0
    yaw_frequency_radps: float = 0.0
    yaw_offset_rad: float = 0.0
    ramp_s: float = 0.0


ReferenceSpec = typing.Union[Hover, Waypoints, Circle, Sinusoid]


# --------------------------------------------------------------------------------------------------
# Measurement
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class TrueState:
    """The controller reads the plant's state itself (no noise, no delay)."""


@dataclasses.dataclass
class SampledState:
    """A zero-order-held state estimate every ``period_s`` with seeded Gaussian noise
    (:class:`~drake_hri.sensors.StateMeasurement`): a controller at the same rate reads the previous sample.
    The observer and splitter read it too."""

    period_s: float = 0.008
    noise: MeasurementNoise = dataclasses.field(default_factory=MeasurementNoise)


@dataclasses.dataclass
class NoisyState:
    """Noise redrawn every ``period_s`` and added with no delay (:class:`~drake_hri.sensors.AdditiveNoise`),
    on the state and, for controllers that read it (the ASTC), on the plant's acceleration p'' with standard
    deviation ``acceleration_std_mps2`` (seed ``noise.seed + 1``)."""

    period_s: float = 1e-3
    noise: MeasurementNoise = dataclasses.field(default_factory=MeasurementNoise)
    acceleration_std_mps2: float = 0.0


MeasurementSpec = typing.Union[TrueState, SampledState, NoisyState]


# --------------------------------------------------------------------------------------------------
# Controllers
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class HoverCommand:
    """Open loop: the constant least-effort ``u_hover`` with ``Jbar u_hover = [0, 0, m g, 0, 0, 0]``."""


@dataclasses.dataclass
class NearHover:
    """Near-hovering PD control (2.26)-(2.32), with the observer's compensation (2.34)-(2.44) if
    ``compensate`` (needs ``observer``)."""

    gains: NearHoverGains = dataclasses.field(default_factory=NearHoverGains)
    compensate: bool = True


@dataclasses.dataclass
class Geometric:
    """Geometric control on SO(3) (3.22)-(3.27); its disturbance feedforward reads the splitter's
    ``wrench_dis_B`` when there is a splitter, else the observer's ``wrench_ext_B``, else zero."""

    gains: GeometricControllerParams = dataclasses.field(default_factory=GeometricControllerParams)


@dataclasses.dataclass
class Astc:
    """The adaptive super-twisting controller of the quadrotor (4.23)-(4.28), table 4.1.

    Args:
        params: the controller's parameters.
        model_mass_error, model_inertia_error: the controller's m and I_B are the plant's times (1 + error).
        acceleration: where p'' comes from: ``accelerometer`` (the plant's acceleration, with the
            measurement's ``acceleration_std_mps2`` noise) or ``observer`` (the model (R f_B + F_ext_W) / m
            - g e_z from the produced wrench and the observer's estimate: the chapter-2 observer fed forward).
    """

    params: AstcParams = dataclasses.field(default_factory=AstcParams)
    model_mass_error: float = 0.0
    model_inertia_error: float = 0.0
    acceleration: str = "accelerometer"


@dataclasses.dataclass
class Stc(Astc):
    """The standard super-twisting controller: the ASTC's surfaces with adaptation off and the fixed gains
    ``alpha`` (sec 4.4.3)."""

    alpha: typing.List[float] = _vec(4, 20.0, 20.0, 20.0, 2.0)


@dataclasses.dataclass
class FeedbackLinearization:
    """Exact feedback linearisation of the fully actuated hexarotor (5.17)-(5.23).

    Args:
        gains: (5.20), (5.23) gains.
        period_s: controller period [s]; 0 evaluates the law continuously.
    """

    gains: FeedbackLinearizationGains = dataclasses.field(default_factory=FeedbackLinearizationGains)
    period_s: float = 1e-3


@dataclasses.dataclass
class FullyActuatedAstc:
    """The fully actuated ASTC (6.27)-(6.35), table 6.1."""

    params: FullyActuatedAstcParams = dataclasses.field(default_factory=FullyActuatedAstcParams)


@dataclasses.dataclass
class FullyActuatedStc(FullyActuatedAstc):
    """The fully actuated standard super-twisting controller: the fully actuated ASTC's surfaces with adaptation
    off and the fixed gains ``alpha`` (k = 0..5: x, y, z, then the body axes), as :class:`Stc` for chapter 4."""

    alpha: typing.List[float] = _vec(6, 20.0, 20.0, 20.0, 2.0, 2.0, 2.0)


ControllerSpec = typing.Union[HoverCommand, NearHover, Geometric, Astc, Stc, FeedbackLinearization,
                              FullyActuatedAstc, FullyActuatedStc]

#: The rotor allocations a loop may fly (``VehicleLoopConfig.allocation``).
ALLOCATIONS = ("clip", "torque_priority")


# --------------------------------------------------------------------------------------------------
# Limits of the admittances (beyond the thesis: drake_hri.wrench_set)
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class RotorBoxLimit:
    """Limit the position admittance so that the reference never needs a wrench outside the flown rotor box
    (:class:`~drake_hri.wrench_set.RotorWrenchSet`, fully actuated vehicles); it reads the attitude reference
    the controller follows and the observer's tau_ext_B.

    Args:
        margin: fraction of each rotor's range kept free for the feedback, in [0, 0.5).
    """

    margin: float = 0.1


@dataclasses.dataclass
class ThrustTiltLimit:
    """Limit the position admittance to the thrust range and a tilt bound of an underactuated vehicle
    (:class:`~drake_hri.wrench_set.ThrustTiltSet`).

    Args:
        margin: fraction of the rotors' range kept free for the feedback, in [0, 0.5).
        max_tilt_rad: the tilt bound [rad].
    """

    margin: float = 0.1
    max_tilt_rad: float = 0.5


AdmittanceLimitSpec = typing.Union[RotorBoxLimit, ThrustTiltLimit]


@dataclasses.dataclass
class HoverTiltLimit:
    """Bound the orientation admittance's reference roll and pitch (:class:`~drake_hri.admittance.TiltLimit`)
    at the largest box where hover stays inside the flown rotor box with margin ``hover_margin``
    (:meth:`~drake_hri.wrench_set.RotorWrenchSet.max_hover_tilt_rad`).

    Args:
        hover_margin: the margin of that hover set, in [0, 0.5) (larger than the position limit's, so the
            position keeps room at the tilt bound).
        brake_accel_radps2: the deceleration with which the reference attitude stops at the bound [rad/s^2].
    """

    hover_margin: float = 0.1
    brake_accel_radps2: float = 1.0


# --------------------------------------------------------------------------------------------------
# Disturbances and the human
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Gust(WindGustConfig):
    """A seeded bounded gust (:class:`~drake_hri.disturbances.WindGustConfig`)."""


@dataclasses.dataclass
class Push(RingPush):
    """A human push on a ring point (:class:`~drake_hri.disturbances.RingPush`); buttons follow from the
    ring model."""


@dataclasses.dataclass
class Press(ButtonPress):
    """Buttons held pressed whatever force acts (:class:`~drake_hri.disturbances.ButtonPress`, HIL)."""


DisturbanceSpec = typing.Union[WrenchStep, Gust, Push, Press]


#: Most buttons a ring may have (the station's check): the split's program and the logs grow with every
#: button, and a few hundred take gigabytes.
MAX_RING_SENSORS = 64


@dataclasses.dataclass
class RingSpec:
    """The sensor ring of push buttons on the vehicle's ring (sec 3.2.3, 3.4).

    Args:
        num_sensors: buttons, evenly spaced from x_B (s_1 at 0 deg), in [1, 64].
        activation_threshold_N: F_sa [N], the force that closes a button (docs/deviations.md).
        radius_m: the ring's radius [m]; 0 takes the vehicle's own (table 3.1: 0.34 m), a vehicle without a
            ring gets one of this radius.
    """

    num_sensors: int = 8
    activation_threshold_N: float = 0.1
    radius_m: float = 0.0


@dataclasses.dataclass
class InitialState:
    """Where the vehicle starts: at rest at the reference's pose at t = 0, moved by ``position_offset_m``
    [m, W] (an initial tracking error)."""

    position_offset_m: typing.List[float] = _vec(3)


# --------------------------------------------------------------------------------------------------
# The loop
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class VehicleLoopConfig:
    """One vehicle and its loop (see the module docstring and :func:`~drake_hri.station.AddVehicleLoop`).

    Args:
        vehicle: the plant (:class:`Preset`, :class:`SameDynamicsQuadrotor`, :class:`TiltedHexarotor`).
        reference: the desired trajectory.
        initial_state: where it starts.
        rotor_time_constant_s: first-order motor lag [s] (0: instantaneous rotors, as the thesis assumes).
        measurement: what the controller reads (:class:`TrueState`, :class:`SampledState`,
            :class:`NoisyState`).
        observer: the momentum observer (2.17)-(2.22), (6.8)-(6.13), or none. It reads the
            :class:`SampledState` measurement; with another measurement, its own noise-free sample at its
            period.
        ring, splitter, interaction_filter: the sensor ring, the wrench-split QP (3.19) and the low-pass
            (3.20) of chapter 3 (the splitter needs the ring and the observer).
        admittance: the position admittance (3.21), (6.15), driven by the filtered interaction force of the
            splitter, or by the observer's whole F_ext_W without a splitter (chapter 6).
        admittance_limit: limit the position admittance to what the rotors can produce
            (:class:`RotorBoxLimit`, :class:`ThrustTiltLimit`), or none (the thesis' admittance).
        orientation_admittance: the orientation admittance (6.16), driven by the observer's tau_ext_B.
        orientation_tilt_limit: bound its reference roll and pitch (:class:`HoverTiltLimit`), or none.
        controller: the control law.
        allocation: ``clip`` (:class:`~drake_hri.control.allocation.RotorAllocation`, each rotor clipped to its
            bounds) or ``torque_priority`` (:class:`~drake_hri.wrench_set.TorquePriorityAllocation`, fully
            actuated vehicles: a request outside the rotor box gives up force before torque).
        disturbances: wind steps and gusts, human pushes and button presses.
        disturbance_frame_sample_s: the H- and B-frame loads read the attitude from a noise-free sample held
            for this period [s] (keeps the state conversion out of every integrator stage); 0 reads the
            plant state continuously.
    """

    vehicle: VehicleSpec = dataclasses.field(default_factory=Preset)
    reference: ReferenceSpec = dataclasses.field(default_factory=Hover)
    initial_state: InitialState = dataclasses.field(default_factory=InitialState)
    rotor_time_constant_s: float = 0.0
    measurement: MeasurementSpec = dataclasses.field(default_factory=TrueState)
    observer: typing.Optional[MomentumObserverParams] = None
    ring: typing.Optional[RingSpec] = None
    splitter: typing.Optional[WrenchSplitterParams] = None
    interaction_filter: typing.Optional[InteractionLowPassParams] = None
    admittance: typing.Optional[AdmittanceParams] = None
    admittance_limit: typing.Optional[AdmittanceLimitSpec] = None
    orientation_admittance: typing.Optional[OrientationAdmittanceParams] = None
    orientation_tilt_limit: typing.Optional[HoverTiltLimit] = None
    controller: ControllerSpec = dataclasses.field(default_factory=HoverCommand)
    allocation: str = "clip"
    disturbances: typing.List[DisturbanceSpec] = dataclasses.field(default_factory=list)
    disturbance_frame_sample_s: float = 0.0

    def wrench_steps(self) -> typing.List[WrenchStep]:
        return [d for d in self.disturbances if type(d) is WrenchStep]

    def gusts(self) -> typing.List[Gust]:
        return [d for d in self.disturbances if isinstance(d, Gust)]

    def pushes(self) -> typing.List[Push]:
        return [d for d in self.disturbances if isinstance(d, Push)]

    def presses(self) -> typing.List[Press]:
        return [d for d in self.disturbances if isinstance(d, Press)]


def as_array(values, shape, name: str) -> np.ndarray:
    """``values`` as a float array of ``shape``, or ValueError naming ``name``."""
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {values!r}: must be numbers of shape {shape}") from None
    if out.shape != shape or not np.all(np.isfinite(out)):
        raise ValueError(f"{name} = {values!r}: must be finite numbers of shape {shape}")
    return out
