"""The multirotor plant: one free body on a MultibodyPlant, Drake ``Propeller`` rotors, visual geometry,
and the adapter to the thesis state vector.

``AddMultirotor(builder, params)`` adds, and wires, these systems::

                      ┌────────────┐ spatial_forces ┌────────────────┐
    rotor_command ───►│ Propeller  ├───────────────►│ force mux      │
    (u = omega^2, n)  └─────▲──────┘                │ (Externally-   │
    external_force[k] ─────────────────────────────►│ AppliedSpatial │
    (ExternallyApplied-     │ body_poses            │ ForceMultiplex)│
     SpatialForce lists)    │                       └───────┬────────┘
                      ┌─────┴────────────────────────────────▼────────┐        ┌──────────────────┐
                      │ MultibodyPlant (continuous) [+ SceneGraph]     ├──────►│ThesisStateAdapter├──► x (12)
                      └───────────────────────────────────────────────┘ state  └──────────────────┘

Rotor i is a Drake ``Propeller`` at ``X_BPi = (R_BPi, p_i)`` (5.1, 5.2) with ``thrust_ratio = k_f`` and
``moment_ratio = spin_i k_m``: thrust ``k_f u_i`` along ``z_Pi`` (5.5) and drag torque ``spin_i k_m u_i``
about it (5.7). With this, the plant integrates (2.5)-(2.7) / (5.12), (5.3) exactly (Drake's free body,
quaternion-based, no Euler singularity in the simulation itself).

The thesis state (4.5) is ``x = [p_W (3), Theta = rpy (3), pdot_W (3), omega_B (3)]`` with
``R_WB = Rz(psi) Ry(theta) Rx(phi)`` (2.2) and ``omega_B`` the body angular velocity expressed in B.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.geometry import Box, Cylinder, SceneGraph
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    ExternallyAppliedSpatialForce,
    ExternallyAppliedSpatialForceMultiplexer,
    MultibodyPlant,
    Propeller,
    PropellerInfo,
)
from pydrake.multibody.tree import RigidBody, RotationalInertia, SpatialInertia
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import FirstOrderLowPassFilter, MatrixGain

from drake_hri.geometry import rotor_positions, rotor_rotation
from drake_hri.params import MultirotorParams
from drake_hri.so3 import rpy_from_entries
from drake_hri.systems_util import kernel

#: Indices into the thesis state vector x (4.5).
P_W = slice(0, 3)
RPY = slice(3, 6)
V_W = slice(6, 9)
W_B = slice(9, 12)
STATE_SIZE = 12


@kernel
def write_thesis_state(q_v, x):
    """Writes the thesis x (12) of the free-body state ``q_v`` (13) into ``x`` (see
    :func:`thesis_state_from_plant_state`)."""
    qw, qx, qy, qz = q_v[0], q_v[1], q_v[2], q_v[3]
    inv = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw * inv, qx * inv, qy * inv, qz * inv
    r00 = 1 - 2 * (qy * qy + qz * qz)
    r01 = 2 * (qx * qy - qw * qz)
    r02 = 2 * (qx * qz + qw * qy)
    r10 = 2 * (qx * qy + qw * qz)
    r11 = 1 - 2 * (qx * qx + qz * qz)
    r12 = 2 * (qy * qz - qw * qx)
    r20 = 2 * (qx * qz - qw * qy)
    r21 = 2 * (qy * qz + qw * qx)
    r22 = 1 - 2 * (qx * qx + qy * qy)
    for i in range(3):
        x[i] = q_v[4 + i]
        x[6 + i] = q_v[10 + i]
    x[3], x[4], x[5] = rpy_from_entries(r00, r10, r20, r21, r22)  # ZYX roll-pitch-yaw of R_WB
    # omega_B = R_WB^T w_WB_W.
    wx, wy, wz = q_v[7], q_v[8], q_v[9]
    x[9] = r00 * wx + r10 * wy + r20 * wz
    x[10] = r01 * wx + r11 * wy + r21 * wz
    x[11] = r02 * wx + r12 * wy + r22 * wz


def thesis_state_from_plant_state(q_v: np.ndarray) -> np.ndarray:
    """Free-body state [q_WB (wxyz), p_WB, w_WB_W, v_WB_W] (13) -> thesis x (12).

    Closed-form quaternion -> R_WB -> ZYX roll-pitch-yaw (the angles of Drake's RollPitchYaw, whose
    class the tests compare against), in one compiled kernel: the adapter runs at every integrator stage
    that needs x.
    """
    x = np.empty(STATE_SIZE)
    write_thesis_state(np.asarray(q_v, dtype=float), x)
    return x


def plant_state_from_thesis_state(x: np.ndarray) -> np.ndarray:
    """Thesis x (12) -> free-body state [q_WB (wxyz), p_WB, w_WB_W, v_WB_W] (13)."""
    x = np.asarray(x, dtype=float).reshape(STATE_SIZE)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x = {x}: every entry of the thesis state must be finite")
    R_WB = RollPitchYaw(x[RPY]).ToRotationMatrix()
    q = R_WB.ToQuaternion()
    return np.concatenate([q.wxyz(), x[P_W], R_WB.multiply(x[W_B]), x[V_W]])


class ThesisStateAdapter(LeafSystem):
    """Converts the free body's MultibodyPlant state into the thesis state x (4.5).

    .. pydrake_system::

        name: ThesisStateAdapter
        input_ports:
        - plant_state
        output_ports:
        - x

    ``plant_state`` (13): ``[q_WB (w, x, y, z), p_WB (m), w_WB_W (rad/s), v_WB_W (m/s)]``, world frame.
    ``x`` (12): ``[p_W (m), rpy (rad, ZYX, (2.2)), pdot_W (m/s), omega_B (rad/s, in B)]``. Direct feedthrough.
    This is the only place where quaternions and world-frame angular velocity are converted.
    """

    def __init__(self):
        super().__init__()
        self.plant_state_input = self.DeclareVectorInputPort("plant_state", 13)
        self.x_output = self.DeclareVectorOutputPort("x", STATE_SIZE, self._calc_x)

    def _calc_x(self, context, output):
        write_thesis_state(self.plant_state_input.Eval(context), output.get_mutable_value())


class RotorLag(Diagram):
    """First-order motor lag ``tau du/dt = u_cmd - u`` per rotor, on commands normalised by u_max.

    .. pydrake_system::

        name: RotorLag
        input_ports:
        - u_cmd
        output_ports:
        - u

    ``u_cmd``, ``u`` (n) [(rad/s)^2]. The filter (Drake's FirstOrderLowPassFilter) integrates u / u_max, an
    O(1) state, so the simulator's error control does not see 1e5-sized rotor states.

    Args:
        params: the vehicle (its u_max scales the state).
        time_constant_s: tau [s], > 0.
    """

    def __init__(self, params: MultirotorParams, time_constant_s: float):
        super().__init__()
        builder = DiagramBuilder()
        scale = params.u_max
        to_unit = builder.AddNamedSystem("normalise", MatrixGain(np.diag(1.0 / scale)))
        self._filter = builder.AddNamedSystem(
            "filter", FirstOrderLowPassFilter(time_constant_s, params.num_rotors))
        from_unit = builder.AddNamedSystem("denormalise", MatrixGain(np.diag(scale)))
        builder.Connect(to_unit.get_output_port(), self._filter.get_input_port())
        builder.Connect(self._filter.get_output_port(), from_unit.get_input_port())
        builder.ExportInput(to_unit.get_input_port(), "u_cmd")
        builder.ExportOutput(from_unit.get_output_port(), "u")
        builder.BuildInto(self)
        self._scale = scale

    def set_initial_output(self, context, u) -> None:
        """Sets the produced u (n) [(rad/s)^2] in this system's context."""
        self._filter.set_initial_output_value(self.GetMutableSubsystemContext(self._filter, context),
                                              np.asarray(u, dtype=float) / self._scale)


@dataclasses.dataclass
class Multirotor:
    """Handles to what :func:`AddMultirotor` added to a builder."""

    params: MultirotorParams
    plant: MultibodyPlant
    scene_graph: typing.Optional[SceneGraph]
    body: RigidBody
    propellers: Propeller
    force_mux: typing.Optional[ExternallyAppliedSpatialForceMultiplexer]
    adapter: ThesisStateAdapter
    rotor_lag: typing.Optional["RotorLag"] = None

    @property
    def rotor_command_input(self):
        """Input port: commanded u = omega^2 per rotor (n) [(rad/s)^2]."""
        if self.rotor_lag is not None:
            return self.rotor_lag.get_input_port()
        return self.propellers.get_command_input_port()

    @property
    def rotor_output(self):
        """Output port: the u the rotors actually produce (n), after the motor lag; None without lag."""
        return None if self.rotor_lag is None else self.rotor_lag.get_output_port()

    @property
    def generalized_force_input(self):
        """Input port: the free body's generalized force (6), ``[tau_W (N m); f_W (N)]`` at the centre of mass,
        world frame (the velocity order of the floating joint); added to the rotors' and the external
        forces. Unconnected, zero."""
        return self.plant.get_applied_generalized_force_input_port()

    @property
    def external_force_inputs(self) -> list:
        """Input ports: lists of ExternallyAppliedSpatialForce (wind, human contact, ...)."""
        if self.force_mux is None:
            return []
        return [self.force_mux.get_input_port(i)
                for i in range(1, self.force_mux.num_input_ports())]

    @property
    def state_output(self):
        """Output port: the thesis state x (12)."""
        return self.adapter.x_output

    def set_thesis_state(self, root_context, x) -> None:
        """Set the free body's state in a (root) context from a thesis state x."""
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositionsAndVelocities(plant_context, plant_state_from_thesis_state(x))

    def set_rotor_output(self, root_context, u) -> None:
        """Initial produced u of the motor lag (e.g. the hover command); no-op without lag."""
        if self.rotor_lag is not None:
            self.rotor_lag.set_initial_output(self.rotor_lag.GetMyMutableContextFromRoot(root_context), u)

    def external_force(self, *, p_BoBq_B, wrench_W) -> ExternallyAppliedSpatialForce:
        """An ExternallyAppliedSpatialForce on the body: ``wrench_W = [f_W; tau_W]`` (N, N m, in W; the
        library's [force; torque] order) applied at the body point ``p_BoBq_B`` [m, B]."""
        from pydrake.multibody.math import SpatialForce
        force = ExternallyAppliedSpatialForce()
        force.body_index = self.body.index()
        force.p_BoBq_B = np.asarray(p_BoBq_B, dtype=float)
        wrench_W = np.asarray(wrench_W, dtype=float)
        force.F_Bq_W = SpatialForce(tau=wrench_W[3:], f=wrench_W[:3])
        return force


def AddMultirotor(builder: DiagramBuilder, params: MultirotorParams, *,
                  num_external_force_inputs: int = 1, show_ring: typing.Optional[bool] = None,
                  time_step: float = 0.0, name: typing.Optional[str] = None,
                  rotor_time_constant_s: float = 0.0, visual: bool = True) -> Multirotor:
    """Adds the multirotor of ``params`` (plant, SceneGraph, propellers, adapter) to ``builder``.

    Args:
        builder: the diagram builder.
        params: vehicle parameters.
        num_external_force_inputs: how many extra ``ExternallyAppliedSpatialForce`` list inputs to merge
            with the rotor forces (each must be connected or fixed). 0 wires the rotors straight in.
        show_ring: draw the interaction ring of chapter 3 (default: when ``params.ring_radius_m > 0``);
            only with ``visual``.
        time_step: MultibodyPlant time step; 0 (default) makes the plant continuous, integrated by the
            simulator's error-controlled integrator.
        name: prefix of the added systems' names (default ``params.name``); give each vehicle of one
            diagram its own.
        rotor_time_constant_s: first-order motor lag between the commanded and the produced u [s]
            (Drake's FirstOrderLowPassFilter); 0 (default) makes the rotors instantaneous, as the thesis'
            controllers assume (Assumption 2.2 and sec 5.2.2). A real brushless motor with a 10-inch
            propeller is in the 20-50 ms range.
        visual: register the body's visual geometry with a SceneGraph (what a Meshcat visualizer draws).
            False adds the plant alone (``Multirotor.scene_graph`` is None): the same dynamics, without
            SceneGraph's pose updates at every integrator stage.

    Returns:
        :class:`Multirotor` with the ports ``rotor_command_input``, ``external_force_inputs`` and
        ``state_output``.
    """
    if num_external_force_inputs < 0:
        raise ValueError(f"num_external_force_inputs = {num_external_force_inputs}: must be >= 0")
    prefix = name or params.name
    if any(system.get_name() == f"{prefix}_plant" for system in builder.GetSystems()):
        raise ValueError(f"AddMultirotor name = {prefix!r}: the builder already has a vehicle of that name (its "
                         f"system '{prefix}_plant'); give each vehicle of one diagram its own name")
    if visual:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
        scene_graph.set_name(f"{prefix}_scene_graph")
    else:
        plant, scene_graph = builder.AddSystem(MultibodyPlant(time_step)), None
    plant.set_name(f"{prefix}_plant")
    ixx, iyy, izz, ixy, ixz, iyz = params.inertia_kgm2
    inertia = SpatialInertia.MakeFromCentralInertia(
        params.mass_kg, np.zeros(3), RotationalInertia(ixx, iyy, izz, ixy, ixz, iyz))
    body = plant.AddRigidBody(params.name, inertia)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -params.gravity_mps2])
    if visual:
        _register_visuals(plant, body, params, params.ring_radius_m > 0 if show_ring is None else show_ring)
    plant.Finalize()

    infos = [PropellerInfo(body.index(),
                           RigidTransform(rotor_rotation(r), p),
                           thrust_ratio=r.k_f, moment_ratio=r.spin * r.k_m)
             for r, p in zip(params.rotors, rotor_positions(params))]
    propellers = builder.AddNamedSystem(f"{prefix}_propellers", Propeller(infos))
    builder.Connect(plant.get_body_poses_output_port(), propellers.get_body_poses_input_port())
    rotor_lag = None
    if not (math.isfinite(rotor_time_constant_s) and rotor_time_constant_s >= 0):
        raise ValueError(f"rotor_time_constant_s = {rotor_time_constant_s!r}: must be finite and >= 0")
    if rotor_time_constant_s > 0:
        rotor_lag = builder.AddNamedSystem(
            f"{prefix}_rotor_lag", RotorLag(params, rotor_time_constant_s))
        builder.Connect(rotor_lag.get_output_port(), propellers.get_command_input_port())
    force_mux = None
    if num_external_force_inputs == 0:
        builder.Connect(propellers.get_spatial_forces_output_port(),
                        plant.get_applied_spatial_force_input_port())
    else:
        force_mux = builder.AddNamedSystem(
            f"{prefix}_force_mux",
            ExternallyAppliedSpatialForceMultiplexer(1 + num_external_force_inputs))
        builder.Connect(propellers.get_spatial_forces_output_port(), force_mux.get_input_port(0))
        builder.Connect(force_mux.get_output_port(), plant.get_applied_spatial_force_input_port())
    adapter = builder.AddNamedSystem(f"{prefix}_state_adapter", ThesisStateAdapter())
    builder.Connect(plant.get_state_output_port(), adapter.plant_state_input)
    return Multirotor(params=params, plant=plant, scene_graph=scene_graph, body=body,
                      propellers=propellers, force_mux=force_mux, adapter=adapter, rotor_lag=rotor_lag)


# --------------------------------------------------------------------------------------------------
# Visual geometry (illustration only: the body has no collision geometry)
# --------------------------------------------------------------------------------------------------
_HUB = np.array([0.25, 0.25, 0.28, 1.0])
_ARM = np.array([0.15, 0.15, 0.15, 1.0])
_FRONT = np.array([0.85, 0.1, 0.1, 1.0])
_SPIN_POS = np.array([0.2, 0.45, 0.9, 0.75])  # spin +1: drag torque +k_m u about z_P
_SPIN_NEG = np.array([0.95, 0.55, 0.1, 0.75])
_RING = np.array([0.6, 0.6, 0.6, 0.8])


def _register_visuals(plant, body, params: MultirotorParams, show_ring: bool) -> None:
    arm = float(np.mean([r.arm_length_m for r in params.rotors]))
    plant.RegisterVisualGeometry(body, RigidTransform(), Box(0.35 * arm, 0.35 * arm, 0.12 * arm),
                                 "hub", _HUB)
    prop_radius = min(0.45 * arm, arm * math.sin(math.pi / params.num_rotors) * 0.95)
    for i, (rotor, p) in enumerate(zip(params.rotors, rotor_positions(params))):
        R_BA = RotationMatrix.MakeZRotation(rotor.arm_angle_rad)
        plant.RegisterVisualGeometry(
            body, RigidTransform(R_BA, 0.5 * p), Box(rotor.arm_length_m, 0.05 * arm, 0.05 * arm),
            f"arm_{i + 1}", _FRONT if i == 0 else _ARM)
        R_BP = rotor_rotation(rotor)
        axis = R_BP.multiply(np.array([0.0, 0.0, 1.0]))
        plant.RegisterVisualGeometry(
            body, RigidTransform(R_BP, p + 0.06 * arm * axis), Cylinder(prop_radius, 0.01 * arm),
            f"rotor_{i + 1}", _SPIN_POS if rotor.spin > 0 else _SPIN_NEG)
        plant.RegisterVisualGeometry(
            body, RigidTransform(R_BP, p + 0.03 * arm * axis), Cylinder(0.04 * arm, 0.06 * arm),
            f"motor_{i + 1}", _ARM)
    if show_ring and params.ring_radius_m > 0:
        L = params.ring_radius_m
        segments = 48
        seg_len = 2 * L * math.sin(math.pi / segments) * 1.05
        for k in range(segments):
            theta = 2 * math.pi * (k + 0.5) / segments
            # Cylinder axis (z) along the ring's tangent.
            R = RotationMatrix.MakeZRotation(theta) @ RotationMatrix.MakeXRotation(math.pi / 2)
            plant.RegisterVisualGeometry(
                body, RigidTransform(R, [L * math.cos(theta), L * math.sin(theta), 0.0]),
                Cylinder(0.012, seg_len), f"ring_{k}", _RING)
