"""``drake-hri interact``: push the vehicle yourself, live in Meshcat, and watch the loop answer.

A chapter-3 loop (the table-3.1 quadrotor of ``ch3.yaml``: observer, ring, split (3.19), low-pass (3.20),
admittance (3.21), geometric control) or the fully actuated one of ``ring_on_hexarotor`` is built with
:func:`~drake_hri.station.AddVehicleLoop`, its scripted human replaced by :class:`MeshcatHand`, which reads
the Meshcat controls, and a :class:`MeshcatGust` added beside it::

    Meshcat controls ──► MeshcatHand ──spatial_forces──┬──► ring (buttons) ──► splitter ──► admittance
                    └──► MeshcatGust ──spatial_forces──┴──► multiplexer ──► plant

The controls (Meshcat's control panel; keys in brackets):

* ``push point [deg]``: where on the ring the hand presses (0 = s_1 at +x_B; the hexarotor's ring as well).
* ``push force [N]``, ``push direction [deg]``: the force's magnitude and its direction in the ring's plane
  (x_B, y_B), measured from the inward normal (0 = towards the centre) towards the tangent;
  ``push vertical [N]`` a component along z_B (up for the level vehicle).
* ``twist torque [N m]`` (hexarotor only): a torque about z_B applied with the push; ``push height [m]``
  (hexarotor only) moves the point along z_B off the ring plane, to any point of the body's cylinder of
  the ring's radius (off the ring, no button closes: the splitter sees a disturbance).
* The hand pushes with at most what the rotors can resist while hovering (:class:`MeshcatHand`, ``resist``):
  level for the fully actuated vehicle, tilted against the push for the quadrotor. The sliders reach far
  beyond it, and a held push that is scaled down says so in the panel (``push scaled to N %``).
* ``stiffness S [N/m]``: the admittance stiffness (3.21); a change rebuilds the loop with the state kept.
* ``Push (hold)`` [Space]: Meshcat buttons report clicks, not holds, so the push is held from one click to
  the next. ``Gust`` [G]: the same for a wind gust at the centre of mass. ``Reset`` [R]: back to the start.

The view adds to the vehicle and its lit buttons (:class:`~drake_hri.viz.InteractionOverlay`, red: the
interaction part of the split): the true applied force (black), the observer's estimate (orange), the
disturbance part (blue), the admittance reference as a ghost frame and the trail of the centre of mass.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import sys
import time
import typing

import numpy as np
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import ExternallyAppliedSpatialForceMultiplexer
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_hri.disturbances import ExternalWrenchSchedule, HumanContact, WindGust, WindGustConfig
from drake_hri.plant import P_W, RPY, STATE_SIZE
from drake_hri.systems_util import CompileNotice

#: The vehicles ``interact`` flies: (catalogue scenario, vehicle in it) whose loop is taken.
VEHICLES = {"quadrotor": ("ch3_push_hover", "quadrotor"), "hexarotor": ("ring_on_hexarotor", "hexarotor")}

# Control names (the labels in Meshcat's control panel).
POINT, FORCE, DIRECTION, VERTICAL, TWIST, HEIGHT, STIFFNESS = (
    "push point [deg]", "push force [N]", "push direction [deg]", "push vertical [N]", "twist torque [N m]",
    "push height [m]", "stiffness S [N/m]")
PUSH, GUST, RESET = "Push (hold)", "Gust", "Reset"
_KEYS = {PUSH: "Space", GUST: "KeyG", RESET: "KeyR"}
#: Below this simulated/wall ratio over the last second the session says it is behind real time.
PACING_TOLERANCE = 0.98
#: Fraction of each rotor's range u_max - u_min kept free at both ends for the feedback when the hand is
#: scaled into the rotor box (:class:`MeshcatHand`): the controller meets the step of a push before the
#: admittance yields to it.
RESIST_MARGIN = 0.2


def _held(meshcat, button: str) -> bool:
    """A click-to-hold button: held after an odd number of clicks."""
    return meshcat.GetButtonClicks(button) % 2 == 1


class MeshcatHand(HumanContact):
    """A human hand on the ring driven by the Meshcat controls (a :class:`~drake_hri.disturbances.HumanContact`
    whose push is read from the sliders instead of a schedule).

    .. pydrake_system::

        name: MeshcatHand
        input_ports:
        - x
        output_ports:
        - spatial_forces
        - wrench_true
        - generalized_force
        - buttons_override

    Every ``period_s`` a discrete update reads the controls into the state ``[held, point a [deg],
    magnitude F [N], direction d [deg], vertical f_z [N], twist tau_z [N m], height h [m], scale s]``; the
    outputs follow from the state only, so a run is a function of the control values at the update times.
    With a ``resist`` set, the hand pushes with ``s`` times the wrench of the controls, ``s`` in [0, 1] the
    set's ``push_fraction``: hovering against the push stays inside (level for a fully actuated vehicle,
    :meth:`~drake_hri.wrench_set.RotorWrenchSet.push_fraction`; tilted for a quadrotor,
    :meth:`~drake_hri.wrench_set.TiltedHoverSet.push_fraction`). A push the rotors cannot resist while
    hovering (the sliders offer far more) is scaled down to the most they can, instead of saturating the
    rotors and tumbling the vehicle (docs/deviations.md). Without one, ``s = 1``. While held, the force
    ``F (-cos d e_r(a) + sin d e_t(a)) + f_z e_z`` in B (a :class:`~drake_hri.disturbances.RingPush` with
    ``frame="B"``: along the ring's own plane and its normal, whatever the tilt) acts at the body point
    ``[L cos a, L sin a, h]_B`` (on the ring for h = 0), with the torque ``tau_z z_B``. A push toward the
    centre (d = 0, f_z = 0, h = 0) therefore passes through the centre of mass and has no moment about it; in
    H (horizontal) the same push on a vehicle pitched by theta would have the moment ``L F sin(theta)``
    about y_B, which grows with the tilt the push itself causes. Ports as ``HumanContact``
    (``buttons_override`` is zero: the buttons follow from the ring model).

    Args:
        body_index: the vehicle body's BodyIndex.
        meshcat: the Meshcat whose controls (module docstring) are read; they must exist.
        ring_radius_m: L [m].
        num_sensors: the ring's buttons.
        period_s: how often the controls are read [s].
        twist: read the twist-torque and push-height sliders (the fully actuated vehicle).
        resist: the set the push is scaled into (:class:`~drake_hri.wrench_set.RotorWrenchSet`,
            :class:`~drake_hri.wrench_set.TiltedHoverSet`), or None.
        plant_state: as for :class:`~drake_hri.disturbances.ExternalWrenchSchedule`.
    """

    def __init__(self, body_index, *, meshcat, ring_radius_m: float, num_sensors: int = 8,
                 period_s: float = 0.02, twist: bool = False, resist=None, plant_state: bool = False):
        super().__init__(body_index, ring_radius_m=ring_radius_m, num_sensors=num_sensors, plant_state=plant_state)
        if not (math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"MeshcatHand.period_s = {period_s!r}: must be a finite period > 0 s")
        self._meshcat = meshcat
        self._radius = float(ring_radius_m)
        self._twist = twist
        self._resist = resist
        self._push = self._segment_of([("B", np.zeros(6), np.zeros(3))])
        self._command = self.DeclareDiscreteState(8)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._read_controls)
        self.DeclareInitializationDiscreteUpdateEvent(self._read_controls)

    def _read_controls(self, context, discrete_state):
        m = self._meshcat
        command = [float(_held(m, PUSH)), m.GetSliderValue(POINT), m.GetSliderValue(FORCE),
                   m.GetSliderValue(DIRECTION), m.GetSliderValue(VERTICAL),
                   m.GetSliderValue(TWIST) if self._twist else 0.0,
                   m.GetSliderValue(HEIGHT) if self._twist else 0.0, 1.0]
        command[7] = self.scale(command)
        discrete_state.get_mutable_vector(self._command).SetFromVector(command)

    def push_B(self, command) -> typing.Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(point p_B [m], force f_B [N], torque tau_B [N m]) of a command (the state's layout), unscaled."""
        _, a, F, d, f_z, tau_z, h = command[:7]
        a, d = np.deg2rad(a), np.deg2rad(d)
        e_r = np.array([np.cos(a), np.sin(a), 0.0])
        e_t = np.array([-np.sin(a), np.cos(a), 0.0])
        f = F * (-np.cos(d) * e_r + np.sin(d) * e_t) + np.array([0.0, 0.0, f_z])
        return self._radius * e_r + np.array([0.0, 0.0, h]), f, np.array([0.0, 0.0, tau_z])

    def scale(self, command) -> float:
        """s of a command (class doc): 1 without a ``resist`` set."""
        if self._resist is None:
            return 1.0
        p_B, f_B, tau_B = self.push_B(command)
        return self._resist.push_fraction(f_B, np.cross(p_B, f_B) + tau_B)

    def _active(self, context):
        command = context.get_discrete_state(self._command).value()
        if command[0] < 0.5:
            return None
        p_B, f_B, tau_B = self.push_B(command)
        self._push.set_row(0, np.concatenate([command[7] * f_B, command[7] * tau_B]), p_B)
        return self._to_world(context, self._push)

    def command(self, context) -> np.ndarray:
        """The state (class doc) in ``context`` (this system's)."""
        return context.get_discrete_state(self._command).value().copy()


class MeshcatGust(ExternalWrenchSchedule):
    """A wind gust (:class:`~drake_hri.disturbances.WindGust`'s force at the centre of mass) switched by the
    ``Gust`` button.

    .. pydrake_system::

        name: MeshcatGust
        input_ports:
        - x
        output_ports:
        - spatial_forces
        - wrench_true
        - generalized_force

    Every ``period_s`` a discrete update reads the button into the state ``[on]``; while on, the gust's
    force ``f(t)`` (in its config's frame) acts. Ports as :class:`~drake_hri.disturbances.WindGust`.

    Args:
        body_index: the vehicle body's BodyIndex.
        meshcat: the Meshcat holding the ``Gust`` button.
        gust: the wind (its window is ignored: the button decides).
        period_s: how often the button is read [s].
        plant_state: as for :class:`~drake_hri.disturbances.ExternalWrenchSchedule`.
    """

    def __init__(self, body_index, *, meshcat, gust: WindGustConfig, period_s: float = 0.02,
                 plant_state: bool = False):
        super().__init__(body_index, [], plant_state=plant_state)
        self._meshcat = meshcat
        self._wind = WindGust(body_index, dataclasses.replace(gust, t_start_s=0.0, t_end_s=math.inf))
        self._blow = self._segment_of([(gust.frame, np.zeros(6), np.zeros(3))])
        self._on = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._read_button)
        self.DeclareInitializationDiscreteUpdateEvent(self._read_button)

    def _read_button(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._on).SetFromVector([float(_held(self._meshcat, GUST))])

    def _active(self, context):
        if context.get_discrete_state(self._on).value()[0] < 0.5:
            return None
        self._blow.local[0, :3] = self._wind.force(context.get_time())
        return self._to_world(context, self._blow)


class _Arrow:
    """A force arrow in Meshcat: a unit cylinder along z, scaled to ``m_per_N`` per newton."""

    def __init__(self, meshcat, path: str, rgba: Rgba, m_per_N: float, radius_m: float = 0.012):
        self._meshcat, self._path, self._scale = meshcat, path, m_per_N
        meshcat.SetObject(f"{path}/shaft", Cylinder(radius_m, 1.0), rgba)
        meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, 0.5]))

    def draw(self, origin, force) -> None:
        length = self._scale * float(np.linalg.norm(force))
        R = RotationMatrix.MakeFromOneVector(force, 2) if length > 1e-6 else RotationMatrix()
        self._meshcat.SetTransform(self._path, RigidTransform(R, origin))
        self._meshcat.SetProperty(self._path, "scale", [1.0, 1.0, max(length, 1e-6)])


class WorkbenchView(LeafSystem):
    """The workbench's drawing beside the vehicle (module docstring): true, estimated and disturbance forces
    (arrows from the centre of mass), the admittance reference as a ghost frame and the trail.

    .. pydrake_system::

        name: WorkbenchView
        input_ports:
        - x
        - wrench_true
        - F_ext_W
        - wrench_dis_B
        - position_reference

    ``x`` (12) thesis state; ``wrench_true`` (6) ``[f_W; tau_B]`` of everything applied (hand and gust);
    ``F_ext_W`` (3) the observer's force estimate in W; ``wrench_dis_B`` (6) the splitter's disturbance part in
    B (drawn rotated into W); ``position_reference`` (15) the admittance reference ``[p_a, ...]``. Publishes
    every ``period_s``.

    Args:
        meshcat: where to draw.
        path: the Meshcat path of the drawing.
        period_s: publish period [s].
        trail_s: how much of the past the trail shows [s].
        arrow_m_per_N: arrow length per newton [m/N].
    """

    def __init__(self, meshcat, *, path: str = "/drake/workbench", period_s: float = 1 / 32,
                 trail_s: float = 10.0, arrow_m_per_N: float = 0.15):
        super().__init__()
        self._meshcat, self._path = meshcat, path
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.wrench_true_input = self.DeclareVectorInputPort("wrench_true", 6)
        self.F_ext_input = self.DeclareVectorInputPort("F_ext_W", 3)
        self.wrench_dis_input = self.DeclareVectorInputPort("wrench_dis_B", 6)
        self.position_reference_input = self.DeclareVectorInputPort("position_reference", 15)
        self._arrows = {"true": _Arrow(meshcat, f"{path}/true", Rgba(0.05, 0.05, 0.05, 1.0), arrow_m_per_N, 0.008),
                        "estimate": _Arrow(meshcat, f"{path}/estimate", Rgba(1.0, 0.55, 0.0, 0.8), arrow_m_per_N),
                        "disturbance": _Arrow(meshcat, f"{path}/disturbance", Rgba(0.1, 0.3, 0.95, 1.0),
                                              arrow_m_per_N)}
        for k, rgba in enumerate((Rgba(1, 0, 0, 0.35), Rgba(0, 1, 0, 0.35), Rgba(0, 0, 1, 0.35))):
            axis = np.zeros(3)
            axis[k] = 0.5 * 0.3
            R = RotationMatrix.MakeFromOneVector(np.eye(3)[k], 2)
            meshcat.SetObject(f"{path}/ghost/{'xyz'[k]}", Cylinder(0.01, 0.3), rgba)
            meshcat.SetTransform(f"{path}/ghost/{'xyz'[k]}", RigidTransform(R, axis))
        meshcat.SetObject(f"{path}/ghost/origin", Sphere(0.03), Rgba(0.6, 0.6, 0.6, 0.35))
        self._trail_len = max(2, int(round(trail_s / period_s)))
        self._trail: typing.List[np.ndarray] = []
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def clear_trail(self) -> None:
        self._trail.clear()

    def _publish(self, context):
        x = self.x_input.Eval(context)
        p = x[P_W]
        R_WB = RollPitchYaw(x[RPY]).ToRotationMatrix()
        self._arrows["true"].draw(p, self.wrench_true_input.Eval(context)[:3])
        self._arrows["estimate"].draw(p, self.F_ext_input.Eval(context))
        self._arrows["disturbance"].draw(p, R_WB.multiply(self.wrench_dis_input.Eval(context)[:3]))
        self._meshcat.SetTransform(f"{self._path}/ghost", RigidTransform(self.position_reference_input.Eval(context)[:3]))
        self._trail.append(np.array(p, dtype=float))
        del self._trail[:-self._trail_len]
        if len(self._trail) >= 2:
            self._meshcat.SetLine(f"{self._path}/trail", np.array(self._trail).T, 2.0, Rgba(0.3, 0.3, 0.3, 1.0))


def add_controls(meshcat, *, stiffness_Npm: float, twist: bool) -> None:
    """The workbench's sliders and buttons (module docstring) in ``meshcat``'s control panel."""
    meshcat.AddSlider(POINT, -180.0, 180.0, 5.0, 0.0)
    meshcat.AddSlider(FORCE, 0.0, 10.0, 0.5, 5.0)
    meshcat.AddSlider(DIRECTION, -90.0, 90.0, 5.0, 0.0)
    meshcat.AddSlider(VERTICAL, -5.0, 5.0, 0.5, 0.0)
    if twist:
        meshcat.AddSlider(TWIST, -2.0, 2.0, 0.1, 0.0)
        meshcat.AddSlider(HEIGHT, -0.2, 0.2, 0.01, 0.0)
    meshcat.AddSlider(STIFFNESS, 0.0, 2.0, 0.05, stiffness_Npm)
    for button, key in _KEYS.items():
        meshcat.AddButton(button, key)


def loop_config(vehicle: str = "quadrotor", *, scenario: typing.Optional[str] = None,
                stiffness_Npm: typing.Optional[float] = None):
    """(loop config without scripted disturbances, simulator config) of ``vehicle`` (``VEHICLES``) or of the
    first vehicle of catalogue ``scenario`` (which must have a ring and an admittance). A fully actuated
    vehicle flies the torque-priority allocation (:class:`~drake_hri.wrench_set.TorquePriorityAllocation`):
    a request the rotors cannot make in a push's first instants gives up force, not the attitude."""
    from drake_hri import scenarios
    if scenario is None:
        if vehicle not in VEHICLES:
            raise ValueError(f"--vehicle {vehicle!r}: must be one of {', '.join(VEHICLES)}")
        scenario, name = VEHICLES[vehicle]
        loaded = scenarios.load(scenario)
    else:
        loaded = scenarios.load(scenario)
        if not loaded.vehicles:
            raise ValueError(f"--scenario {scenario!r}: has no vehicle to fly")
        name = next(iter(loaded.vehicles))
    config = loaded.vehicles[name]
    if config.ring is None or config.admittance is None:
        raise ValueError(f"--scenario {scenario!r}: vehicle {name!r} needs a ring and an admittance to be pushed "
                         f"(e.g. {', '.join(v[0] for v in VEHICLES.values())})")
    admittance = config.admittance
    if stiffness_Npm is not None:
        if not (math.isfinite(stiffness_Npm) and stiffness_Npm >= 0):
            raise ValueError(f"--stiffness {stiffness_Npm!r}: must be a finite stiffness >= 0 N/m")
        admittance = dataclasses.replace(admittance, stiffness_Npm=float(stiffness_Npm))
    config = dataclasses.replace(config, disturbances=[], admittance=admittance)
    if _vehicle_twist(config):
        config = dataclasses.replace(config, allocation="torque_priority")
    return config, loaded.simulator_config


def AddInteractiveLoop(builder: DiagramBuilder, config, meshcat, *, name: str = "vehicle",
                       gust: WindGustConfig = None, control_period_s: float = 0.02, log_period_s: float = 0.01,
                       resist_margin: float = RESIST_MARGIN):
    """The loop of ``config`` (AddVehicleLoop, drawn in ``meshcat``) pushed by a :class:`MeshcatHand` and blown
    by a :class:`MeshcatGust` instead of its scripted human; returns its :class:`~drake_hri.station.VehicleLoop`
    (``systems["hand"]``, ``["gust"]``, ``["view"]`` added; ``signals["applied_true"]``: the sum of both
    ``[f_W; tau_B]``). The controls must exist (:func:`add_controls`). The hand is scaled into the rotor box
    shrunk by ``resist_margin`` (:class:`MeshcatHand`): hovering level for a fully actuated vehicle, tilted
    for a quadrotor."""
    from pydrake.systems.primitives import Adder, LogVectorOutput
    from drake_hri.station import AddVehicleLoop
    from drake_hri.station.loop import WRENCH_LABELS, LogSpec
    from drake_hri.wrench_set import RotorWrenchSet, TiltedHoverSet
    loop = AddVehicleLoop(builder, dataclasses.replace(config, disturbances=[]), name=name, meshcat=meshcat,
                          log_period_s=log_period_s)
    human = loop.systems.pop("human")
    builder.RemoveSystem(human)  # the scripted (here empty) human gives way to the hand
    frame_source = loop.systems.get("disturbance_frame_sample")
    # As the loop's own sources read: the held sample, else the plant's state (their plant_state).
    x, plant_state = ((frame_source.output, False) if frame_source is not None
                      else (loop.multirotor.plant.get_state_output_port(), True))
    body = loop.multirotor.body.index()
    add = loop_adder(builder, loop)
    hand = add("hand", MeshcatHand(body, meshcat=meshcat, ring_radius_m=loop.params.ring_radius_m,
                                   num_sensors=config.ring.num_sensors, period_s=control_period_s,
                                   twist=_fully_actuated(loop.params),
                                   resist=RotorWrenchSet(loop.params, resist_margin)
                                   if _fully_actuated(loop.params) else TiltedHoverSet(loop.params, resist_margin),
                                   plant_state=plant_state))
    wind = add("gust", MeshcatGust(body, meshcat=meshcat, gust=gust or default_gust(), period_s=control_period_s,
                                   plant_state=plant_state))
    ring = loop.systems["ring"]
    # As the loop's own Python sources: force lists with a held sample, else generalized forces.
    if frame_source is not None:
        total = add("applied_forces", ExternallyAppliedSpatialForceMultiplexer(2))
        port_name, plant_input = ("spatial_forces_output", loop.multirotor.external_force_inputs[-1])
    else:
        total = add("applied_forces", Adder(2, 6))
        port_name, plant_input = ("generalized_force_output", loop.multirotor.generalized_force_input)
    for k, source in enumerate((hand, wind)):
        builder.Connect(x, source.x_input)
        builder.Connect(getattr(source, port_name), total.get_input_port(k))
    builder.Connect(total.get_output_port(), plant_input)
    builder.Connect(hand.spatial_forces_output, ring.contact_forces_input)
    # The hand presses no button by itself (its override is zero): the ring's override stays unconnected, none.
    builder.Connect(hand.wrench_true_output, loop.logs["human_true"].input_port)
    applied = add("applied_truth", Adder(2, 6))
    builder.Connect(hand.wrench_true_output, applied.get_input_port(0))
    builder.Connect(wind.wrench_true_output, applied.get_input_port(1))
    loop.signals.update(human_true=hand.wrench_true_output, gust_true=wind.wrench_true_output,
                        applied_true=applied.get_output_port())
    for signal in ("gust_true", "applied_true"):
        sink = LogVectorOutput(loop.signals[signal], builder, log_period_s)
        sink.set_name(f"{name}/log/{signal}")
        loop.logs[signal] = LogSpec(sink=sink, labels=WRENCH_LABELS, unit="N (W), N m (B)")
    view = add("view", WorkbenchView(meshcat, path=f"/drake/{name}_workbench"))
    builder.Connect(loop.multirotor.state_output, view.x_input)
    builder.Connect(applied.get_output_port(), view.wrench_true_input)
    builder.Connect(loop.signals["F_ext_W"], view.F_ext_input)
    builder.Connect(loop.signals["wrench_dis_B"], view.wrench_dis_input)
    builder.Connect(loop.signals["position_reference"], view.position_reference_input)
    return loop


def loop_adder(builder, loop):
    """``add(role, system)``: adds ``system`` as ``<loop>/<role>`` and registers it in ``loop.systems``."""
    def add(role, system):
        loop.systems[role] = builder.AddNamedSystem(f"{loop.name}/{role}", system)
        return loop.systems[role]
    return add


def _fully_actuated(params) -> bool:
    from drake_hri.geometry import allocation_properties
    return bool(allocation_properties(params).fully_actuated)


def default_gust() -> WindGustConfig:
    """The ``Gust`` button's wind: 0.5 to 1.5 N along y of H (across the default push at s_1), 0.1-0.5 Hz."""
    return WindGustConfig(min_force_N=[0.0, 0.5, 0.0], max_force_N=[0.0, 1.5, 0.0], frame="H",
                          min_frequency_hz=0.1, max_frequency_hz=0.5)


class InteractiveSession:
    """A live loop in Meshcat: the controls, the diagram, a Simulator paced at ``realtime_rate``.

    ``advance(dt)`` simulates ``dt`` more seconds (reading the reset button and the stiffness slider
    between chunks); ``run()`` does so until Ctrl-C (or ``duration_s``). Presses made between two
    ``advance`` calls (by a person, or programmatically with ``meshcat.SetSliderValue`` and
    :func:`click`) take effect at the hand's next control update.

    Args:
        vehicle: ``quadrotor`` or ``hexarotor`` (:data:`VEHICLES`); or ``scenario``: a catalogue scenario whose
            first vehicle is flown.
        stiffness_Npm: the admittance's initial S (default: the scenario's).
        meshcat: the Meshcat to use (default: a new one on ``host``).
        realtime_rate: the Simulator's target real-time rate (1: real time; 0: as fast as possible).
        gust: the ``Gust`` button's wind (default :func:`default_gust`).
        chunk_s: simulated time between two looks at the reset button and the stiffness slider [s].
    """

    def __init__(self, vehicle: str = "quadrotor", *, scenario: typing.Optional[str] = None,
                 stiffness_Npm: typing.Optional[float] = None, meshcat=None, host: str = "localhost",
                 realtime_rate: float = 1.0, gust: WindGustConfig = None, chunk_s: float = 0.05):
        if not (math.isfinite(realtime_rate) and realtime_rate >= 0):
            raise ValueError(f"realtime_rate = {realtime_rate!r}: must be >= 0 (0: as fast as possible)")
        if not (math.isfinite(chunk_s) and chunk_s > 0):
            raise ValueError(f"chunk_s = {chunk_s!r}: must be a finite time > 0 s")
        self.config, self._simulator_config = loop_config(vehicle, scenario=scenario, stiffness_Npm=stiffness_Npm)
        if meshcat is None:
            from drake_hri.viz import StartMeshcat
            meshcat = StartMeshcat(host=host)
        self.meshcat = meshcat
        self.realtime_rate = float(realtime_rate)
        self.chunk_s = float(chunk_s)
        self._gust = gust or default_gust()
        self.stiffness_Npm = float(np.max(self.config.admittance.stiffness))
        self._resets = 0
        self.behind = False
        self._behind_label = ""
        self._scale_label = ""
        self.rebuilds = 0
        # The first build, Initialize and advance compile the loop's kernels on a new machine, and a first
        # button press the splitter's: said once, at whichever comes first.
        self._compile_notice = CompileNotice(f"drake-hri interact ({vehicle})")
        with self._compile_notice.watching():
            self._build(context_from=None)
            self.simulator.Initialize()

    @property
    def fully_actuated(self) -> bool:
        return _fully_actuated(self.loop.params)

    @property
    def context(self):
        return self.simulator.get_context()

    def _build(self, context_from) -> None:
        """(Re)builds the diagram at ``self.stiffness_Npm``; with ``context_from``, continues from its time and
        state (the diagrams have the same structure: only the admittance's matrices change)."""
        from drake_hri.station import apply_simulator_config
        from drake_hri.station.scenario import remove_unread
        admittance = dataclasses.replace(self.config.admittance, stiffness_Npm=self.stiffness_Npm)
        self.config = dataclasses.replace(self.config, admittance=admittance)
        builder = DiagramBuilder()
        if context_from is None:
            # The controls are read by the systems' initialisation events: they must exist before.
            add_controls(self.meshcat, stiffness_Npm=self.stiffness_Npm, twist=_vehicle_twist(self.config))
        self.loop = AddInteractiveLoop(builder, self.config, self.meshcat, gust=self._gust)
        remove_unread(builder, self.loop.optional_systems)  # as BuildScenario: no leaf that nothing reads
        self.diagram = builder.Build()
        self.diagram.set_name("interact")
        self.simulator = Simulator(self.diagram)
        apply_simulator_config(self._simulator_config, self.simulator)
        self.simulator.set_target_realtime_rate(self.realtime_rate)
        context = self.simulator.get_mutable_context()
        if context_from is None:
            self.loop.set_initial_state(context)
        else:
            context.SetTimeStateAndParametersFrom(context_from)

    def set_realtime_rate(self, rate: float) -> None:
        """Paces the session at ``rate`` (0: as fast as possible) from now on."""
        if not (math.isfinite(rate) and rate >= 0):
            raise ValueError(f"realtime_rate = {rate!r}: must be >= 0 (0: as fast as possible)")
        self.realtime_rate = float(rate)
        self.simulator.set_target_realtime_rate(self.realtime_rate)
        self.simulator.ResetStatistics()  # pace from now, not from the Initialize() of a faster past

    def position(self) -> np.ndarray:
        """The vehicle's centre of mass p [m, W] now."""
        port = self.loop.multirotor.state_output
        return port.Eval(port.get_system().GetMyContextFromRoot(self.context))[P_W].copy()

    def advance(self, duration_s: float) -> None:
        """Simulates ``duration_s`` more seconds, in chunks of ``chunk_s`` (reset and stiffness read between)."""
        self._advance_to(self.context.get_time() + duration_s)

    def _advance_to(self, end_s: float) -> None:
        """Simulates up to the absolute time ``end_s``: every chunk ends at ``min(end_s, t + chunk_s)``, so
        the sum of the chunks cannot round short of ``end_s`` (the simulator lands on it exactly)."""
        while self.context.get_time() < end_s:
            self._apply_session_controls()
            with contextlib.nullcontext() if self._compile_notice.said else self._compile_notice.watching():
                self.simulator.AdvanceTo(min(end_s, self.context.get_time() + self.chunk_s))

    def push_scale(self) -> float:
        """The hand's scale s of the controls now (:class:`MeshcatHand`: 1 unless the push they set exceeds
        what the rotors resist), held or not."""
        hand = self.loop.systems["hand"]
        return float(hand.command(hand.GetMyContextFromRoot(self.context))[7])

    def _note_push_scale(self) -> None:
        """Says in the control panel, while a held push is scaled down, to how much (whole per cent)."""
        hand = self.loop.systems["hand"]
        held, s = hand.command(hand.GetMyContextFromRoot(self.context))[[0, 7]]
        label = f"push scaled to {math.floor(100 * s)} %: the most the rotors resist" if held and s < 1 else ""
        if label != self._scale_label:
            if self._scale_label:
                self.meshcat.DeleteButton(self._scale_label, strict=False)
            if label:
                self.meshcat.AddButton(label)
            self._scale_label = label

    def _apply_session_controls(self) -> None:
        self._note_push_scale()
        clicks = self.meshcat.GetButtonClicks(RESET)
        if clicks != self._resets:
            self.reset()
            return
        S = float(self.meshcat.GetSliderValue(STIFFNESS))
        if S != self.stiffness_Npm:
            self.stiffness_Npm = S
            old = self.simulator.get_context().Clone()
            self._build(context_from=old)
            self.simulator.Initialize()
            self.rebuilds += 1

    def reset(self) -> None:
        """Back to the start: the initial state at the current time, the hand and gust released."""
        for button in (PUSH, GUST, RESET):
            self.meshcat.AddButton(button, _KEYS[button])  # re-adding zeroes its clicks
        self._resets = 0
        context = self.simulator.get_mutable_context()
        t = context.get_time()
        self.diagram.SetDefaultContext(context)
        context.SetTime(t)
        self.loop.set_initial_state(context)
        self.loop.systems["view"].clear_trail()
        self.simulator.Initialize()

    def run(self, duration_s: float = math.inf, *, report_every_s: float = 1.0, out=None) -> float:
        """Advances ``duration_s`` simulated seconds (or until Ctrl-C, or the kernel's interrupt in a notebook),
        saying on ``out`` (default: ``sys.stderr`` now) and in the control panel when the simulation falls
        behind real time by more than 2 % over ``report_every_s``; returns simulated / wall time over the run.

        The end is the absolute time ``start + duration_s`` and each report window ends at ``min(end, t +
        report_every_s)``: no remainder of accumulated chunks can leave a window of zero length to spin on.
        The Meshcat server answers the browser from its own thread, so the controls work while this blocks
        (a notebook cell included)."""
        out = sys.stderr if out is None else out
        if not (math.isfinite(report_every_s) and report_every_s > 0):
            raise ValueError(f"report_every_s = {report_every_s!r}: must be a finite time > 0 s")
        if not duration_s >= 0:
            raise ValueError(f"duration_s = {duration_s!r}: must be >= 0 s (math.inf: until Ctrl-C)")
        start, wall_start = self.context.get_time(), time.perf_counter()
        end = start + duration_s
        self.simulator.ResetStatistics()  # pace from now (building took wall time the clock must not count)
        try:
            while self.context.get_time() < end:
                t0, w0 = self.context.get_time(), time.perf_counter()
                self._advance_to(min(end, t0 + report_every_s))
                self.note_pacing((self.context.get_time() - t0) / max(time.perf_counter() - w0, 1e-9), out)
        except KeyboardInterrupt:
            print("drake-hri interact: stopped", file=out)
        return (self.context.get_time() - start) / max(time.perf_counter() - wall_start, 1e-9)

    def note_pacing(self, rate: float, out=None) -> None:
        """Shows ``rate`` (simulated / wall time) and, when the target is real time, warns if it is behind."""
        out = sys.stderr if out is None else out
        behind = self.realtime_rate > 0 and rate < PACING_TOLERANCE * self.realtime_rate
        if behind != self.behind:
            label = f"behind real time ({rate:.2f}x)"
            if behind:
                print(f"drake-hri interact: {label}; the view is slower than the clock", file=out)
                self.meshcat.AddButton(label)
                self._behind_label = label
            else:
                self.meshcat.DeleteButton(self._behind_label)
        self.behind = behind

    def logs(self):
        """Every logged signal so far: name -> :class:`~drake_hri.analysis.TimeSeries`."""
        return {name: spec.read(self.context) for name, spec in self.loop.logs.items()}


def _vehicle_twist(config) -> bool:
    from drake_hri.station.parts import vehicle_params
    from drake_hri.station.parts import make_reference
    params, _ = vehicle_params(config.vehicle, reference=make_reference(config.reference), steps=[], duration_s=0.0)
    return _fully_actuated(params)


def notebook_view(meshcat, *, height_px: int = 500):
    """The Meshcat view inline in a notebook: an IFrame of ``meshcat.web_url()`` (as Drake's own notebooks show
    it), with the controls' panel, under one line saying how to open it from another machine (an ``ssh -L``
    tunnel of the server's port: the server listens on localhost). Make it the last value of a cell."""
    from urllib.parse import urlsplit
    from IPython.display import HTML
    if not (isinstance(height_px, int) and height_px > 0):
        raise ValueError(f"notebook_view.height_px = {height_px!r}: must be a whole number of pixels > 0")
    url = meshcat.web_url()
    port = urlsplit(url).port
    return HTML(f'<iframe src="{url}" width="100%" height="{height_px}" style="border: 1px solid #ccc"></iframe>'
                f'<p>Meshcat at <a href="{url}" target="_blank">{url}</a>; from another machine run '
                f'<code>ssh -L {port}:localhost:{port} USER@THIS_HOST</code> there first, then open that URL.</p>')


def click(meshcat, button: str) -> None:
    """Clicks ``button`` as a browser would (a websocket message into ``meshcat``)."""
    import msgpack
    meshcat._InjectWebsocketMessage(msgpack.packb({"type": "button", "name": button}))


# --------------------------------------------------------------------------------------------------
# The command
# --------------------------------------------------------------------------------------------------
def add_interact_parser(subparsers) -> argparse.ArgumentParser:
    """``drake-hri interact`` on an argparse ``subparsers``."""
    p = subparsers.add_parser(
        "interact", help="push the vehicle yourself, live in Meshcat",
        description="A live simulation paced at real time in Meshcat: push the ring with the controls "
                    "(sliders and buttons in the panel on the right), watch the observer, the wrench split "
                    "and the admittance answer. Runs until Ctrl-C.",
        epilog="example:\n  drake-hri interact --vehicle hexarotor --stiffness 0.5\n"
               "then open the printed URL (from another machine: ssh -L 7000:localhost:7000 HOST first).",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vehicle", choices=sorted(VEHICLES), default="quadrotor",
                   help="the chapter-3 quadrotor or the fully actuated hexarotor (default: quadrotor)")
    p.add_argument("--stiffness", type=float, default=None, help="admittance stiffness S [N/m] at start")
    p.add_argument("--scenario", default=None,
                   help="fly the first vehicle of this catalogue scenario (it needs a ring and an admittance)")
    p.add_argument("--host", default="localhost",
                   help="address the Meshcat server listens on (default: localhost; '*' for every interface)")
    p.add_argument("--port", type=int, default=None, help="Meshcat port (default: the first free from 7000)")
    p.add_argument("--duration", type=float, default=math.inf, help="stop after this simulated time [s]")
    return p


def run_interact(args) -> int:
    """Runs ``drake-hri interact`` (arguments of :func:`add_interact_parser`); exit code (2: a bad argument,
    reported on one line before any server starts)."""
    from drake_hri.viz import StartMeshcat
    try:
        if not args.duration > 0:
            raise ValueError(f"--duration {args.duration}: must be a simulated time > 0 s (default: until Ctrl-C)")
        loop_config(args.vehicle, scenario=args.scenario, stiffness_Npm=args.stiffness)  # before any server
        meshcat = StartMeshcat(host=args.host, port=args.port)
    except ValueError as e:
        print(f"drake-hri: error: {e}", file=sys.stderr)
        return 2
    session = InteractiveSession(args.vehicle, scenario=args.scenario, stiffness_Npm=args.stiffness,
                                 meshcat=meshcat)
    print(f"drake-hri interact: open {meshcat.web_url()} (Ctrl-C stops)", file=sys.stderr, flush=True)
    session.run(args.duration)
    return 0
