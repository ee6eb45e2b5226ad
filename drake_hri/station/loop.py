"""One vehicle's closed loop, wired from a :class:`~drake_hri.station.config.VehicleLoopConfig`.

::

    reference ──► (admittance, orientation admittance) ──► controller ──wrench_cmd──► RotorAllocation ──u──►┐
                        ▲ F_a / tau_a                     ▲ x_meas  ▲ wrench_dis/ext    │ produced_wrench_B  │
                        │                                 │         │                   ▼                   ▼
    (interaction_filter ◄── splitter ◄── ring) ◄── observer ◄──────┴── measurement ◄── x ◄── multirotor plant
                                                                           disturbances (steps, gusts, human) ─┘

Every system is named ``<name>/<role>`` and every logged signal ``<name>/<signal>``, so several loops share one
diagram. The observer is fed the wrench the rotors really produce (after saturation), never the request. The
allocation clips each rotor (``RotorAllocation``) or, with ``allocation: torque_priority``, gives up force before
torque (``TorquePriorityAllocation``); ``admittance_limit`` and ``orientation_tilt_limit`` keep the admittances'
references inside the rotors' wrench set (``drake_hri.wrench_set``): a ``RotorWrenchSet`` limit also reads the
attitude reference the controller follows and the observer's tau_ext_B.
"""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.common import RandomDistribution
from pydrake.systems.primitives import (Adder, AffineSystem, ConstantVectorSource, LinearTransformDensity,
                                        LogVectorOutput, MatrixGain, Multiplexer, Sine, TrajectorySource)

from drake_hri.admittance import (Admittance, AdmittanceSystems, InteractionLowPassSystems, OrientationAdmittance,
                                  OrientationAdmittanceSystems, TiltLimit)
from drake_hri.control.allocation import add_rotor_allocation
from drake_hri.control.astc import AdaptiveSuperTwistingController, FullyActuatedAstcController
from drake_hri.control.feedback_linearization import FeedbackLinearizationController
from drake_hri.control.geometric import GeometricController
from drake_hri.control.near_hover import NearHoverController
from drake_hri.disturbances import (ExternalWrenchSchedule, FrameRotations, GustForce, HumanContact, StepsForce,
                                    WindGust, generalized_force_of_steps, gust_generalized_force)
from drake_hri.geometry import allocation_properties, hover_command
from drake_hri.observers import MomentumObserver
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, Multirotor, P_W, RPY, STATE_SIZE
from drake_hri.sensors import ContactSensorLayout, MeasurementSystems, SensorRing, add_measurements
from drake_hri.splitter import WrenchSplitter
from drake_hri.station import config as cfg
from drake_hri.station.parts import make_reference, physical_params, vehicle_params
from drake_hri.station.model_acceleration import ModelAcceleration
from drake_hri.systems_util import published_selector
from drake_hri.trajectories import ReferenceSystems
from drake_hri.validation import non_negative
from drake_hri.wrench_set import RotorWrenchSet, ThrustTiltSet, add_torque_priority_allocation

STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")
WRENCH_LABELS = ("f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z")
POSITION_REFERENCE_LABELS = tuple(f"{d}{a}" for d in ("p_", "v_", "a_", "j_", "s_") for a in "xyz")
ATTITUDE_REFERENCE_LABELS = tuple(f"{d}{a}" for d in ("", "rate_", "acc_", "w_", "wdot_")
                                  for a in ("roll", "pitch", "yaw"))


@dataclasses.dataclass
class LogSpec:
    """A logged signal: the sink that samples it, its column labels and unit; in the station's logs the
    sink samples every signal of the loop logged at the same period side by side (one ``Multiplexer``, one
    ``VectorLogSink``, one publish event), this signal being its rows ``columns`` (a slice, or the indices of
    a block), fed by ``input_port``. A block of a system's published state is sampled in that state (read
    once for all its logged blocks; without a Multiplexer where it is all the period logs) and its
    ``input_port`` is None; so it is for a signal derived without samples (a loop's zero disturbance truth)."""

    sink: typing.Any
    labels: typing.Tuple[str, ...]
    unit: str
    columns: typing.Any = dataclasses.field(default_factory=lambda: slice(None))
    input_port: typing.Any = None
    #: ``derive(t, samples)`` maps the sample times (k) and the logged samples (k, columns) to the signal's
    #: (the saturation flags are logged as the unclipped command, a C++ output, and the disturbances' truth
    #: as the state their sources read, and derived from them here); None: the samples are the signal.
    derive: typing.Optional[typing.Callable] = None

    def read(self, context):
        """The samples logged so far in ``context``, as a :class:`~drake_hri.analysis.TimeSeries`."""
        from drake_hri.analysis import TimeSeries
        log = self.sink.FindLog(context)
        t, values = log.sample_times().copy(), log.data()[self.columns].T.copy()
        return TimeSeries(t=t, values=values if self.derive is None else self.derive(t, values),
                          labels=self.labels, unit=self.unit)


@dataclasses.dataclass
class VehicleLoop:
    """Handles of one loop added by :func:`AddVehicleLoop`.

    Attributes:
        name: the loop's name (prefix of its systems and logs).
        config: its :class:`~drake_hri.station.config.VehicleLoopConfig`.
        params: the vehicle flown (rotor bounds as flown); ``physical_params``: the real one.
        multirotor: the plant's handles (:class:`~drake_hri.plant.Multirotor`).
        reference: the desired trajectory (:class:`~drake_hri.trajectories.Reference`).
        systems: every added system by role (``controller``, ``observer``, ``splitter``, ...).
        signals: every output port worth logging by signal name (``x``, ``wrench_cmd``, ...). In a scenario's
            closed diagram the ports of the optional systems it left out (a published-state Selector only the
            logs would read, the saturation flags, the truth's sources) are not in it: read their logs.
        logs: the log sinks by signal name.
        x0: the initial thesis state (4.5).
        tilt_optimization: the result of an optimised tilt (``TiltedHexarotor``), else None.
        optional_systems: the systems added only for their ports (``signals``, e.g. the saturation flags
            and the disturbances' truth, which the logs derive from logged samples instead), for a closed
            diagram to leave out when nothing in it reads them (:func:`~drake_hri.station.BuildScenario`).
    """

    name: str
    config: cfg.VehicleLoopConfig
    params: MultirotorParams
    physical_params: MultirotorParams
    multirotor: Multirotor
    reference: typing.Any
    systems: typing.Dict[str, typing.Any]
    signals: typing.Dict[str, typing.Any]
    logs: typing.Dict[str, LogSpec]
    x0: np.ndarray
    tilt_optimization: typing.Any = None
    optional_systems: typing.List[typing.Any] = dataclasses.field(default_factory=list)

    def set_initial_state(self, root_context) -> None:
        """Puts the vehicle at ``x0`` (and its motors, if lagged, at the hover command), restarts each
        measurement-noise stream from its seed (the configured seed plus the scenario's ``random_seed``):
        loops configured with equal noise seeds see equal noise; then latches each StateMeasurement's
        initialization sample (of x0 and its first draw)."""
        self.multirotor.set_thesis_state(root_context, self.x0)
        self.multirotor.set_rotor_output(root_context, hover_command(self.params))
        for system in self.systems.values():
            if isinstance(system, MeasurementSystems):
                system.seed_noise(root_context)
        for system in self.systems.values():
            if isinstance(system, MeasurementSystems) and system.holds:
                system.latch_initial_sample(root_context)


def _sample(builder, prefix, period_s, owner):
    """A noise-free sample-and-hold of the state every ``period_s`` (StateMeasurement's systems)."""
    return MeasurementSystems(builder, prefix, np.zeros(STATE_SIZE), period_s, 0, hold=True, owner=owner)


def _seeded(noise, random_seed: int):
    return dataclasses.replace(noise, seed=int(noise.seed) + int(random_seed))


class _Wiring:
    """The builder and the loop's registries while :func:`AddVehicleLoop` runs."""

    def __init__(self, builder: DiagramBuilder, name: str):
        self.builder = builder
        self.name = name
        self.systems: typing.Dict[str, typing.Any] = {}
        self.optional: typing.List[typing.Any] = []  # VehicleLoop.optional_systems
        self.signals: typing.Dict[str, typing.Any] = {}
        #: signal -> (the port its log samples, the function of those samples that gives the signal)
        self.logged_as: typing.Dict[str, typing.Tuple[typing.Any, typing.Callable]] = {}
        self._published: typing.Dict[int, typing.Dict[str, typing.Any]] = {}
        #: (Selector name, output index) -> (system, block) of the published blocks read through ``port``
        self.blocks: typing.Dict[typing.Tuple[str, int], typing.Tuple[typing.Any, range]] = {}

    def add(self, role: str, system):
        self.systems[role] = self.builder.AddNamedSystem(f"{self.name}/{role}", system)
        return self.systems[role]

    def add_part(self, role: str, make, *args, **kwargs):
        """``make(builder, "<loop>/<role>", *args, **kwargs)``: a part (a component's systems added to the
        loop's builder, named ``<loop>/<role>/...``, not a nested Diagram), kept as ``systems[role]``."""
        self.systems[role] = make(self.builder, f"{self.name}/{role}", *args, **kwargs)
        return self.systems[role]

    def port(self, system, name: str):
        """``system``'s output ``name``; a block of its published state is read in C++, through one Selector
        per system (:func:`~drake_hri.systems_util.published_selector`)."""
        if name not in getattr(system, "published_blocks", {}):
            return system.GetOutputPort(name)
        if id(system) not in self._published:
            self._published[id(system)] = published_selector(self.builder, system)
            for block_name, block_port in self._published[id(system)].items():
                key = (block_port.get_system().get_name(), int(block_port.get_index()))
                self.blocks[key] = (system, system.published_blocks[block_name])
            # The logs read the published state itself: a Selector that nothing else reads is left out.
            self.optional.append(next(iter(self._published[id(system)].values())).get_system())
        return self._published[id(system)][name]

    def published_block(self, port):
        """(system, block) if ``port`` is a block of a system's published state read through :meth:`port`,
        else None."""
        if port is None:
            return None
        return self.blocks.get((port.get_system().get_name(), int(port.get_index())))

    def connect(self, output, input_port) -> None:
        self.builder.Connect(output, input_port)

    def zeros(self, role: str, size: int):
        return self.add(role, ConstantVectorSource(np.zeros(size))).get_output_port()


def AddVehicleLoop(builder: DiagramBuilder, config: cfg.VehicleLoopConfig, *, name: str, meshcat=None,
                   log_period_s: float = 0.01, log_periods_s: typing.Mapping[str, float] = None,
                   fast_logs: typing.Sequence[str] = (), fast_log_period_s: float = 1e-3,
                   random_seed: int = 0, duration_s: float = 0.0) -> VehicleLoop:
    """Adds one vehicle and its loop to ``builder`` (see the module docstring).

    Args:
        builder: the diagram builder.
        config: what to wire.
        name: the loop's name; every system is ``<name>/<role>``.
        meshcat: draw the vehicle (and its ring's buttons and interaction force) in this Meshcat.
        log_period_s: sampling period of the logs [s]; ``log_periods_s`` overrides it per signal; the
            ``fast_logs`` signals are logged again every ``fast_log_period_s`` as ``<signal>_fast``.
        random_seed: added to every noise and gust seed of the loop (same seed, same run).
        duration_s: the run's length [s] (an optimised tilt samples the reference over it).
    """
    _check_loop_name(builder, name)
    w = _Wiring(builder, name)
    reference = make_reference(config.reference)
    steps = config.wrench_steps()
    params, tilt_result = vehicle_params(config.vehicle, reference=reference, steps=steps, duration_s=duration_s)
    if config.ring is not None:
        params = _with_ring(params, config.ring)
    gusts, pushes, presses = config.gusts(), config.pushes(), config.presses()
    # Steps at the centre of mass (in W, or in H / B rotated by the held sample) drive the plant's
    # generalized force through Drake's C++ trajectory systems.
    sample_s = non_negative(config.disturbance_frame_sample_s, "disturbance_frame_sample_s")
    steps_force = generalized_force_of_steps(steps, attitude_held=sample_s > 0)
    # Gusts in W, or rotated by the held sample, too: Drake's Sine of time, rotated in C++.
    gusts = [_seeded(gust, random_seed) for gust in gusts]
    gust_forces = [gust_generalized_force(gust) if sample_s > 0 or gust.frame == "W" else None for gust in gusts]
    human_needed = bool(pushes or presses or config.ring is not None)
    # The Python sources' force lists, with a held sample only (_add_disturbances).
    num_sources = 0 if sample_s == 0 else (int(bool(steps) and steps_force is None)
                                           + sum(force is None for force in gust_forces) + int(human_needed))
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=num_sources, name=name,
                            rotor_time_constant_s=config.rotor_time_constant_s, visual=meshcat is not None)
    x = vehicle.state_output
    w.signals["x"] = x
    open_loop = isinstance(config.controller, cfg.HoverCommand)  # its reference only places the vehicle
    source = None
    if not open_loop:
        source = w.add_part("reference", ReferenceSystems, reference)
        w.signals["desired_position"] = source.position_reference_output
        w.signals["desired_attitude"] = source.attitude_reference_output

    x_meas, x_est = _add_measurement(w, config, x, vehicle, random_seed)
    allocation = None
    if config.allocation not in cfg.ALLOCATIONS:
        raise ValueError(f"allocation = {config.allocation!r}: must be one of {list(cfg.ALLOCATIONS)}")
    controller = _make_controller(w, config, params)
    if controller is not None:
        if config.allocation == "torque_priority":
            allocation = w.add_part("allocation", add_torque_priority_allocation, params)
        else:  # the clip reads the command in the controller's published state, without its Selector
            block = getattr(controller, "published_blocks", {}).get("wrench_cmd")  # none: a continuous law
            fits = block is not None and len(block) == (6 if allocation_properties(params).rank == 6 else 4)
            allocation = w.add_part("allocation", add_rotor_allocation, params, wrench_cmd_block=(
                controller.published_state_output.size(), block) if fits else None)  # else refused when wired
        w.signals.update(rotor_command=allocation.rotor_command_output,
                         saturation=allocation.saturation_output,
                         produced_wrench_B=allocation.produced_wrench_output)
        flags = allocation.saturation_flags
        w.logged_as["saturation"] = (allocation.unclipped_command_output, lambda t, raw: flags.of_samples(raw))
        w.optional.append(flags)  # read in the loop only by a super-twisting law that freezes its gains

    observer = _add_observer(w, config, params, x_est, allocation)
    human = _add_disturbances(w, config, vehicle, steps, steps_force, gusts, gust_forces, pushes, presses,
                              human_needed)
    splitter, F_a = _add_ring_and_splitter(w, config, params, x, x_est, observer, human)
    position_reference = attitude_reference = None
    if open_loop:
        if config.admittance is not None or config.orientation_admittance is not None:
            raise ValueError("admittance: the open-loop !HoverCommand follows no reference for it to shape")
    else:
        position_reference, attitude_reference = _add_admittances(w, config, params, source, observer, F_a)
    _add_controller(w, config, params, vehicle, x_meas, observer, splitter, allocation,
                    position_reference, attitude_reference)

    if meshcat is not None:
        from drake_hri.viz import AddMeshcatVisualizer, InteractionOverlay
        w.systems["visualizer"] = AddMeshcatVisualizer(builder, vehicle.scene_graph, meshcat, prefix=name)
        if "ring" in w.systems:
            overlay = w.add("overlay", InteractionOverlay(meshcat, w.systems["ring"].layout,
                                                         path=f"/drake/{name}_overlay"))
            w.connect(x, overlay.x_input)
            w.connect(w.signals["buttons"], overlay.buttons_input)
            w.connect(w.signals["F_int_W"], overlay.F_int_input)

    logs = _add_logs(w, params, log_period_s, dict(log_periods_s or {}), list(fast_logs), fast_log_period_s)
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = reference.position(0.0)[0] + cfg.as_array(config.initial_state.position_offset_m, (3,),
                                                          "initial_state.position_offset_m")
    x0[RPY] = reference.attitude(0.0)[0]
    return VehicleLoop(name=name, config=config, params=params, physical_params=physical_params(config.vehicle),
                       multirotor=vehicle, reference=reference, systems=w.systems, signals=w.signals, logs=logs,
                       x0=x0, tilt_optimization=tilt_result, optional_systems=w.optional)


def _check_loop_name(builder: DiagramBuilder, name) -> None:
    """ValueError unless ``name`` is a non-empty string without '/' that no loop of ``builder`` has yet (Drake
    refuses two systems of one name only when the diagram is built, with a SystemExit naming none)."""
    if not isinstance(name, str) or not name or "/" in name:
        raise ValueError(f"AddVehicleLoop name = {name!r}: must be a non-empty string without '/' (the loop's "
                         "systems are named '<name>/<role>')")
    taken = next((s.get_name() for s in builder.GetSystems()
                  if s.get_name() == f"{name}_plant" or s.get_name().startswith(f"{name}/")), None)
    if taken is not None:
        raise ValueError(f"AddVehicleLoop name = {name!r}: the builder already has a loop of that name (its system "
                         f"'{taken}'); give each loop of one diagram its own name")


def _with_ring(params: MultirotorParams, ring: cfg.RingSpec) -> MultirotorParams:
    """``params`` carrying the ring of ``ring`` (its radius, or the vehicle's own); refuses a button count
    outside [1, :data:`~drake_hri.station.config.MAX_RING_SENSORS`]."""
    n = ring.num_sensors
    if not (isinstance(n, int) and 1 <= n <= cfg.MAX_RING_SENSORS):
        raise ValueError(f"ring.num_sensors = {n!r}: must be an integer in [1, {cfg.MAX_RING_SENSORS}] (the thesis' "
                         "ring has 8; every button adds to the split's program and the logs at every update)")
    radius = ring.radius_m or params.ring_radius_m
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"ring.radius_m = {ring.radius_m!r}: the vehicle {params.name} has no ring of its own; "
                         "give the ring's radius (> 0 m)")
    return dataclasses.replace(params, ring_radius_m=float(radius))


def _add_measurement(w: _Wiring, config, x, vehicle, random_seed):
    """(what the controller reads, what the observer and splitter read)."""
    m = config.measurement
    if isinstance(m, cfg.SampledState):
        noise = _seeded(m.noise, random_seed)
        sensor = w.add_part("measurement", MeasurementSystems, noise.std_vector(), m.period_s, noise.seed, hold=True,
                            owner="measurement.noise")
        w.connect(x, sensor.input)
        w.signals["x_measured"] = sensor.output
        return sensor.output, sensor.output
    if isinstance(m, cfg.NoisyState):
        noise = _seeded(m.noise, random_seed)
        parts = {"measurement": (noise.std_vector(), noise.seed, "measurement.noise")}
        c = config.controller
        if isinstance(c, cfg.Astc) and c.acceleration == "accelerometer" and m.acceleration_std_mps2 > 0:
            # The controller's p'' (wired with it): its noise drawn by the state's stream, one output for both.
            parts["acceleration_measurement"] = (np.full(3, m.acceleration_std_mps2), noise.seed + 1,
                                                 "measurement.acceleration")
        made = add_measurements(w.builder, m.period_s, [(f"{w.name}/{role}", std, seed, False, owner)
                                                        for role, (std, seed, owner) in parts.items()])
        w.systems.update(zip(parts, made))
        sensor = w.systems["measurement"]
        w.connect(x, sensor.input)
        w.signals["x_measured"] = sensor.output
        x_meas = sensor.output
    else:
        x_meas = x
    if config.observer is None:
        return x_meas, None
    sample = w.add_part("observer_sample", _sample, config.observer.period_s, "observer")
    w.connect(x, sample.input)
    return x_meas, sample.output


def _add_observer(w: _Wiring, config, params, x_est, allocation):
    if config.observer is None:
        return None
    if allocation is None:
        raise ValueError("observer: needs a controller with a rotor allocation (not HoverCommand)")
    observer = w.add("observer", MomentumObserver(params, config.observer))
    w.connect(x_est, observer.x_measured_input)
    w.connect(allocation.produced_wrench_output, observer.produced_wrench_input)
    w.signals.update(wrench_ext_H=w.port(observer, "wrench_ext_H"), wrench_ext_B=w.port(observer, "wrench_ext_B"),
                     F_ext_W=w.port(observer, "F_ext_W"))
    return observer


def _add_disturbances(w: _Wiring, config, vehicle, steps, steps_force, gusts, gust_forces, pushes, presses,
                      human_needed: bool):
    """Wrench steps, gusts (seeded) and the human (if ``human_needed``); returns the human. The steps and
    each gust drive the plant's generalized force in C++ where ``steps_force`` (``generalized_force_of_steps``) and the gust's
    entry of ``gust_forces`` (``gust_generalized_force``) are not None. The rest, and the human's pushes, are
    Python sources: with a held disturbance-frame sample they hand the plant their force lists, in that order
    on its force inputs (the plant shifts the forces to the centre of mass by its own, continuous attitude;
    the human's input is there even without pushes, for a hand wired in its place); without one they read
    the plant's own state (``plant_state``) and drive its generalized force too (the same shift, one vector
    instead of a list of force objects). All generalized forces are summed."""
    x = vehicle.state_output
    held = config.disturbance_frame_sample_s > 0
    if held and (steps or gusts or human_needed):
        # The loop's own noise-free hold of the state at the same period, if it has one (the observer's
        # sample, or a noise-free SampledState): the same hold of the same state, shared.
        sample = next((s for s in map(w.systems.get, ("observer_sample", "measurement"))
                       if isinstance(s, MeasurementSystems) and s.noise_free_hold
                       and s.period_s == config.disturbance_frame_sample_s), None)
        if sample is not None:
            w.systems["disturbance_frame_sample"] = sample
        else:
            sample = w.add_part("disturbance_frame_sample", _sample, config.disturbance_frame_sample_s,
                                "disturbance_frame_sample")
            w.connect(x, sample.input)
        x = sample.output
    # Without a held sample the sources read the plant's own state (ExternalWrenchSchedule's plant_state):
    # the plant reads their generalized force at every integrator stage, where the adapter's x would be
    # recomputed for them.
    read, plant_state = (x, False) if held else (vehicle.plant.get_state_output_port(), True)
    body = vehicle.body.index()
    sources, python_sources = [], []  # all give the logged wrench_true; the Python ones drive the plant
    generalized = []  # generalized forces, summed into the plant's
    if steps:
        schedule = w.add("wrench_steps", ExternalWrenchSchedule(body, steps, plant_state=plant_state))
        sources.append(schedule)
        if steps_force is None:
            python_sources.append(schedule)
        else:
            generalized.append(_add_steps_force(w, x, steps_force))
    for k, (gust, force) in enumerate(zip(gusts, gust_forces)):
        sources.append(w.add(f"gust{k}", WindGust(body, gust, plant_state=plant_state)))
        if force is None:
            python_sources.append(sources[-1])
        else:
            generalized.append(_add_gust_force(w, x, force, f"gust{k}"))
    for source in sources:
        w.connect(read, source.x_input)
    w.optional.extend(source for source in sources if source not in python_sources)  # the truth's alone
    if sources:  # the logs record the state the sources read and derive the truth from it after the run
        w.logged_as["disturbance_true"] = (x, lambda t, samples: _truth_of_samples(sources, t, samples))
    if len(sources) == 1:
        w.signals["disturbance_true"] = sources[0].wrench_true_output
    elif sources:
        truth = w.add("disturbance_truth", Adder(len(sources), 6))
        for k, source in enumerate(sources):
            w.connect(source.wrench_true_output, truth.get_input_port(k))
        w.signals["disturbance_true"] = truth.get_output_port()
        w.optional.append(truth)
    else:  # zero at every time: logged without a sample of its own (the source is there for other readers)
        w.signals["disturbance_true"] = w.zeros("disturbance_truth", 6)
        w.optional.append(w.systems["disturbance_truth"])
        w.logged_as["disturbance_true"] = (None, lambda t, samples: np.zeros((len(t), 6)))
    human = None
    if human_needed:
        human = w.add("human", HumanContact(body, ring_radius_m=vehicle.params.ring_radius_m, pushes=pushes,
                                            button_presses=presses,
                                            num_sensors=config.ring.num_sensors if config.ring else 8,
                                            plant_state=plant_state))
        w.connect(read, human.x_input)
        w.signals["human_true"] = human.wrench_true_output
        if held or pushes:  # without a held sample, button presses alone need no force input
            python_sources.append(human)
    if held:
        for source, port in zip(python_sources, vehicle.external_force_inputs):
            w.connect(source.spatial_forces_output, port)
    else:
        generalized.extend(source.generalized_force_output for source in python_sources)
    if len(generalized) == 1:
        w.connect(generalized[0], vehicle.generalized_force_input)
    elif generalized:
        total = w.add("generalized_force", Adder(len(generalized), 6))
        for k, port in enumerate(generalized):
            w.connect(port, total.get_input_port(k))
        w.connect(total.get_output_port(), vehicle.generalized_force_input)
    return human


def _add_steps_force(w: _Wiring, x, force: StepsForce):
    """The steps' generalized force (:class:`~drake_hri.disturbances.StepsForce`): ``world(t)`` alone
    (TrajectorySource), or ``A(x) local(t) + world(t)`` (:func:`_rotated`); returns its output port."""
    world = None if force.world is None else w.add("wrench_steps_world", TrajectorySource(force.world))
    if force.local is None:
        return world.get_output_port()
    local = w.add("wrench_steps_local", TrajectorySource(force.local))
    return _rotated(w, x, force.frames, "wrench_steps_frames", "wrench_steps_force", local.get_output_port(),
                    None if world is None else world.get_output_port())


def _rotated(w: _Wiring, x, frames, frames_role: str, role: str, local, world=None):
    """``A local + world`` in Drake's LinearTransformDensity (``role``; no ``world``: b = 0), with A the
    FrameRotations of ``frames`` at ``x`` (``frames_role``). The loop's sources in the same frames share one
    FrameRotations (they all read the held sample): one Python callback per sample. Returns its output."""
    rotations = next((s for s in w.systems.values() if isinstance(s, FrameRotations) and s.frames == tuple(frames)),
                     None)
    if rotations is None:
        rotations = w.add(frames_role, FrameRotations(frames))
        w.connect(x, rotations.x_input)
    w.systems[frames_role] = rotations
    rotate = w.add(role, LinearTransformDensity(RandomDistribution.kGaussian, local.size(), 6))
    w.connect(local, rotate.get_input_port_w_in())
    w.connect(rotations.rotations_output, rotate.get_input_port_A())
    if world is not None:
        w.connect(world, rotate.get_input_port_b())
    return rotate.get_output_port_w_out()


def _truth_of_samples(sources, t, x) -> np.ndarray:
    """The sum of ``sources``' ``wrench_true`` at the samples ``(t, x)``, added in the order of the truth's
    Adder (from zero)."""
    total = np.zeros((len(t), 6))
    for source in sources:
        total += source.wrench_true_of_samples(t, x)
    return total


def _add_gust_force(w: _Wiring, x, force: GustForce, role: str):
    """A gust's generalized force (:class:`~drake_hri.disturbances.GustForce`) in Drake's C++: Sine of time
    -> AffineSystem ``[0; f_F]`` -> (:func:`_rotated` into W, for H or B) ->
    LinearTransformDensity by ``window(t)``; returns its output port (``<role>_force``)."""
    sine = w.add(f"{role}_sine", Sine(force.amplitudes, force.frequencies, force.phases))
    local = w.add(f"{role}_local", AffineSystem(D=force.D, y0=force.y0))
    w.connect(sine.get_output_port(0), local.get_input_port())
    wrench = local.get_output_port()
    if force.frame != "W":
        wrench = _rotated(w, x, (force.frame,), f"{role}_frames", f"{role}_rotate", wrench)
    window = w.add(f"{role}_window", TrajectorySource(force.window))
    windowed = w.add(f"{role}_force", LinearTransformDensity(RandomDistribution.kGaussian, 1, 6))
    w.connect(window.get_output_port(), windowed.get_input_port_w_in())
    w.connect(wrench, windowed.get_input_port_A())
    return windowed.get_output_port_w_out()


def _add_ring_and_splitter(w: _Wiring, config, params, x, x_est, observer, human):
    """The ring, the split (3.19) and the low-pass (3.20); returns (splitter, F_a source) (each may be None)."""
    if config.ring is None:
        if config.splitter is not None:
            raise ValueError("splitter: needs a ring (the buttons tell it where a human touches)")
        return None, None
    layout = ContactSensorLayout.ring(radius_m=params.ring_radius_m, num_sensors=config.ring.num_sensors,
                                      activation_threshold_N=config.ring.activation_threshold_N)
    ring = w.add("ring", SensorRing(layout))
    w.connect(x, ring.x_input)
    # Unconnected, the ring's contacts and override are none: no Python output per tick for them.
    if human.pushes_ring:
        w.connect(human.spatial_forces_output, ring.contact_forces_input)
    presses = human.buttons_override_trajectory()
    if presses is not None:  # the presses' timeline in Drake's C++
        w.connect(w.add("buttons_override", TrajectorySource(presses)).get_output_port(),
                  ring.buttons_override_input)
    elif human.presses_buttons:  # switch times beyond a trajectory's reach: the human's own output
        w.connect(human.buttons_override_output, ring.buttons_override_input)
    w.signals["buttons"] = ring.buttons_output
    if config.splitter is None:
        return None, None
    if observer is None:
        raise ValueError("splitter: needs an observer (it splits the observer's external wrench)")
    fully_actuated = allocation_properties(params).fully_actuated
    splitter = w.add("splitter", WrenchSplitter(layout, config.splitter, fully_actuated=fully_actuated))
    w.connect(w.port(observer, "wrench_ext_B"), splitter.wrench_ext_input)
    w.connect(ring.buttons_output, splitter.buttons_input)
    w.connect(x_est, splitter.x_measured_input)
    w.signals.update(wrench_dis_B=w.port(splitter, "wrench_dis_B"), wrench_dis_H=w.port(splitter, "wrench_dis_H"),
                     wrench_int_H=w.port(splitter, "wrench_int_H"), wrench_int_W=w.port(splitter, "wrench_int_W"),
                     solver_failures=w.port(splitter, "solver_failures"))
    F_int_W = w.signals["F_int_W"] = w.port(splitter, "F_int_W")
    if config.interaction_filter is None:
        return splitter, (F_int_W, None)
    lowpass = w.add_part("interaction_filter", InteractionLowPassSystems, config.interaction_filter)
    w.connect(F_int_W, lowpass.F_int_input)
    w.signals["F_a"] = lowpass.F_a_output
    return splitter, (lowpass.F_a_output, lowpass.F_a_derivatives_output)


def _admittance_limit(spec, params):
    """The wrench set of ``admittance_limit`` for the flown ``params`` (None without a limit)."""
    if spec is None:
        return None
    if isinstance(spec, cfg.RotorBoxLimit):
        return RotorWrenchSet(params, spec.margin)
    return ThrustTiltSet(params, spec.margin, spec.max_tilt_rad)


def _add_admittances(w: _Wiring, config, params, source, observer, F_a):
    """(position reference port, attitude reference port) the controller follows.

    ``force_input`` / ``torque_input`` are what drives each admittance: its limited force or torque when it
    is limited, else its input (the observer's estimate, or the filtered interaction force)."""
    position = source.position_reference_output
    attitude = source.attitude_reference_output
    admittance = None
    if config.admittance_limit is not None and config.admittance is None:
        raise ValueError("admittance_limit: needs an admittance (it limits the position admittance)")
    if config.orientation_tilt_limit is not None and config.orientation_admittance is None:
        raise ValueError("orientation_tilt_limit: needs an orientation_admittance (it bounds its roll and pitch)")
    if config.admittance is not None:
        if F_a is None:
            if observer is None:
                raise ValueError("admittance: needs an observer or a splitter (its input is the interaction force)")
            F_a = (w.port(observer, "F_ext_W"), None)   # (6.14): F_a = R_WB F_int_B, the whole estimate
        limit = _admittance_limit(config.admittance_limit, params)
        if limit is not None and limit.needs_attitude and observer is None:
            raise ValueError("admittance_limit: !RotorBoxLimit needs an observer (it reads tau_ext_B)")
        if limit is None:   # the thesis' admittance: Drake's C++ LinearSystem
            # An unlimited orientation admittance at the same period rides in the same LinearSystem.
            carry = (config.orientation_admittance if config.orientation_admittance is not None
                     and config.orientation_tilt_limit is None
                     and config.orientation_admittance.period_s == config.admittance.period_s else None)
            admittance = w.add_part("admittance", AdmittanceSystems, config.admittance, with_rates=F_a[1] is not None,
                                    orientation=carry)
        else:
            admittance = w.add("admittance", Admittance(config.admittance, limit=limit))
        w.connect(position, admittance.position_reference_input)
        w.connect(F_a[0], admittance.F_a_input)
        if F_a[1] is not None:
            w.connect(F_a[1], admittance.F_a_derivatives_input)
        w.signals["position_deviation"] = admittance.deviation_output
        w.signals["force_input"] = admittance.F_a_limited_output if limit is not None else F_a[0]
        position = admittance.admittance_reference_output
    if config.orientation_admittance is not None:
        if observer is None:
            raise ValueError("orientation_admittance: needs an observer (its input is tau_ext_B)")
        tilt = None
        if config.orientation_tilt_limit is not None:
            spec = config.orientation_tilt_limit
            tilt = TiltLimit(RotorWrenchSet(params, spec.hover_margin).max_hover_tilt_rad(), spec.brake_accel_radps2)
        if tilt is None:    # the thesis' admittance: its update in Drake's C++
            carried = admittance.orientation_carried if isinstance(admittance, AdmittanceSystems) else None
            orientation = w.add_part("orientation_admittance", OrientationAdmittanceSystems,
                                     config.orientation_admittance, carried=carried)
            orientation.connect_tau_a(w.port(observer, "tau_ext_B"))
        else:
            orientation = w.add("orientation_admittance", OrientationAdmittance(config.orientation_admittance,
                                                                                tilt_limit=tilt))
            w.connect(w.port(observer, "tau_ext_B"), orientation.tau_a_input)
        w.connect(attitude, orientation.attitude_reference_input)
        w.signals["attitude_deviation"] = orientation.deviation_output
        w.signals["torque_input"] = orientation.tau_a_limited_output if tilt is not None else w.port(observer, "tau_ext_B")
        attitude = orientation.admittance_attitude_reference_output
    if admittance is not None and admittance.limit is not None and admittance.limit.needs_attitude:
        w.connect(attitude, admittance.attitude_reference_input)   # the attitude the controller follows
        w.connect(w.port(observer, "tau_ext_B"), admittance.tau_a_input)
    w.signals["position_reference"] = position
    w.signals["attitude_reference"] = attitude
    return position, attitude


def _make_controller(w: _Wiring, config, params):
    """The controller of ``config.controller``, added as ``controller`` before the parts it feeds (the
    allocation reads its published state); None for the open loop's !HoverCommand. :func:`_add_controller`
    wires it."""
    c = config.controller
    if isinstance(c, cfg.HoverCommand):
        return None
    if isinstance(c, cfg.NearHover):
        controller = NearHoverController(params, c.gains, compensate=c.compensate)
    elif isinstance(c, cfg.Geometric):
        controller = GeometricController(params, c.gains)
    elif isinstance(c, cfg.Astc):
        astc_params = _fixed_gains(c, 4, "x, y, z, psi") if isinstance(c, cfg.Stc) else c.params
        controller = AdaptiveSuperTwistingController(_model_params(params, c), astc_params)
    elif isinstance(c, cfg.FeedbackLinearization):
        controller = FeedbackLinearizationController(params, c.gains, period_s=c.period_s)
    else:
        astc_params = (_fixed_gains(c, 6, "x, y, z, then the body axes") if isinstance(c, cfg.FullyActuatedStc)
                       else c.params)
        controller = FullyActuatedAstcController(params, astc_params)
    return w.add("controller", controller)


def _fixed_gains(c, count: int, axes: str):
    """The super-twisting params of a !Stc or !FullyActuatedStc ``c``: its ``count`` gains ``alpha`` (on
    ``axes``) held fixed, no adaptation."""
    if len(c.alpha) != count:
        raise ValueError(f"controller.alpha = {c.alpha!r}: needs {count} gains ({axes})")
    st = dataclasses.replace(c.params.super_twisting, adaptive=False, alpha_initial=tuple(float(a) for a in c.alpha))
    return dataclasses.replace(c.params, super_twisting=st)


def _add_controller(w: _Wiring, config, params, vehicle, x_meas, observer, splitter, allocation,
                    position_reference, attitude_reference):
    c = config.controller
    if isinstance(c, cfg.HoverCommand):
        u = w.add("controller", ConstantVectorSource(hover_command(params)))
        w.connect(u.get_output_port(), vehicle.rotor_command_input)
        w.signals["rotor_command"] = u.get_output_port()
        return
    controller = w.systems["controller"]
    if isinstance(c, cfg.NearHover):
        if c.compensate and observer is None:
            raise ValueError("controller: !NearHover {compensate: true} needs an observer")
        wrench_ext = w.port(observer, "wrench_ext_H") if observer is not None else w.zeros("no_wrench_ext", 6)
        w.connect(x_meas, controller.x_measured_input)
        w.connect(wrench_ext, controller.wrench_ext_H_input)
        w.signals["attitude_desired"] = w.port(controller, "attitude_desired")
    elif isinstance(c, cfg.Geometric):
        if splitter is not None:
            wrench_dis = w.port(splitter, "wrench_dis_B")
        elif observer is not None:
            wrench_dis = w.port(observer, "wrench_ext_B")
        else:
            wrench_dis = w.zeros("no_wrench_dis", 6)
        w.connect(x_meas, controller.x_measured_input)
        w.connect(wrench_dis, controller.wrench_dis_input)
        w.signals["rpy_d"] = w.port(controller, "rpy_d")
    elif isinstance(c, cfg.Astc):
        _add_astc(w, c, params, vehicle, x_meas, observer, allocation, controller)
    elif isinstance(c, cfg.FeedbackLinearization):
        w.connect(x_meas, controller.x_input)
    else:
        w.connect(x_meas, controller.x_measured_input)
        w.signals.update(sigma=w.port(controller, "sigma"), alpha=w.port(controller, "alpha"))
    w.connect(position_reference, controller.position_reference_input)
    w.connect(attitude_reference, controller.attitude_reference_input)
    wrench_cmd = (controller.published_state_output if allocation.wrench_cmd_block is not None
                  else w.port(controller, "wrench_cmd"))
    for port in allocation.wrench_cmd_inputs:
        w.connect(wrench_cmd, port)
    w.connect(allocation.rotor_command_output, vehicle.rotor_command_input)
    w.signals["wrench_cmd"] = w.port(controller, "wrench_cmd")
    if getattr(controller, "saturation_input", None) is not None:  # a super-twisting law that freezes alpha
        # The flags of the command the rotors fly, from the controller's state: no algebraic loop.
        w.connect(allocation.saturation_output, controller.saturation_input)


def _model_params(params: MultirotorParams, c: cfg.Astc) -> MultirotorParams:
    """The controller's model: the plant's m and I_B scaled by (1 + error) (4.22)."""
    for name in ("model_mass_error", "model_inertia_error"):
        value = getattr(c, name)
        if not (np.isfinite(value) and -1.0 < value < 1.0):
            raise ValueError(f"controller.{name} = {value!r}: must lie in (-1, 1)")
    if c.model_mass_error == 0.0 and c.model_inertia_error == 0.0:
        return params
    return dataclasses.replace(
        params, name=f"{params.name}_model", mass_kg=params.mass_kg * (1.0 + c.model_mass_error),
        inertia_kgm2=tuple(v * (1.0 + c.model_inertia_error) for v in params.inertia_kgm2))


def _add_astc(w: _Wiring, c: cfg.Astc, params, vehicle, x_meas, observer, allocation, controller):
    """Wires the quadrotor ASTC ``controller``: its state and its p'' (from the observer's model, or the
    plant's acceleration, measured with noise if the loop draws any)."""
    w.connect(x_meas, controller.x_measured_input)
    if c.acceleration == "observer":
        if observer is None:
            raise ValueError("controller.acceleration = observer: needs an observer")
        model = w.add("model_acceleration", ModelAcceleration(params.mass_kg, params.gravity_mps2))
        w.connect(w.signals.get("x_measured", x_meas), model.x_input)
        w.connect(allocation.produced_wrench_output, model.produced_wrench_input)
        w.connect(w.port(observer, "F_ext_W"), model.F_ext_W_input)
        w.connect(model.pddot_output, controller.pddot_input)
    elif c.acceleration == "accelerometer":
        select_a_W = w.add("select_a_W", MatrixGain(np.hstack([np.zeros((3, 3)), np.eye(3)])))
        w.connect(vehicle.plant.get_generalized_acceleration_output_port(), select_a_W.get_input_port())
        pddot = select_a_W.get_output_port()
        accel = w.systems.get("acceleration_measurement")  # made with the state's (_add_measurement)
        if accel is not None:
            w.connect(pddot, accel.input)
            pddot = accel.output
        w.connect(pddot, controller.pddot_input)
    else:
        raise ValueError(f"controller.acceleration = {c.acceleration!r}: must be 'accelerometer' or 'observer'")
    w.signals.update(sigma=w.port(controller, "sigma"), alpha=w.port(controller, "alpha"), u_ff=w.port(controller, "u_ff"))


_UNITS = {"x": "SI", "desired_position": "m, s", "desired_attitude": "rad, s", "position_reference": "m, s",
          "attitude_reference": "rad, s", "x_measured": "SI", "rotor_command": "(rad/s)^2", "saturation": "-",
          "produced_wrench_B": "N, N m (B)", "wrench_ext_H": "N (H), N m (B)", "wrench_ext_B": "N, N m (B)",
          "F_ext_W": "N (W)", "disturbance_true": "N (W), N m (B)", "human_true": "N (W), N m (B)",
          "buttons": "-", "wrench_dis_B": "N, N m (B)", "wrench_dis_H": "N (H), N m (B)",
          "wrench_int_H": "N (H), N m (B)", "wrench_int_W": "N (W), N m (W)", "solver_failures": "-",
          "F_int_W": "N (W)", "F_a": "N (W)", "force_input": "N (W)", "torque_input": "N m (B)", "position_deviation": "m, m/s",
          "attitude_deviation": "rad, rad/s", "wrench_cmd": "N, N m (B)", "rpy_d": "rad",
          "attitude_desired": "rad", "sigma": "-", "alpha": "-", "u_ff": "-"}


def _labels(signal: str, size: int, params: MultirotorParams) -> typing.Tuple[str, ...]:
    if signal in ("x", "x_measured"):
        return STATE_LABELS
    if signal in ("desired_position", "position_reference"):
        return POSITION_REFERENCE_LABELS
    if signal in ("desired_attitude", "attitude_reference"):
        return ATTITUDE_REFERENCE_LABELS
    if size == 6 and (signal.startswith("wrench") or signal.endswith("_true") or signal == "produced_wrench_B"):
        return WRENCH_LABELS
    if signal in ("rotor_command", "saturation"):
        return tuple(f"u{i + 1}" for i in range(params.num_rotors))
    if signal == "buttons":
        return tuple(f"s{i + 1}" for i in range(size))
    if size == 3:
        return ("x", "y", "z")
    return tuple(f"{signal}_{i}" for i in range(size))


def _add_logs(w: _Wiring, params, log_period_s: float, log_periods_s: dict, fast_logs: list,
              fast_log_period_s: float) -> typing.Dict[str, LogSpec]:
    for field, names in (("log_periods_s", log_periods_s), ("fast_logs", fast_logs)):
        unknown = set(names) - set(w.signals)
        if unknown:
            raise ValueError(f"{field}: no signal {sorted(unknown)} in this loop; its signals: "
                             f"{', '.join(sorted(w.signals))}")
    by_period: typing.Dict[float, list] = {}
    for signal in w.signals:
        by_period.setdefault(log_periods_s.get(signal, log_period_s), []).append((signal, signal))
    for signal in fast_logs:
        by_period.setdefault(fast_log_period_s, []).append((f"{signal}_fast", signal))
    logs = {}
    for period, members in by_period.items():
        # The port each signal's log samples (None: derived without samples; a period of those alone samples
        # the signals themselves, so that its sink has sample times).
        ports = [w.logged_as.get(signal, (w.signals[signal],))[0] for _, signal in members]
        if all(port is None for port in ports):
            ports = [w.signals[signal] for _, signal in members]
        # What the sink samples for each signal: (port, block) -- a published block as (the system's published
        # state, the block's indices), read once for all its logged blocks; None when nothing.
        reads = []
        for port in ports:
            block = w.published_block(port)
            reads.append(None if port is None else (port, None) if block is None
                         else (block[0].published_state_output, block[1]))
        sampled, index = [], {}   # the distinct ports the sink samples, and each one's place among them
        for read in filter(None, reads):
            if id(read[0]) not in index:
                index[id(read[0])] = len(sampled)
                sampled.append(read[0])
        name = f"{w.name}/log/every_{period:g}_s"
        if len(sampled) == 1 and all(read is None or read[1] is not None for read in reads):
            mux, offsets = None, [0]   # one system's published state: no Multiplexer
            sink = LogVectorOutput(sampled[0], w.builder, period)
        else:
            mux = w.builder.AddNamedSystem(name, Multiplexer([port.size() for port in sampled]))
            offsets = np.cumsum([0] + [port.size() for port in sampled[:-1]])
            for k, port in enumerate(sampled):
                w.connect(port, mux.get_input_port(k))
            sink = LogVectorOutput(mux.get_output_port(), w.builder, period)
        sink.set_name(f"{name}/sink")
        for (log_name, signal), read in zip(members, reads):
            input_port, columns = None, slice(0, 0)
            if read is not None:
                k = index[id(read[0])]
                if read[1] is None:
                    input_port = mux.get_input_port(k)
                    columns = slice(offsets[k], offsets[k] + read[0].size())
                else:
                    columns = offsets[k] + np.array(read[1])
            derive = w.logged_as[signal][1] if signal in w.logged_as else None
            logs[log_name] = LogSpec(sink=sink, labels=_labels(signal, w.signals[signal].size(), params),
                                     unit=_UNITS.get(signal, "-"), columns=columns, input_port=input_port,
                                     derive=derive)
    return logs
