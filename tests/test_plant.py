"""The multirotor plant against hand-derived Newton-Euler (2.5)-(2.7), Drake's QuadrotorPlant and
SpatialForce.Shift; hover drift and full actuation."""

import math

import numpy as np
import pytest
from pydrake.examples import QuadrotorPlant
from pydrake.math import RollPitchYaw
from pydrake.multibody.math import SpatialForce
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri.geometry import allocation_matrix, hover_command
from drake_hri.params import MultirotorParams
from drake_hri.plant import (
    AddMultirotor,
    P_W,
    RPY,
    STATE_SIZE,
    V_W,
    W_B,
    ThesisStateAdapter,
    plant_state_from_thesis_state,
    thesis_state_from_plant_state,
)
from drake_hri.so3 import angular_acceleration_from_euler, angular_velocity_from_euler, euler_rates_from_angular_velocity

E3 = np.array([0.0, 0.0, 1.0])


def build(params, num_external_force_inputs=1, visual=True):
    builder = DiagramBuilder()
    m = AddMultirotor(builder, params, num_external_force_inputs=num_external_force_inputs, visual=visual)
    builder.ExportInput(m.rotor_command_input, "u")
    for i, port in enumerate(m.external_force_inputs):
        builder.ExportInput(port, f"external_force_{i}")
    builder.ExportOutput(m.state_output, "x")
    builder.ExportOutput(m.plant.get_generalized_acceleration_output_port(), "vdot")
    diagram = builder.Build()
    return diagram, m


def random_state(rng):
    x = np.zeros(STATE_SIZE)
    x[P_W] = rng.uniform(-1, 1, 3)
    x[RPY] = rng.uniform([-0.6, -0.6, -math.pi], [0.6, 0.6, math.pi])
    x[V_W] = rng.uniform(-1, 1, 3)
    x[W_B] = rng.uniform(-2, 2, 3)
    return x


def newton_euler(params, x, u, f_ext_W=np.zeros(3), tau_ext_B=np.zeros(3)):
    """(2.5)/(5.12) and (2.6)/(5.3) by hand: pddot_W and d(omega_B)/dt."""
    R = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()
    J = allocation_matrix(params)
    w = x[W_B]
    I = params.inertia_matrix
    pddot = -params.gravity_mps2 * E3 + (R @ (J[:3] @ u) + f_ext_W) / params.mass_kg
    wdot = np.linalg.solve(I, -np.cross(w, I @ w) + J[3:] @ u + tau_ext_B)
    return pddot, wdot


def evaluate(diagram, m, x, u, forces=()):
    context = diagram.CreateDefaultContext()
    m.set_thesis_state(context, x)
    diagram.get_input_port(0).FixValue(context, u)
    if diagram.num_input_ports() > 1:
        diagram.get_input_port(1).FixValue(context, list(forces))
    vdot = diagram.GetOutputPort("vdot").Eval(context)
    R = RollPitchYaw(x[RPY]).ToRotationMatrix()
    # Free-body generalized acceleration: [alpha_WB_W; a_WB_W]; alpha_W = R d(omega_B)/dt.
    return vdot[3:], R.inverse().multiply(vdot[:3]), diagram.GetOutputPort("x").Eval(context)


@pytest.mark.parametrize("visual", [True, False])
@pytest.mark.parametrize("preset", ["thesis_table_2_1", "thesis_table_5_2", "thesis_table_6_1"])
def test_free_flight_matches_newton_euler(preset, visual):
    """With its visual geometry on a SceneGraph or without (``visual=False``: no SceneGraph at all)."""
    params = MultirotorParams.preset(preset)
    diagram, m = build(params, visual=visual)
    assert (m.scene_graph is not None) == visual
    assert m.plant.geometry_source_is_registered() == visual
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = random_state(rng)
        u = rng.uniform(0, 1, params.num_rotors) * params.u_max
        pddot, wdot, x_out = evaluate(diagram, m, x, u)
        pddot_ref, wdot_ref = newton_euler(params, x, u)
        np.testing.assert_allclose(pddot, pddot_ref, atol=1e-10 * max(1, np.abs(pddot_ref).max()))
        np.testing.assert_allclose(wdot, wdot_ref, atol=1e-9 * max(1, np.abs(wdot_ref).max()))
        np.testing.assert_allclose(x_out, x, atol=1e-12)


def test_external_force_at_com_and_offset_point():
    """A known force and torque at the CoM, then the same force at an offset point: the extra torque is
    p x F (2.6), and it equals what SpatialForce.Shift gives."""
    params = MultirotorParams.thesis_table_3_1()
    diagram, m = build(params)
    x = np.zeros(STATE_SIZE)
    x[RPY] = [0.2, -0.1, 0.7]
    x[W_B] = [0.3, -0.2, 0.5]
    u = hover_command(params)
    R = RollPitchYaw(x[RPY]).ToRotationMatrix()
    f_W = np.array([1.0, -2.0, 0.5])
    tau_W = np.array([0.05, 0.02, -0.03])
    p_B = np.array([params.ring_radius_m, 0.0, 0.0])  # a point of the ring
    tau_B = R.inverse().multiply(tau_W)

    at_com = m.external_force(p_BoBq_B=np.zeros(3), wrench_W=np.concatenate([f_W, tau_W]))
    pddot, wdot, _ = evaluate(diagram, m, x, u, [at_com])
    pddot_ref, wdot_ref = newton_euler(params, x, u, f_W, tau_B)
    np.testing.assert_allclose(pddot, pddot_ref, atol=1e-12)
    np.testing.assert_allclose(wdot, wdot_ref, atol=1e-10)

    at_point = m.external_force(p_BoBq_B=p_B, wrench_W=np.concatenate([f_W, np.zeros(3)]))
    pddot, wdot, _ = evaluate(diagram, m, x, u, [at_point])
    torque_B = np.cross(p_B, R.inverse().multiply(f_W))  # p x F, in B
    pddot_ref, wdot_ref = newton_euler(params, x, u, f_W, torque_B)
    np.testing.assert_allclose(pddot, pddot_ref, atol=1e-12)
    np.testing.assert_allclose(wdot, wdot_ref, atol=1e-10)
    # The same torque from Drake: shift the spatial force from the point Bq to Bo.
    shifted = SpatialForce(tau=np.zeros(3), f=f_W).Shift(-R.multiply(p_B))
    np.testing.assert_allclose(R.inverse().multiply(shifted.rotational()), torque_B, atol=1e-14)


def quadrotor_plant_for(params):
    """pydrake.examples.QuadrotorPlant with the same mass, inertia, arm and coefficients.

    Its rotors sit at +x, +y, -x, -y (ours: 1 +x, 2 -y, 3 -x, 4 +y) and its yaw moment is
    kM (u0 - u1 + u2 - u3), the opposite of (2.16)'s sign for the same positions, hence kM = -d.
    """
    r = params.rotors[0]
    return QuadrotorPlant(params.mass_kg, r.arm_length_m, params.inertia_matrix, r.k_f, -r.k_m)


OURS_TO_THEIRS = [0, 3, 2, 1]  # their rotor j is our rotor OURS_TO_THEIRS[j]


def to_drake_state(x):
    return np.concatenate([x[P_W], x[RPY], x[V_W], euler_rates_from_angular_velocity(x[RPY], x[W_B], np.zeros(3))[0]])


def test_matches_pydrake_quadrotor_plant_derivatives():
    params = MultirotorParams.thesis_table_2_1()
    ours, m = build(params)
    theirs = quadrotor_plant_for(params)
    their_context = theirs.CreateDefaultContext()
    rng = np.random.default_rng(11)
    for _ in range(10):
        x = random_state(rng)
        u = rng.uniform(0.2, 1.0, 4) * params.u_max
        pddot, wdot, _ = evaluate(ours, m, x, u)
        their_context.SetContinuousState(to_drake_state(x))
        theirs.get_input_port(0).FixValue(their_context, u[OURS_TO_THEIRS])
        xdot = theirs.EvalTimeDerivatives(their_context).CopyToVector()
        rpydot = xdot[3:6]
        np.testing.assert_allclose(pddot, xdot[6:9], atol=1e-9)
        np.testing.assert_allclose(angular_velocity_from_euler(x[RPY], rpydot), x[W_B], atol=1e-12)
        np.testing.assert_allclose(angular_acceleration_from_euler(x[RPY], rpydot, xdot[9:12]), wdot,
                                   atol=1e-8 * max(1, np.abs(wdot).max()))


def test_matches_pydrake_quadrotor_plant_trajectory():
    params = MultirotorParams.thesis_table_2_1()
    u = hover_command(params) * np.array([1.01, 0.995, 1.0, 1.003])  # tumbles slowly, stays regular
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = [0.0, 0.0, 1.0]
    x0[W_B] = [0.1, -0.05, 0.2]
    config = SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-12, max_step_size=1e-3)

    builder = DiagramBuilder()
    m = AddMultirotor(builder, params, num_external_force_inputs=0)
    src = builder.AddSystem(ConstantVectorSource(u))
    builder.Connect(src.get_output_port(), m.rotor_command_input)
    ours = Simulator(builder.Build())
    ApplySimulatorConfig(config, ours)
    m.set_thesis_state(ours.get_mutable_context(), x0)
    ours.AdvanceTo(2.0)
    x_ours = m.state_output.Eval(m.adapter.GetMyContextFromRoot(ours.get_context()))

    builder = DiagramBuilder()
    plant = builder.AddSystem(quadrotor_plant_for(params))
    src = builder.AddSystem(ConstantVectorSource(u[OURS_TO_THEIRS]))
    builder.Connect(src.get_output_port(), plant.get_input_port(0))
    theirs = Simulator(builder.Build())
    ApplySimulatorConfig(config, theirs)
    plant.GetMyMutableContextFromRoot(theirs.get_mutable_context()).SetContinuousState(to_drake_state(x0))
    theirs.AdvanceTo(2.0)
    x_theirs = plant.GetMyContextFromRoot(theirs.get_context()).get_continuous_state_vector().CopyToVector()

    assert np.linalg.norm(x_ours[P_W] - x0[P_W]) > 0.05  # the test moves
    np.testing.assert_allclose(x_ours[P_W], x_theirs[:3], atol=1e-6)
    np.testing.assert_allclose(x_ours[RPY], x_theirs[3:6], atol=1e-6)
    np.testing.assert_allclose(x_ours[V_W], x_theirs[6:9], atol=1e-6)
    np.testing.assert_allclose(angular_velocity_from_euler(x_theirs[3:6], x_theirs[9:12]), x_ours[W_B], atol=1e-6)


def test_tilted_hexarotor_holds_a_12_degree_roll_and_the_untilted_cannot():
    params = MultirotorParams.thesis_table_5_2()
    rpy = (math.radians(12), 0.0, 0.0)
    u = hover_command(params, rpy=rpy)
    assert np.all(u >= 0) and np.all(u <= params.u_max)
    diagram, m = build(params)
    x = np.zeros(STATE_SIZE)
    x[RPY] = rpy
    pddot, wdot, _ = evaluate(diagram, m, x, u)
    np.testing.assert_allclose(pddot, 0.0, atol=1e-12)
    np.testing.assert_allclose(wdot, 0.0, atol=1e-11)
    # Untilted: the thrust is along z_B, so any u gives a lateral world force g tan(12 deg)-ish ≠ 0.
    flat = params.with_tilts(0.0, 0.0)
    with pytest.raises(ValueError, match="rank 4"):
        hover_command(flat, rpy=rpy)
    F_flat = allocation_matrix(flat)[:3]
    R = RollPitchYaw(rpy).ToRotationMatrix().matrix()
    # Zero lateral acceleration needs (R F u)_y = 0 -> u = 0, which cannot lift the weight.
    lateral = (R @ F_flat)[1]
    vertical = (R @ F_flat)[2]
    assert np.all(lateral < 0) and np.all(vertical > 0)  # every rotor pushes sideways: no u cancels it


@pytest.mark.parametrize("preset", ["thesis_table_2_1", "thesis_table_5_2"])
def test_hover_drifts_less_than_1e6_in_10_s(preset):
    params = MultirotorParams.preset(preset)
    builder = DiagramBuilder()
    m = AddMultirotor(builder, params, num_external_force_inputs=0)
    src = builder.AddSystem(ConstantVectorSource(hover_command(params)))
    builder.Connect(src.get_output_port(), m.rotor_command_input)
    sim = Simulator(builder.Build())
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = [0.3, -0.2, 1.0]
    m.set_thesis_state(sim.get_mutable_context(), x0)
    sim.AdvanceTo(10.0)
    x = m.state_output.Eval(m.adapter.GetMyContextFromRoot(sim.get_context()))
    assert np.linalg.norm(x[P_W] - x0[P_W]) < 1e-6
    assert np.abs(x[RPY]).max() < 1e-6


def test_state_adapter_round_trip_and_ports():
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = random_state(rng)
        np.testing.assert_allclose(thesis_state_from_plant_state(plant_state_from_thesis_state(x)), x,
                                   atol=1e-12)
    adapter = ThesisStateAdapter()
    assert adapter.get_input_port(0).get_name() == "plant_state" and adapter.get_input_port(0).size() == 13
    assert adapter.get_output_port(0).get_name() == "x" and adapter.get_output_port(0).size() == STATE_SIZE
    assert adapter.HasDirectFeedthrough(0, 0)
    with pytest.raises(ValueError, match="finite"):
        plant_state_from_thesis_state(np.full(STATE_SIZE, np.nan))


def test_plant_ports_and_errors():
    params = MultirotorParams.thesis_table_5_2()
    diagram, m = build(params, num_external_force_inputs=2)
    assert m.rotor_command_input.size() == 6
    assert len(m.external_force_inputs) == 2
    assert m.state_output.size() == STATE_SIZE
    with pytest.raises(ValueError, match="num_external_force_inputs"):
        AddMultirotor(DiagramBuilder(), params, num_external_force_inputs=-1)
    # two vehicles of one name (by default the preset's) are refused where the second is added, not by
    # Drake's Build, which ends with a SystemExit that names no system
    builder = DiagramBuilder()
    AddMultirotor(builder, params, visual=False)
    with pytest.raises(ValueError, match="already has a vehicle of that name .* give each vehicle"):
        AddMultirotor(builder, params, visual=False)
    AddMultirotor(builder, params, visual=False, name="second")


def test_state_adapter_angles_are_drakes_roll_pitch_yaw():
    """The adapter's closed-form conversion agrees with Drake's RotationMatrix/RollPitchYaw classes."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix
    rng = np.random.default_rng(5)
    for _ in range(200):
        q = rng.normal(size=4)
        q_v = np.concatenate([q, rng.normal(size=9)])
        R = RotationMatrix(Quaternion(q / np.linalg.norm(q)))
        x = thesis_state_from_plant_state(q_v)
        np.testing.assert_allclose(x[RPY], RollPitchYaw(R).vector(), atol=1e-10)
        np.testing.assert_allclose(x[W_B], R.inverse().multiply(q_v[7:10]), atol=1e-12)
        np.testing.assert_array_equal(x[P_W], q_v[4:7])
        np.testing.assert_array_equal(x[V_W], q_v[10:13])


def test_rotor_lag_is_a_first_order_response_and_starts_where_it_is_set():
    params = MultirotorParams.thesis_table_4_1()
    tau = 0.03
    builder = DiagramBuilder()
    m = AddMultirotor(builder, params, num_external_force_inputs=0, rotor_time_constant_s=tau)
    u_hover = hover_command(params)
    u_cmd = u_hover * np.array([1.2, 0.9, 1.1, 1.0])
    src = builder.AddSystem(ConstantVectorSource(u_cmd))
    builder.Connect(src.get_output_port(), m.rotor_command_input)
    sim = Simulator(builder.Build())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-10), sim)
    context = sim.get_mutable_context()
    m.set_thesis_state(context, np.zeros(STATE_SIZE))
    m.set_rotor_output(context, u_hover)
    lag_context = m.rotor_lag.GetMyContextFromRoot(context)
    np.testing.assert_allclose(m.rotor_output.Eval(lag_context), u_hover)
    sim.AdvanceTo(0.05)
    expected = u_cmd + (u_hover - u_cmd) * math.exp(-0.05 / tau)
    np.testing.assert_allclose(m.rotor_output.Eval(m.rotor_lag.GetMyContextFromRoot(sim.get_context())),
                               expected, rtol=1e-8)
    with pytest.raises(ValueError, match="rotor_time_constant_s"):
        AddMultirotor(DiagramBuilder(), params, rotor_time_constant_s=-1.0)
    assert AddMultirotor(DiagramBuilder(), params).rotor_output is None


def test_state_adapter_port_is_drakes_roll_pitch_yaw_and_body_rate():
    """The adapter's output port (written in place by its kernel) against Drake's Quaternion ->
    RotationMatrix -> RollPitchYaw and R^T w."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix
    adapter = ThesisStateAdapter()
    context = adapter.CreateDefaultContext()
    rng = np.random.default_rng(11)
    for _ in range(50):
        q = rng.normal(size=4)
        q_v = np.concatenate([q, rng.normal(size=9)])
        adapter.plant_state_input.FixValue(context, q_v)
        x = adapter.x_output.Eval(context)
        R = RotationMatrix(Quaternion(q / np.linalg.norm(q)))
        np.testing.assert_allclose(x[RPY], RollPitchYaw(R).vector(), atol=1e-10)
        np.testing.assert_allclose(x[W_B], R.inverse().multiply(q_v[7:10]), atol=1e-12)
        np.testing.assert_array_equal(x[P_W], q_v[4:7])
        np.testing.assert_array_equal(x[V_W], q_v[10:13])


def _schedule_oracle(steps, t, rpy):
    """[(p_B, f_W, tau_W)] of the active steps and [f_W; tau_B] about the centre of mass, from the steps'
    definitions with Drake's rotations and SpatialForce.Shift."""
    from pydrake.math import RotationMatrix
    R_WB = RollPitchYaw(rpy).ToRotationMatrix()
    R_WF = {"W": RotationMatrix(), "H": RotationMatrix.MakeZRotation(rpy[2]), "B": R_WB}
    applied, total = [], SpatialForce(np.zeros(3), np.zeros(3))
    for s in steps:
        if s.t_start_s <= t < s.t_end_s:
            F = SpatialForce(tau=R_WF[s.frame].multiply(s.torque_Nm), f=R_WF[s.frame].multiply(s.force_N))
            applied.append((np.asarray(s.point_B_m), F.translational(), F.rotational()))
            total += F.Shift(-R_WB.multiply(s.point_B_m))
    return applied, np.concatenate([total.translational(), R_WB.inverse().multiply(total.rotational())])


def test_wrench_schedule_in_every_frame_and_point_against_drake():
    """ExternalWrenchSchedule: each frame (W, H, B), at the centre of mass and off it, overlapping, with
    half-open windows, against :func:`_schedule_oracle`; a world-frame schedule does not read x."""
    from pydrake.multibody.tree import BodyIndex
    from drake_hri.disturbances import ExternalWrenchSchedule, WrenchStep
    steps = [WrenchStep(0.0, 2.0, force_N=[1.0, -2.0, 0.5]),
             WrenchStep(1.0, 3.0, force_N=[0.0, 0.3, -1.0], torque_Nm=[0.1, 0.0, -0.2], point_B_m=[0.2, 0.0, 0.1]),
             WrenchStep(1.5, 2.5, force_N=[2.0, 1.0, 0.0], torque_Nm=[0.0, 0.05, 0.1], frame="H",
                        point_B_m=[0.0, -0.3, 0.0]),
             WrenchStep(2.0, math.inf, force_N=[0.4, 0.0, 3.0], torque_Nm=[0.2, -0.1, 0.3], frame="B",
                        point_B_m=[-0.1, 0.25, 0.05])]
    system = ExternalWrenchSchedule(BodyIndex(1), steps)
    # Attitudes change within a segment and come back (the system reuses its last list for an unchanged one).
    for t, rpy in ((-1.0, (0.3, -0.2, 1.1)), (0.0, (0.3, -0.2, 1.1)), (0.5, (0.3, -0.2, 1.1)),
                   (1.0, (0.3, -0.2, 1.1)), (1.5, (0.3, -0.2, 1.1)), (1.9999999, (0.3, -0.2, 1.1)),
                   (2.0, (0.3, -0.2, 1.1)), (2.1, (0.3, -0.2, 1.1)), (2.2, (-0.4, 0.1, -2.0)),
                   (2.3, (0.3, -0.2, 1.1)), (2.4, (0.3, -0.2, 1.1)), (2.5, (0.3, -0.2, 1.1)),
                   (2.6, (0.0, 0.0, 0.7)), (3.0, (0.0, 0.0, 0.7)), (40.0, (0.3, -0.2, 1.1))):
        x = np.zeros(STATE_SIZE)
        x[RPY] = rpy
        context = system.CreateDefaultContext()
        context.SetTime(t)
        system.x_input.FixValue(context, x)
        applied, truth = _schedule_oracle(steps, t, rpy)
        forces = system.spatial_forces_output.Eval(context)
        assert len(forces) == len(applied), t
        for F, (p_B, f_W, tau_W) in zip(forces, applied):
            assert F.body_index == BodyIndex(1)
            np.testing.assert_array_equal(F.p_BoBq_B, p_B)
            np.testing.assert_allclose(F.F_Bq_W.translational(), f_W, rtol=1e-14, atol=1e-15)
            np.testing.assert_allclose(F.F_Bq_W.rotational(), tau_W, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(system.wrench_true_output.Eval(context), truth, rtol=1e-13, atol=1e-14)
    world = ExternalWrenchSchedule(BodyIndex(1), [s for s in steps if s.frame == "W"])
    assert not world.HasDirectFeedthrough(0, 0) and world.HasDirectFeedthrough(0, 1)
    assert system.HasDirectFeedthrough(0, 0)


def test_generalized_force_input_is_a_world_wrench_at_the_centre_of_mass():
    """``Multirotor.generalized_force_input`` = [tau_W; f_W] at the CoM: Newton-Euler (2.5)-(2.7) with that
    wrench, as the same wrench through the external force input gives."""
    params = MultirotorParams.thesis_table_6_1()
    builder = DiagramBuilder()
    m = AddMultirotor(builder, params, num_external_force_inputs=0)
    builder.ExportInput(m.rotor_command_input, "u")
    builder.ExportInput(m.generalized_force_input, "tau_f_W")
    builder.ExportOutput(m.plant.get_generalized_acceleration_output_port(), "vdot")
    diagram = builder.Build()
    x = np.zeros(STATE_SIZE)
    x[RPY] = [0.2, -0.1, 0.7]
    x[W_B] = [0.3, -0.2, 0.5]
    u = hover_command(params)
    f_W, tau_W = np.array([1.0, -2.0, 0.5]), np.array([0.05, 0.02, -0.03])
    context = diagram.CreateDefaultContext()
    m.set_thesis_state(context, x)
    diagram.get_input_port(0).FixValue(context, u)
    diagram.get_input_port(1).FixValue(context, np.concatenate([tau_W, f_W]))
    vdot = diagram.GetOutputPort("vdot").Eval(context)
    R = RollPitchYaw(x[RPY]).ToRotationMatrix()
    pddot_ref, wdot_ref = newton_euler(params, x, u, f_W, R.inverse().multiply(tau_W))
    np.testing.assert_allclose(vdot[3:], pddot_ref, atol=1e-12)
    np.testing.assert_allclose(R.inverse().multiply(vdot[:3]), wdot_ref, atol=1e-10)


def _wrench_sources():
    """Steps in every frame and off the centre of mass, a gust and ring pushes (two at once, H and B)."""
    from pydrake.multibody.tree import BodyIndex
    from drake_hri.disturbances import ExternalWrenchSchedule, HumanContact, RingPush, WindGust, WindGustConfig, WrenchStep
    return [
        ExternalWrenchSchedule(BodyIndex(1), [
            WrenchStep(0.5, 2.0, force_N=[1.0, -2.0, 0.5]),
            WrenchStep(1.0, 3.0, force_N=[0.0, 0.3, -1.0], torque_Nm=[0.1, 0.0, -0.2], frame="H",
                       point_B_m=[0.2, 0.0, 0.1]),
            WrenchStep(2.0, math.inf, force_N=[0.4, 0.0, 3.0], torque_Nm=[0.2, -0.1, 0.3], frame="B")]),
        WindGust(BodyIndex(1), WindGustConfig(t_start_s=1.0, t_end_s=2.5, frame="B", seed=3)),
        HumanContact(BodyIndex(1), ring_radius_m=0.3, pushes=[
            RingPush(1.0, 2.0, angle_deg=45.0, inward_N=2.0, ramp_s=0.3),
            RingPush(1.5, 2.8, angle_deg=200.0, inward_N=1.0, tangential_N=0.5, ramp_s=0.2, frame="B")])]


def test_wrench_true_of_samples_is_the_output_at_each_sample():
    """``wrench_true_of_samples(t, x)`` (what the station's logs derive the truth with, one kernel after the
    other) equals the ``wrench_true`` output evaluated at each (t, x) (the rotation and the total in one
    kernel, ``_rotated_total``, where a segment needs the attitude), bit for bit, for steps in every frame and
    off the centre of mass, a gust and ring pushes, across their windows."""
    from pydrake.multibody.tree import BodyIndex
    from drake_hri.disturbances import ExternalWrenchSchedule
    sources = _wrench_sources()
    rng = np.random.default_rng(4)
    t = np.sort(np.concatenate([rng.uniform(0.0, 4.0, 40), [0.5, 1.0, 1.5, 2.0, 2.5, 2.8, 3.0]]))
    x = rng.uniform(-0.4, 0.4, (len(t), STATE_SIZE))
    for source in sources:
        derived = source.wrench_true_of_samples(t, x)
        context = source.CreateDefaultContext()
        for k in range(len(t)):
            context.SetTime(t[k])
            source.x_input.FixValue(context, x[k])
            np.testing.assert_array_equal(derived[k], source.wrench_true_output.Eval(context),
                                          err_msg=f"{type(source).__name__} at t = {t[k]}")
        assert np.count_nonzero(np.abs(derived).sum(axis=1)) > 10

    class InItsState(ExternalWrenchSchedule):  # like the workbench's hand: its wrench is in its context
        def _active(self, context):
            return None
    with pytest.raises(TypeError, match="InItsState.wrench_true_of_samples: its sources are in its own state"):
        InItsState(BodyIndex(1), []).wrench_true_of_samples(t, x)


def test_generalized_force_output_is_what_the_plant_makes_of_the_force_list():
    """A source's ``generalized_force`` (what the station's loop without a held sample feeds the plant)
    drives the plant to the same accelerations as its ``spatial_forces`` list, which Drake shifts to the
    centre of mass by the body's own pose: both wired to the vehicle's state, tilted and yawed, at times
    inside and across the windows (ramps, two pushes at once, a step off the centre of mass in H)."""
    params = MultirotorParams.thesis_table_6_1()
    x = np.zeros(STATE_SIZE)
    x[RPY] = [0.25, -0.15, 0.8]
    x[W_B] = [0.3, -0.2, 0.5]
    for make in range(3):
        vdot = {}
        for path in ("spatial_forces", "generalized_force"):
            builder = DiagramBuilder()
            m = AddMultirotor(builder, params, num_external_force_inputs=int(path == "spatial_forces"))
            source = builder.AddSystem(_wrench_sources()[make])
            builder.Connect(m.state_output, source.x_input)
            builder.Connect(getattr(source, f"{path}_output"), m.external_force_inputs[0]
                            if path == "spatial_forces" else m.generalized_force_input)
            builder.ExportInput(m.rotor_command_input, "u")
            builder.ExportOutput(m.plant.get_generalized_acceleration_output_port(), "vdot")
            diagram = builder.Build()
            context = diagram.CreateDefaultContext()
            m.set_thesis_state(context, x)
            diagram.get_input_port(0).FixValue(context, hover_command(params))
            vdot[path] = []
            for t in (0.2, 0.6, 1.1, 1.25, 1.6, 1.9, 2.1, 2.6, 3.5):
                context.SetTime(t)
                vdot[path].append(diagram.GetOutputPort("vdot").Eval(context).copy())
        moved = np.abs(np.array(vdot["spatial_forces"]) - vdot["spatial_forces"][0]).max()
        assert moved > 0.1, type(source).__name__  # the windows do change the accelerations
        np.testing.assert_allclose(vdot["generalized_force"], vdot["spatial_forces"], rtol=1e-12, atol=1e-12,
                                   err_msg=type(source).__name__)


def test_generalized_force_of_steps_at_the_centre_of_mass_in_every_frame():
    """world(t) + A(x) local(t) of W, H and B steps at the CoM (A: FrameRotations of x), through Drake's
    LinearTransformDensity as the station wires it, equals the sum of the steps' wrenches rotated with
    Drake's RotationMatrix (:func:`_schedule_oracle`), at every switch time, just before it and far after
    the last; W steps alone need no rotation (local None), H or B steps alone no world part. None for a step
    off the centre of mass, or for H / B steps whose attitude is not a held sample."""
    from pydrake.common import RandomDistribution
    from pydrake.systems.primitives import LinearTransformDensity
    from drake_hri.disturbances import FrameRotations, WrenchStep, generalized_force_of_steps
    steps = [WrenchStep(-0.5, 2.0, force_N=[1.0, -2.0, 0.5]),
             WrenchStep(1.0, 3.0, force_N=[0.0, 0.3, -1.0], torque_Nm=[0.1, 0.0, -0.2], frame="H"),
             WrenchStep(1.0, math.inf, force_N=[0.4, 0.0, 3.0], torque_Nm=[0.0, 0.05, 0.1], frame="B"),
             WrenchStep(2.5, 2.75, torque_Nm=[0.3, -0.1, 0.2], frame="B")]
    for chosen in (steps, steps[2:], steps[1:2]):
        force = generalized_force_of_steps(chosen, attitude_held=True)
        assert force.frames == tuple(f for f in ("H", "B") if any(s.frame == f for s in chosen))
        assert (force.world is None) == all(s.frame != "W" for s in chosen)
        rotations = FrameRotations(force.frames)
        rotate = LinearTransformDensity(RandomDistribution.kGaussian, force.local.rows(), 6)
        rotations_context, context = rotations.CreateDefaultContext(), rotate.CreateDefaultContext()
        for rpy in ((0.3, -0.2, 1.1), (-0.4, 0.1, -2.0)):
            x = np.zeros(STATE_SIZE)
            x[RPY] = rpy
            rotations.x_input.FixValue(rotations_context, x)
            rotate.get_input_port_A().FixValue(context, rotations.rotations_output.Eval(rotations_context))
            for t in (-10.0, -0.5 - 1e-12, -0.5, 0.0, 1.0 - 1e-12, 1.0, 2.0, 2.5, 2.75, 3.0, 1e4):
                rotate.get_input_port_w_in().FixValue(context, force.local.value(t).ravel())
                if force.world is not None:
                    rotate.get_input_port_b().FixValue(context, force.world.value(t).ravel())
                applied, _ = _schedule_oracle(chosen, t, rpy)
                f_W = sum((f for _, f, _ in applied), np.zeros(3))
                tau_W = sum((tau for _, _, tau in applied), np.zeros(3))
                np.testing.assert_allclose(rotate.get_output_port_w_out().Eval(context),
                                           np.concatenate([tau_W, f_W]), rtol=1e-14, atol=1e-15,
                                           err_msg=f"t = {t}, rpy = {rpy}")
    world = [s for s in steps if s.frame == "W"]
    force_W = generalized_force_of_steps(world, attitude_held=False)
    assert force_W.local is None and force_W.frames == ()
    np.testing.assert_array_equal(force_W.world.value(0.0).ravel(), [0.0, 0.0, 0.0, 1.0, -2.0, 0.5])
    np.testing.assert_array_equal(force_W.world.value(2.0).ravel(), np.zeros(6))
    assert generalized_force_of_steps(steps, attitude_held=False) is None
    for frame in ("W", "H", "B"):
        off = WrenchStep(0.0, 1.0, force_N=[1.0, 0.0, 0.0], frame=frame, point_B_m=[0.0, 0.0, 0.1])
        assert generalized_force_of_steps(world + [off], attitude_held=True) is None
    assert generalized_force_of_steps([], attitude_held=True) is None
    with pytest.raises(ValueError, match="FrameRotations.frames"):
        FrameRotations(("W",))


def test_generalized_force_of_steps_at_extreme_switch_times():
    """A window of 1e-12 s, switch times of +-1e300 s: the hold switches where the schedule does; at 1.7e308 s
    (no finite break beyond it) the steps stay with the schedule (None)."""
    from drake_hri.disturbances import WrenchStep, generalized_force_of_steps
    cases = [([WrenchStep(1.0, 1.0 + 1e-12, [1.0, 0.0, 0.0])], {1.0 - 1e-13: 0.0, 1.0: 1.0, 1.0 + 1e-12: 0.0}),
             ([WrenchStep(1e300, math.inf, [1.0, 0.0, 0.0])], {0.0: 0.0, 1e300: 1.0, 1e308: 1.0}),
             ([WrenchStep(-1e300, 2.0, [1.0, 0.0, 0.0])], {-1e301: 0.0, 0.0: 1.0, 2.0: 0.0})]
    for steps, expected in cases:
        force = generalized_force_of_steps(steps, attitude_held=False)
        assert force.local is None
        for t, f_x in expected.items():
            assert force.world.value(t)[3, 0] == f_x, (steps, t)
    assert generalized_force_of_steps([WrenchStep(1.7e308, math.inf, [1.0, 0.0, 0.0])], attitude_held=False) is None
