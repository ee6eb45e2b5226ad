"""Fully actuated ASTC of chapter 6 (6.17)-(6.35): regular form vs Drake and finite differences, the
super-twisting step against its defining equations, the feedforward's sigma' = 0, validation."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from drake_hri.control.astc import (FullyActuatedAstcController, FullyActuatedAstcParams,
                                    FullyActuatedRegularForm, SuperTwistingParams)
from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.so3 import hat
from drake_hri.trajectories import WaypointReference

PARAMS = MultirotorParams.thesis_table_6_1()


def _state(rpy=(0.3, -0.4, 1.1), w=(0.5, -0.7, 0.9)):
    x = np.zeros(STATE_SIZE)
    x[P_W] = [1.0, -2.0, 3.0]
    x[RPY] = rpy
    x[V_W] = [0.4, 0.2, -0.3]
    x[W_B] = w
    return x


def test_regular_form_matches_drake_plant():
    """[p''; w'] = a + b Lambda against the MultibodyPlant driven by u = Jbar^-1 Lambda."""
    builder = DiagramBuilder()
    params = PARAMS.with_rotor_bounds(u_min=-1e9, u_max=1e9)
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=0, name="hexa")
    builder.ExportInput(vehicle.rotor_command_input, "u")
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    x = _state()
    vehicle.set_thesis_state(ctx, x)
    wrench = np.array([1.5, -2.0, 11.0, 0.05, -0.03, 0.02])
    u = np.linalg.solve(allocation_matrix(params), wrench)
    diagram.get_input_port(0).FixValue(ctx, u)
    plant_ctx = vehicle.plant.GetMyContextFromRoot(ctx)
    vdot = vehicle.plant.get_generalized_acceleration_output_port().Eval(plant_ctx)
    R = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()
    form = FullyActuatedRegularForm.from_params(params)
    a, b, _ = form.body_rate_form(x[RPY], x[W_B])
    model = a + b @ wrench
    np.testing.assert_allclose(model[:3], vdot[3:], atol=1e-9)       # a_WB_W
    np.testing.assert_allclose(model[3:], R.T @ vdot[:3], atol=1e-9)  # w_B' = R^T alpha_WB_W


def test_euler_regular_form_matches_finite_differences():
    """Theta'' of (6.24) = d/dt (T(Theta) w) along the model's motion (central differences)."""
    form = FullyActuatedRegularForm.from_params(PARAMS)
    x = _state()
    wrench = np.array([0.5, 1.0, 9.0, 0.02, -0.04, 0.01])
    a, b = form.evaluate(x[RPY], x[W_B])
    a_w, b_w, _ = form.body_rate_form(x[RPY], x[W_B])
    w_dot = (a_w + b_w @ wrench)[3:]

    def T(rpy):
        phi, th = rpy[0], rpy[1]
        # Euler kinematics written out (the printed f(5,1) of (6.19) has r cos(phi), a misprint: docs/deviations.md).
        return np.array([[1, math.sin(phi) * math.tan(th), math.cos(phi) * math.tan(th)],
                         [0, math.cos(phi), -math.sin(phi)],
                         [0, math.sin(phi) / math.cos(th), math.cos(phi) / math.cos(th)]])

    h = 1e-6
    rpy_dot = T(x[RPY]) @ x[W_B]
    rate = lambda s: T(x[RPY] + s * rpy_dot) @ (x[W_B] + s * w_dot)  # noqa: E731
    np.testing.assert_allclose((a + b @ wrench)[3:], (rate(h) - rate(-h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose((a + b @ wrench)[:3], (a_w + b_w @ wrench)[:3])
    assert np.linalg.matrix_rank(b) == 6


def test_regular_form_refuses_singular_pitch():
    form = FullyActuatedRegularForm.from_params(PARAMS)
    with pytest.raises(ValueError, match="pitch"):
        form.evaluate([0.0, math.pi / 2, 0.0], np.zeros(3))
    with pytest.raises(ValueError, match="mass_kg"):
        FullyActuatedRegularForm(0.0, np.eye(3), 9.81)


@pytest.mark.parametrize("kwargs, field", [
    ({"lambda_position": (15.0, -1.0, 15.0)}, "lambda_position"),
    ({"lambda_orientation": (8.0, 8.0)}, "lambda_orientation"),
    ({"lambda_orientation": (8.0, math.inf, 8.0)}, "lambda_orientation"),
    ({"super_twisting": SuperTwistingParams()}, "6"),
    ({"super_twisting": {"alpha_min": 1}}, "super_twisting"),
])
def test_bad_parameters_are_refused(kwargs, field):
    with pytest.raises(ValueError, match=field):
        FullyActuatedAstcParams(**kwargs)


def test_defaults_follow_table_6_1():
    p = FullyActuatedAstcParams()
    assert p.lambda_position == (15.0,) * 3 and p.lambda_orientation == (8.0,) * 3
    st = p.super_twisting
    assert st.sampling_time_s == 1e-3 and st.gamma == (0.8,) * 6 and st.eta == (0.1,) * 6
    assert st.epsilon == (1.0,) * 6 and st.alpha_min == 0.1


def _controller_context(params=None, t=3.0):
    ctrl = FullyActuatedAstcController(PARAMS, params)
    ref = WaypointReference([[0, 0, 1], [4, 3, 1]], rpys=[[0, 0, 0], [0.1, 0.2, 0.3]], v_max=2.0,
                            a_max=1.0, rpy_rate_max=0.3, rpy_accel_max=0.3, start_time=2.0)
    ctx = ctrl.CreateDefaultContext()
    ctx.SetTime(t)
    return ctrl, ctx, ref


def test_ports_sizes_and_no_feedthrough():
    ctrl, ctx, _ = _controller_context()
    assert [ctrl.get_input_port(i).get_name() for i in range(3)] == [
        "x_measured", "position_reference", "attitude_reference"]
    for name in ("wrench_cmd", "sigma", "alpha", "u_ff", "u_sm"):
        assert ctrl.GetOutputPort(name).size() == 6
    for i in range(3):
        for j in range(5):
            assert not ctrl.HasDirectFeedthrough(i, j)
    np.testing.assert_allclose(ctrl.wrench_cmd_output.Eval(ctx), [0, 0, PARAMS.weight_N, 0, 0, 0])


def _near_the_reference(params=None):
    """The controller at t = 3 s with its inputs fixed: a state near the waypoint reference, slightly off."""
    ctrl, ctx, ref = _controller_context(params)
    t = ctx.get_time()
    x = _state(rpy=(0.05, 0.12, 0.2), w=(0.02, -0.03, 0.01))
    x[P_W] = ref.position(t)[0] + [0.01, -0.02, 0.005]
    ctrl.x_measured_input.FixValue(ctx, x)
    ctrl.position_reference_input.FixValue(ctx, ref.position(t).reshape(-1))
    ctrl.attitude_reference_input.FixValue(ctx, ref.attitude(t).reshape(-1))
    return ctrl, ctx, ref, x


def test_one_update_follows_the_super_twisting_equations():
    """u_sm = b^-1 w, w = -alpha |sigma|^(1/2) sign(sigma) + v, v' = -2 eps alpha sign(sigma) (|w| <= u_m),
    alpha' = omega sqrt(gamma / 2) sign(|sigma| - 4 alpha T_e): (6.32)-(6.34), written out here."""
    ctrl, ctx, ref, x = _near_the_reference()
    t = ctx.get_time()
    sigma, nu, a, b = ctrl.sliding_variables(x, ref.position(t).reshape(-1), ref.attitude(t).reshape(-1))
    # sigma (6.30) from its definition.
    R = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()
    R_a = RollPitchYaw(ref.attitude(t)[0]).ToRotationMatrix().matrix()
    e_R = 0.5 * np.array([(R_a.T @ R - R.T @ R_a)[2, 1], (R_a.T @ R - R.T @ R_a)[0, 2],
                          (R_a.T @ R - R.T @ R_a)[1, 0]])
    e_w = x[W_B] - R.T @ R_a @ ref.attitude(t)[3]
    np.testing.assert_allclose(sigma[:3], (x[V_W] - ref.position(t)[1]) + 15.0 * (x[P_W] - ref.position(t)[0]))
    np.testing.assert_allclose(sigma[3:], e_w + 8.0 * e_R)

    state = ctx.get_discrete_state().Clone()
    ctrl._update(ctx, state)
    s = state.get_vector(0).value()
    st = ctrl.params.super_twisting
    alpha0, T_e = np.asarray(st.alpha_initial), st.sampling_time_s
    w = -alpha0 * np.sqrt(np.abs(sigma)) * np.sign(sigma)
    assert np.all(np.abs(w) <= np.asarray(st.u_m))
    u_sm = np.linalg.solve(b, w)
    u_ff = np.linalg.solve(b, nu - a)
    np.testing.assert_allclose(s[30:36], u_sm, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s[24:30], u_ff, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s[0:6], u_ff + u_sm, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s[6:12], -T_e * 2.0 * np.asarray(st.epsilon) * alpha0 * np.sign(sigma))
    rate = np.asarray(st.omega_alpha) * np.sqrt(np.asarray(st.gamma) / 2.0)
    np.testing.assert_allclose(s[12:18], alpha0 + T_e * rate * np.sign(np.abs(sigma) - 4.0 * alpha0 * T_e))


@pytest.mark.parametrize("flags", [np.zeros(6), np.array([0, 0, 0, 0, 1.0, 0])])
def test_freeze_on_saturation_holds_alpha_and_nothing_else(flags):
    """The same update with ``freeze_on_saturation``: with no rotor clipped it is the update above; with one
    clipped, alpha stays at alpha(0) and every other state entry (u_ff, u_sm, v, the command) is unchanged."""
    st = dataclasses.replace(FullyActuatedAstcParams().super_twisting, freeze_on_saturation=True)
    results = []
    for params in (None, FullyActuatedAstcParams(super_twisting=st)):
        ctrl, ctx, _, _ = _near_the_reference(params)
        if params is not None:
            assert ctrl.saturation_input.size() == PARAMS.num_rotors == 6
            ctrl.saturation_input.FixValue(ctx, flags)
        state = ctx.get_discrete_state().Clone()
        ctrl._update(ctx, state)
        results.append(state.get_vector(0).value().copy())
    free, freezing = results
    alpha = slice(12, 18)
    np.testing.assert_array_equal(np.delete(freezing, np.r_[alpha]), np.delete(free, np.r_[alpha]))
    np.testing.assert_array_equal(freezing[alpha], st.alpha_initial if flags.any() else free[alpha])


def test_feedforward_makes_sigma_stationary_on_the_nominal_model():
    """With Lambda = u_ff, the model (6.24) and the reference moving together give sigma' = 0 (6.31), (6.35):
    central differences of sigma along the motion."""
    ctrl, ctx, ref = _controller_context(t=4.0)
    t, h = 4.0, 1e-5
    x = _state(rpy=(0.08, 0.1, 0.25), w=(0.1, -0.05, 0.2))
    x[P_W] = ref.position(t)[0] + [0.03, -0.02, 0.01]
    x[V_W] = ref.position(t)[1] + [0.1, 0.0, -0.05]
    sigma, nu, a, b = ctrl.sliding_variables(x, ref.position(t).reshape(-1), ref.attitude(t).reshape(-1))
    u_ff = np.linalg.solve(b, nu - a)
    acc = a + b @ u_ff
    R = RollPitchYaw(x[RPY]).ToRotationMatrix().matrix()

    def propagated(s):
        y = x.copy()
        y[P_W] = x[P_W] + s * x[V_W] + 0.5 * s * s * acc[:3]
        y[V_W] = x[V_W] + s * acc[:3]
        w_mid = x[W_B] + 0.5 * s * acc[3:]
        # R(s) = R exp(hat(w s + w' s^2 / 2)) to second order.
        phi = w_mid * s
        angle = np.linalg.norm(phi)
        K = hat(phi / angle) if angle > 0 else np.zeros((3, 3))
        Rs = R @ (np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K)
        y[RPY] = _rpy(Rs)
        y[W_B] = x[W_B] + s * acc[3:]
        return ctrl.sliding_variables(y, ref.position(t + s).reshape(-1), ref.attitude(t + s).reshape(-1))[0]

    sigma_dot = (propagated(h) - propagated(-h)) / (2 * h)
    assert np.max(np.abs(sigma)) > 0.05  # a real error, not a trivial zero
    np.testing.assert_allclose(sigma_dot, 0.0, atol=1e-5)


def _rpy(R):
    from pydrake.math import RotationMatrix
    return RollPitchYaw(RotationMatrix(R)).vector()


def test_negative_control_wrong_feedforward_is_detected():
    """The sigma' = 0 check can fail: with u_ff scaled by 1.01 sigma' is far from 0."""
    ctrl, ctx, ref = _controller_context(t=4.0)
    x = _state(rpy=(0.08, 0.1, 0.25), w=(0.1, -0.05, 0.2))
    sigma, nu, a, b = ctrl.sliding_variables(x, ref.position(4.0).reshape(-1), ref.attitude(4.0).reshape(-1))
    wrong = a + b @ (1.01 * np.linalg.solve(b, nu - a))
    assert np.max(np.abs(wrong - nu)) > 1e-3


def test_bad_model_and_state_are_refused():
    with pytest.raises(ValueError, match="FullyActuatedAstcParams"):
        FullyActuatedAstcController(PARAMS, object())  # not a params object
    ctrl, ctx, ref = _controller_context()
    x = _state()
    x[0] = math.nan
    with pytest.raises(ValueError, match="x_measured"):
        ctrl.sliding_variables(x, ref.position(3.0).reshape(-1), ref.attitude(3.0).reshape(-1))


@pytest.mark.parametrize("vehicle", [MultirotorParams.thesis_table_4_1(),
                                     MultirotorParams.thesis_table_6_1().with_tilts([0.0] * 6, [0.0] * 6)])
def test_vehicle_that_is_not_fully_actuated_is_refused(vehicle):
    """Parallel rotors give Jbar rank 4 (thrust along z_B and three torques): the six-channel controller
    cannot command a lateral force, and says what it needs."""
    rank = np.linalg.matrix_rank(allocation_matrix(vehicle))
    assert rank == 4
    with pytest.raises(ValueError, match=rf"rank {rank}.*needs rank 6"):
        FullyActuatedAstcController(vehicle)


def test_astc_module_still_exports_the_split_names():
    """The controllers moved into control.super_twisting and control.astc_fully_actuated; control.astc
    re-exports them (scenario modules import them from there)."""
    from drake_hri.control import astc, astc_fully_actuated, super_twisting
    for module, names in ((super_twisting, ("SuperTwistingParams", "SuperTwistingLaw")),
                          (astc_fully_actuated, ("FullyActuatedRegularForm", "FullyActuatedAstcParams",
                                                 "FullyActuatedAstcController"))):
        for name in names:
            assert getattr(astc, name) is getattr(module, name)
