"""Tests of the exact feedback-linearisation controller (5.17)-(5.23)."""

import math

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_hri import design
from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.feedback_linearization import (E_R, E_W, FeedbackLinearizationController,
                                                      FeedbackLinearizationGains)
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.so3 import attitude_error, angular_velocity_error
from drake_hri.trajectories import HoverReference, ReferenceSource, WaypointReference

PARAMS = design.with_pattern(
    MultirotorParams.hexarotor(name="hex", mass_kg=2.925, inertia_diag=(0.099, 0.098, 0.191),
                               arm_length_m=0.4, k_f=1.27e-3, k_m=2.45e-5, alpha_rad=0.0, beta_rad=0.0),
    0.45, 0.3, design.SignPattern.configuration_b())


def fixed_controller(x, pos, att, period_s=0.0):
    c = FeedbackLinearizationController(PARAMS, period_s=period_s)
    ctx = c.CreateDefaultContext()
    c.x_input.FixValue(ctx, x)
    c.position_reference_input.FixValue(ctx, pos)
    c.attitude_reference_input.FixValue(ctx, att)
    return c, ctx


def test_ports_and_feedthrough():
    c = FeedbackLinearizationController(PARAMS, period_s=1e-3)
    assert [c.get_input_port(i).get_name() for i in range(3)] == ["x", "position_reference",
                                                                  "attitude_reference"]
    assert c.wrench_cmd_output.size() == 6 and c.tracking_error_output.size() == 12
    assert not c.HasAnyDirectFeedthrough()  # discrete: outputs copy state
    continuous = FeedbackLinearizationController(PARAMS, period_s=0.0)
    assert continuous.HasDirectFeedthrough(0, 0)
    assert continuous.num_continuous_states() == 6


def test_law_cancels_dynamics_exactly():
    # With the wrench of (5.18), Newton-Euler (5.12), (5.3) must give [pddot; wdot] = v exactly.
    rng = np.random.default_rng(7)
    x = np.concatenate([rng.normal(size=3), [0.2, -0.1, 0.4], rng.normal(size=3), rng.normal(size=3)])
    pos = rng.normal(size=15)
    att = np.concatenate([[0.1, 0.15, -0.3], rng.normal(size=12)])
    integral = rng.normal(size=6)
    c, ctx = fixed_controller(x, pos, att)
    wrench, err = c.control_law(x, pos, att, integral)
    R = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()
    R_d = RollPitchYaw(att[:3]).ToRotationMatrix().matrix()
    I = PARAMS.inertia_matrix
    w = x[W_B]
    pddot = R @ wrench[:3] / PARAMS.mass_kg - [0, 0, PARAMS.gravity_mps2]
    wdot = np.linalg.solve(I, wrench[3:] - np.cross(w, I @ w))
    g = FeedbackLinearizationGains()
    e_p, e_v = x[P_W] - pos[:3], x[V_W] - pos[3:6]
    np.testing.assert_allclose(pddot, pos[6:9] - 10 * e_v - 29 * e_p - 30 * integral[:3], atol=1e-12)
    # Attitude errors are so3's (5.21), (5.22); the feedforward is d/dt(R^T R_d w_d).
    np.testing.assert_allclose(err[E_R], attitude_error(R, R_d), atol=1e-15)
    np.testing.assert_allclose(err[E_W], angular_velocity_error(R, R_d, w, att[9:12]), atol=1e-15)
    w_d_B = R.T @ R_d @ att[9:12]
    ff = R.T @ R_d @ att[12:15] - np.cross(w, w_d_B)
    np.testing.assert_allclose(wdot, ff - 10 * err[E_W] - 29 * err[E_R] - 30 * integral[3:], atol=1e-10)
    assert g.k_p2 == [29.0, 29.0, 29.0]
    # The output port is the same law (continuous controller, integrals = context state = 0).
    np.testing.assert_allclose(c.wrench_cmd_output.Eval(ctx), c.control_law(x, pos, att, np.zeros(6))[0])


def test_attitude_feedforward_is_derivative_of_desired_body_rate():
    # d/dt (R^T R_d w_d) along R(t), R_d(t): finite differences of exact rotations.
    w, w_d, wdot_d = np.array([0.3, -0.2, 0.5]), np.array([-0.1, 0.4, 0.2]), np.array([0.2, 0.1, -0.3])
    R0 = RollPitchYaw(0.2, -0.1, 0.3).ToRotationMatrix().matrix()
    Rd0 = RollPitchYaw(-0.1, 0.25, 0.1).ToRotationMatrix().matrix()

    def expm_hat(v):  # exp([v]^) with Drake's AngleAxis
        return RotationMatrix(AngleAxis(np.linalg.norm(v), v / np.linalg.norm(v))).matrix()

    def f(h):  # body rates w and w_d + wdot_d h + O(h^2)
        R = R0 @ expm_hat(w * h)
        Rd = Rd0 @ expm_hat(w_d * h + 0.5 * wdot_d * h * h)
        return R.T @ Rd @ (w_d + wdot_d * h)
    h = 1e-5
    fd = (f(h) - f(-h)) / (2 * h)
    analytic = R0.T @ Rd0 @ wdot_d - np.cross(w, R0.T @ Rd0 @ w_d)
    np.testing.assert_allclose(fd, analytic, atol=1e-8)


def test_bad_inputs():
    with pytest.raises(ValueError, match="Hurwitz"):
        FeedbackLinearizationGains(k_p1=[1.0, 1.0, 1.0], k_p2=[2.0, 2.0, 2.0], k_p3=[3.0, 3.0, 3.0])
    with pytest.raises(ValueError, match="k_r2"):
        FeedbackLinearizationGains(k_r2=[1.0, float("nan"), 1.0])
    with pytest.raises(ValueError, match="period_s"):
        FeedbackLinearizationController(PARAMS, period_s=-1.0)
    untilted = PARAMS.with_tilts(0.0, 0.0)
    with pytest.raises(ValueError, match="rank 4"):
        FeedbackLinearizationController(untilted)


def closed_loop(reference, *, period_s, duration, force_step=None, params=PARAMS):
    from drake_hri.disturbances import ExternalWrenchSchedule
    builder = DiagramBuilder()
    vehicle = AddMultirotor(builder, params, name="hex")
    src = builder.AddSystem(ReferenceSource(reference))
    ctrl = builder.AddSystem(FeedbackLinearizationController(params, period_s=period_s))
    alloc = builder.AddSystem(RotorAllocation(params))
    steps = [] if force_step is None else [force_step]
    sched = builder.AddSystem(ExternalWrenchSchedule(vehicle.body.index(), steps))
    builder.Connect(vehicle.state_output, ctrl.x_input)
    builder.Connect(vehicle.state_output, sched.x_input)
    builder.Connect(sched.spatial_forces_output, vehicle.external_force_inputs[0])
    builder.Connect(src.GetOutputPort("position_reference"), ctrl.position_reference_input)
    builder.Connect(src.GetOutputPort("attitude_reference"), ctrl.attitude_reference_input)
    builder.Connect(ctrl.wrench_cmd_output, alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, vehicle.rotor_command_input)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    x0 = np.zeros(STATE_SIZE)
    x0[P_W] = reference.position(0)[0]
    x0[RPY] = reference.attitude(0)[0]
    vehicle.set_thesis_state(ctx, x0)
    sim.get_mutable_integrator().set_maximum_step_size(1e-3)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.Initialize()
    times = np.linspace(0, duration, 41)
    xs = []
    for t in times:
        sim.AdvanceTo(t)
        xs.append(vehicle.state_output.Eval(vehicle.adapter.GetMyContextFromRoot(ctx)).copy())
    return times, np.array(xs)


def test_force_step_response_matches_third_order_closed_loop():
    # Hand derivation: with exact linearisation, e'' + 10 e' + 29 e + 30 int e = F/m for a step force F at
    # t = 0, so E(s) = (F/m) / (s^3 + 10 s^2 + 29 s + 30): e(t) = F/m sum_k exp(p_k t) / q'(p_k) over the
    # roots p_k of q(s) = s^3 + 10 s^2 + 29 s + 30 (residues of a simple-pole rational function).
    F = np.array([4.0, 2.0, 1.0])
    from drake_hri.disturbances import WrenchStep
    times, xs = closed_loop(HoverReference(p=np.zeros(3)), period_s=0.0, duration=1.0,
                            force_step=WrenchStep(t_start_s=0.0, force_N=list(F), frame="W"))
    q = np.array([1.0, 10.0, 29.0, 30.0])
    poles = np.roots(q)
    dq = np.polyval(np.polyder(q), poles)
    shape = np.real(np.exp(np.outer(times, poles)) @ (1.0 / dq))
    expected = np.outer(shape, F / PARAMS.mass_kg)
    assert np.all(np.real(poles) < 0)
    np.testing.assert_allclose(xs[:, P_W], expected, atol=1e-6 * np.abs(expected).max() + 1e-9)


def test_discrete_controller_tracks_reorientation_in_place():
    ref = WaypointReference.thesis_sec_5_5_1()
    times, xs = closed_loop(ref, period_s=1e-3, duration=2.0, params=PARAMS)
    assert np.abs(xs[:, P_W]).max() < 1e-4
    att_err = [np.linalg.norm(attitude_error(RollPitchYaw(x[RPY]).ToRotationMatrix(), ref.rotation(t)))
               for t, x in zip(times, xs)]
    assert max(att_err) < 1e-4
    assert abs(xs[-1, RPY]).max() > math.radians(0.5)  # it did reorient
