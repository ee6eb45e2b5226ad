"""Tests for drake_hri.control.astc: the regular form against finite differences of the extended model
(4.13) and against Drake's plant, the super-twisting law against its defining equations and the STC's
known properties and the controller system's ports."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.astc import (AdaptiveSuperTwistingController, AstcParams,
                                    QuadrotorRegularForm, SuperTwistingLaw, SuperTwistingParams, wrap_angle)
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE
from drake_hri.so3 import euler_rate_matrix
from drake_hri.trajectories import HoverReference, ReferenceSource

E3 = np.array([0.0, 0.0, 1.0])
PARAMS = MultirotorParams.thesis_table_4_1()
M = PARAMS.mass_kg
I_B = PARAMS.inertia_matrix
G = PARAMS.gravity_mps2


# --------------------------------------------------------------------------------------------------
# Oracle: the dynamically extended model (4.12)-(4.15) written from (4.1)-(4.3) in z-up W, independently
# of the code under test. State xbar = [p (3), rpy (3), pdot (3), rho, zeta, w_B (3)], input [zeta_dot, tau].
# --------------------------------------------------------------------------------------------------
def _rotation(rpy):
    from pydrake.math import RollPitchYaw
    return RollPitchYaw(rpy).ToRotationMatrix().matrix()


def _acceleration(xbar, mass=M):
    return -G * E3 + xbar[9] * _rotation(xbar[3:6]) @ E3 / mass


def _extended_dynamics(xbar, ubar, mass=M, inertia=I_B):
    w = xbar[11:14]
    d = np.empty(14)
    d[0:3] = xbar[6:9]
    d[3:6] = euler_rate_matrix(xbar[3:6]) @ w                           # (4.3)
    d[6:9] = _acceleration(xbar, mass)                                  # (4.1)
    d[9] = xbar[10]                                                     # (4.12b)
    d[10] = ubar[0]                                                     # (4.12c)
    d[11:14] = np.linalg.solve(inertia, ubar[1:] - np.cross(w, inertia @ w))   # (4.2)
    return d


def _flow(xbar, ubar, t, steps=8, **kw):
    """RK4 flow of the extended model for time t (negative allowed) under constant ubar."""
    h = t / steps
    x = np.array(xbar, dtype=float)
    for _ in range(steps):
        k1 = _extended_dynamics(x, ubar, **kw)
        k2 = _extended_dynamics(x + h / 2 * k1, ubar, **kw)
        k3 = _extended_dynamics(x + h / 2 * k2, ubar, **kw)
        k4 = _extended_dynamics(x + h * k3, ubar, **kw)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _random_state(rng, max_tilt=0.5):
    xbar = np.zeros(14)
    xbar[0:3] = rng.normal(size=3)
    xbar[3:5] = rng.uniform(-max_tilt, max_tilt, size=2)
    xbar[5] = rng.uniform(-np.pi, np.pi)
    xbar[6:9] = rng.normal(size=3)
    xbar[9] = rng.uniform(15.0, 40.0)
    xbar[10] = rng.normal(scale=5.0)
    xbar[11:14] = rng.normal(scale=1.0, size=3)
    return xbar


# Time step of the finite differences below. Second central differences of p'' and psi over +-h: truncation
# h^2/12 |d^6 p / dt^6| (|.| < 1e3 here) ~ 1e-4; RK4 over h in 8 steps is exact to ~1e-14.
H = 1e-3
SNAP_TOL = 2e-3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jerk_and_decoupled_model_match_finite_differences_of_the_extended_model(seed):
    rng = np.random.default_rng(seed)
    xbar = _random_state(rng)
    ubar = np.concatenate([[rng.normal(scale=20.0)], rng.normal(scale=0.3, size=3)])
    rf = QuadrotorRegularForm.from_params(PARAMS)
    a, b, jerk, psi_dot = rf.evaluate(xbar[3:6], xbar[11:14], xbar[9], xbar[10])

    x_plus, x_minus = _flow(xbar, ubar, H), _flow(xbar, ubar, -H)
    acc = [_acceleration(x) for x in (x_minus, xbar, x_plus)]
    np.testing.assert_allclose(jerk, (acc[2] - acc[0]) / (2 * H), atol=2e-4)               # (4.20)
    snap_fd = (acc[2] - 2 * acc[1] + acc[0]) / H ** 2
    np.testing.assert_allclose((a + b @ ubar)[:3], snap_fd, atol=SNAP_TOL)                 # (4.19)
    psi = [x[5] for x in (x_minus, xbar, x_plus)]
    # Central first difference: truncation h^2 / 6 |psi'''| with |psi'''| < 100 here.
    np.testing.assert_allclose(psi_dot, (psi[2] - psi[0]) / (2 * H), atol=2e-5)
    np.testing.assert_allclose(a[3] + b[3] @ ubar, (psi[2] - 2 * psi[1] + psi[0]) / H ** 2, atol=SNAP_TOL)


def test_decoupling_matrix_is_the_input_jacobian_and_has_the_hand_derived_determinant():
    rng = np.random.default_rng(7)
    xbar = _random_state(rng)
    rf = QuadrotorRegularForm.from_params(PARAMS)
    _, b, _, _ = rf.evaluate(xbar[3:6], xbar[11:14], xbar[9], xbar[10])
    # b = d(snap, psi'')/d(ubar): difference of the flows under two inputs cancels the drift a(z).
    for k in range(4):
        du = np.zeros(4)
        du[k] = 1.0
        col = []
        for x_p, x_m in ((_flow(xbar, du, H), _flow(xbar, du, -H)),):
            zero_p, zero_m = _flow(xbar, np.zeros(4), H), _flow(xbar, np.zeros(4), -H)
            snap_u = (_acceleration(x_p) + _acceleration(x_m) - _acceleration(zero_p) - _acceleration(zero_m)) / H ** 2
            psi_u = (x_p[5] + x_m[5] - zero_p[5] - zero_m[5]) / H ** 2
            col = np.concatenate([snap_u, [psi_u]])
        np.testing.assert_allclose(b[:, k], col, atol=SNAP_TOL * max(1.0, np.abs(b[:, k]).max()))
    # Expanding det b along the zeta_dot column: rho^2 cos(phi) / (m^3 Ixx Iyy Izz cos(theta)).
    phi, theta, rho = xbar[3], xbar[4], xbar[9]
    expected = rho ** 2 * math.cos(phi) / (M ** 3 * np.prod(np.diag(I_B)) * math.cos(theta))
    assert np.linalg.det(b) == pytest.approx(expected, rel=1e-9)


def test_jerk_from_measured_acceleration_removes_the_model_mass_error():
    rng = np.random.default_rng(3)
    xbar = _random_state(rng)
    model = QuadrotorRegularForm(1.1 * M, 1.1 * I_B, G)     # the controller's 10 % heavier model
    x_p, x_m = _flow(xbar, np.zeros(4), H), _flow(xbar, np.zeros(4), -H)
    true_jerk = (_acceleration(x_p) - _acceleration(x_m)) / (2 * H)
    rpy, w, rho, zeta = xbar[3:6], xbar[11:14], xbar[9], xbar[10]
    _, _, jerk_model, _ = model.evaluate(rpy, w, rho, zeta)
    _, _, jerk_measured, _ = model.evaluate(rpy, w, rho, zeta, pddot_W=_acceleration(xbar))
    np.testing.assert_allclose(jerk_model, true_jerk / 1.1, atol=1e-4)    # (4.20) scales with 1 / m
    np.testing.assert_allclose(jerk_measured, true_jerk, atol=1e-4)


def test_extended_model_acceleration_matches_drakes_plant():
    """The oracle's (4.1)-(4.2) in z-up W against MultibodyPlant + Propellers + RotorAllocation."""
    rng = np.random.default_rng(11)
    xbar = _random_state(rng, max_tilt=0.4)
    builder = DiagramBuilder()
    quad = AddMultirotor(builder, PARAMS, num_external_force_inputs=0)
    alloc = builder.AddSystem(RotorAllocation(PARAMS.with_rotor_bounds(-1e9, 1e9)))
    wrench = np.concatenate([[xbar[9]], rng.normal(scale=0.2, size=3)])
    src = builder.AddSystem(ConstantVectorSource(wrench))
    builder.Connect(src.get_output_port(), alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, quad.rotor_command_input)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    x = np.concatenate([xbar[0:9], xbar[11:14]])
    quad.set_thesis_state(context, x)
    vdot = quad.plant.get_generalized_acceleration_output_port().Eval(
        quad.plant.GetMyContextFromRoot(context))
    expected = _extended_dynamics(xbar, np.concatenate([[0.0], wrench[1:]]))
    R = _rotation(xbar[3:6])
    np.testing.assert_allclose(vdot[3:6], expected[6:9], atol=1e-9)
    np.testing.assert_allclose(R.T @ vdot[0:3], expected[11:14], atol=1e-9)


@pytest.mark.parametrize("rpy, rho, what", [((0.1, 0.2, 0.0), 0.0, "thrust"),
                                            ((0.1, 0.2, 0.0), -1.0, "thrust"),
                                            ((math.pi / 2, 0.0, 0.0), 20.0, "roll"),
                                            ((0.0, -math.pi / 2, 0.3), 20.0, "roll")])
def test_singular_decoupling_matrix_is_refused(rpy, rho, what):
    rf = QuadrotorRegularForm.from_params(PARAMS)
    with pytest.raises(ValueError, match=what):
        rf.evaluate(np.array(rpy), np.zeros(3), rho, 0.0)


def test_regular_form_rejects_bad_model():
    with pytest.raises(ValueError, match="mass_kg"):
        QuadrotorRegularForm(0.0, I_B, G)
    with pytest.raises(ValueError, match="inertia_matrix"):
        QuadrotorRegularForm(M, -I_B, G)


# --------------------------------------------------------------------------------------------------
# Super-twisting law
# --------------------------------------------------------------------------------------------------
def test_law_step_follows_4_26_to_4_28_by_hand():
    p = SuperTwistingParams(sampling_time_s=1e-3, omega_alpha=(200.0, 200.0, 20.0), gamma=(0.8, 0.8, 0.8),
                            eta=(0.1, 0.1, 0.1), epsilon=(1.0, 0.5, 1.0), alpha_min=0.1,
                            alpha_initial=(1.0, 1.0, 1.0), u_m=(100.0, 100.0, 0.5))
    law = SuperTwistingLaw(p)
    sigma = np.array([0.04, 0.001, -1.0])
    v = np.array([0.1, -0.2, 0.3])
    alpha = np.array([2.0, 0.1, 1.0])
    w, v1, a1 = law.step(sigma, v, alpha)
    # Channel 0: w = -2 sqrt(0.04) + 0.1 = -0.3 within u_m: v' = -2 eps alpha sign = -4;
    # |sigma| = 0.04 > mu = 4 * 2 * 1e-3 = 0.008: alpha' = 200 sqrt(0.4).
    # Channel 1: alpha = alpha_m (not above it): alpha' = eta = 0.1.
    # Channel 2: w = -1 * 1 * (-1) + 0.3 = 1.3 > u_m = 0.5: v' = -w.
    np.testing.assert_allclose(w, [-0.3, -0.1 * math.sqrt(0.001) - 0.2, 1.3])
    np.testing.assert_allclose(v1, [0.1 - 4e-3, -0.2 - 1e-3 * 2 * 0.5 * 0.1, 0.3 - 1.3e-3])
    np.testing.assert_allclose(a1, [2.0 + 1e-3 * 200 * math.sqrt(0.4), 0.1 + 1e-4,
                                    1.0 + 1e-3 * 20 * math.sqrt(0.4)])
    np.testing.assert_allclose(law.boundary_layer(alpha), 4e-3 * alpha)


def test_gain_falls_inside_the_boundary_layer_and_never_below_alpha_min():
    law = SuperTwistingLaw(SuperTwistingParams(alpha_initial=(0.15, 1.0, 1.0, 1.0)))
    alpha = law.initial_alpha()
    _, _, alpha1 = law.step(np.zeros(4), np.zeros(4), alpha)
    # |sigma| = 0 < mu: alpha' = -omega sqrt(gamma/2); channel 0 would step to 0.15 - 0.126 < alpha_m.
    np.testing.assert_allclose(alpha1[1:], 1.0 - 1e-3 * np.array([200, 200, 20]) * math.sqrt(0.4))
    assert alpha1[0] == pytest.approx(0.1)


def test_standard_stc_keeps_its_gains():
    law = SuperTwistingLaw(SuperTwistingParams.standard_stc())
    _, _, alpha = law.step(np.full(4, 5.0), np.zeros(4), law.initial_alpha())
    np.testing.assert_array_equal(alpha, [20.0, 20.0, 20.0, 2.0])


def test_noise_alone_sets_the_adaptive_gain_at_the_median_of_sigma_over_4_T_e():
    """(4.27)-(4.28) with sigma white Gaussian noise of std s: alpha rises while |sigma| > mu = 4 alpha T_e
    and falls otherwise, so it settles where P(|sigma| > 4 alpha T_e) = 1/2, the median of |sigma|:
    alpha* = 0.6745 s / (4 T_e), proportional to the noise (the mechanism behind the ch4 noise trade-off,
    docs/deviations.md chapter 4)."""
    s = np.array([0.02, 0.1, 0.3])
    params = SuperTwistingParams(omega_alpha=(200.0,) * 3, gamma=(0.8,) * 3, eta=(0.1,) * 3,
                                 epsilon=(1.0,) * 3, alpha_initial=(1.0,) * 3, u_m=(1e9,) * 3)
    law = SuperTwistingLaw(params)
    rng = np.random.default_rng(0)
    v, alpha = np.zeros(3), law.initial_alpha()
    history = []
    for k in range(20000):
        _, v, alpha = law.step(s * rng.standard_normal(3), v, alpha)
        if k >= 5000:
            history.append(alpha)
    median_abs_gaussian = 0.6744897501960817  # Phi^-1(3/4)
    np.testing.assert_allclose(np.median(history, axis=0),
                               median_abs_gaussian * s / (4.0 * params.sampling_time_s), rtol=0.05)


@pytest.mark.parametrize("adaptive", [True, False])
def test_law_rejects_a_constant_matched_perturbation(adaptive):
    """sigma' = w + kappa: the STC drives sigma into a band of order mu and v estimates -kappa."""
    params = SuperTwistingParams(omega_alpha=(200.0,), gamma=(0.8,), eta=(0.1,), epsilon=(1.0,),
                                 alpha_initial=(20.0 if not adaptive else 1.0,), u_m=(100.0,),
                                 adaptive=adaptive)
    law = SuperTwistingLaw(params)
    kappa, T_e = 3.0, params.sampling_time_s
    sigma, v, alpha = np.array([2.0]), np.zeros(1), law.initial_alpha()
    tail = []
    for k in range(4000):
        w, v, alpha_next = law.step(sigma, v, alpha)
        sigma = sigma + T_e * (w + kappa)
        alpha = alpha_next
        if k >= 3000:
            tail.append((sigma[0], v[0], alpha[0]))
    tail = np.array(tail)
    assert np.max(np.abs(tail[:, 0])) < 4 * T_e * np.max(tail[:, 2]) + 1e-3
    assert np.mean(tail[:, 1]) == pytest.approx(-kappa, abs=0.05)


@pytest.mark.parametrize("field, value, message", [
    ("sampling_time_s", 0.0, "sampling_time_s"),
    ("sampling_time_s", -1e-3, "sampling_time_s"),
    ("alpha_min", 0.0, "alpha_min"),
    ("alpha_min", -0.1, "alpha_min"),
    ("gamma", (0.8, 0.8, -0.8, 0.8), "gamma"),
    ("u_m", (1.0, 1.0, 1.0), "one entry per output channel each; got omega_alpha 4, gamma 4, eta 4, epsilon 4, "
                             "alpha_initial 4, u_m 3"),
    # the channel count is omega_alpha's: a shorter one names every per-channel field, not the first follower
    ("omega_alpha", (200.0, 20.0), "got omega_alpha 2, gamma 4"),
    ("gamma", 0.8, r"gamma = 0.8: must be a list of numbers \(4 entries\)"),
    ("alpha_initial", (0.05, 1.0, 1.0, 1.0), "alpha_initial"),
    ("freeze_on_saturation", 1, "freeze_on_saturation = 1: must be true or false"),
])
def test_super_twisting_params_reject_bad_values(field, value, message):
    with pytest.raises(ValueError, match=message):
        SuperTwistingParams(**{field: value})


@pytest.mark.parametrize("kwargs, message", [
    (dict(lambda_2=(1.0, 11.0, 11.0)), r"\[x\]"),              # l2 l3 = 6 < l1 = 15
    (dict(lambda_1=(15.0, 15.0, -1.0)), r"\[z\]"),
    (dict(lambda_3=(6.0, 0.0, 6.0)), r"\[y\]"),
    (dict(lambda_yaw=0.0), "lambda_yaw"),
    (dict(super_twisting=SuperTwistingParams(omega_alpha=(1.0,) * 6, gamma=(1.0,) * 6, eta=(1.0,) * 6,
                                             epsilon=(1.0,) * 6, alpha_initial=(1.0,) * 6, u_m=(1.0,) * 6)),
     "4"),
])
def test_astc_params_reject_non_hurwitz_surfaces_and_wrong_channel_counts(kwargs, message):
    with pytest.raises(ValueError, match=message):
        AstcParams(**kwargs)


def test_table_4_1_defaults():
    p = AstcParams()
    assert p.lambda_1 == (15.0,) * 3 and p.lambda_2 == (11.0,) * 3 and p.lambda_3 == (6.0,) * 3
    assert p.lambda_yaw == 1.0 and p.sampling_time_s == 1e-3
    st = p.super_twisting
    assert st.omega_alpha == (200.0, 200.0, 200.0, 20.0) and st.gamma == (0.8,) * 4
    assert st.eta == (0.1,) * 4 and st.epsilon == (1.0,) * 4 and st.alpha_min == 0.1 and st.adaptive
    stc = AstcParams.standard_stc().super_twisting
    assert not stc.adaptive and stc.alpha_initial == (20.0, 20.0, 20.0, 2.0)


# --------------------------------------------------------------------------------------------------
# Controller system
# --------------------------------------------------------------------------------------------------
def _hover_controller_diagram(model, x, pddot, params=None, reference_position=None, saturation=None):
    """The controller alone, fed constant x and p'' (and saturation flags, if given) and a HoverReference
    (at x's position by default)."""
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(AdaptiveSuperTwistingController(model, params))
    p_ref = x[P_W] if reference_position is None else reference_position
    ref = builder.AddSystem(ReferenceSource(HoverReference(p_ref, yaw=x[RPY][2])))
    builder.Connect(ref.GetOutputPort("position_reference"), ctrl.position_reference_input)
    builder.Connect(ref.GetOutputPort("attitude_reference"), ctrl.attitude_reference_input)
    constants = [(x, ctrl.x_measured_input), (pddot, ctrl.pddot_input)]
    if saturation is not None:
        constants.append((saturation, ctrl.saturation_input))
    for value, port in constants:
        src = builder.AddSystem(ConstantVectorSource(np.asarray(value, dtype=float)))
        builder.Connect(src.get_output_port(), port)
    return builder.Build(), ctrl


def test_controller_ports_and_no_direct_feedthrough():
    ctrl = AdaptiveSuperTwistingController(PARAMS)
    inputs = {ctrl.get_input_port(i).get_name(): ctrl.get_input_port(i).size()
              for i in range(ctrl.num_input_ports())}
    outputs = {ctrl.get_output_port(i).get_name(): ctrl.get_output_port(i).size()
               for i in range(ctrl.num_output_ports())}
    assert inputs == {"x_measured": 12, "pddot_measured_W": 3, "position_reference": 15,
                      "attitude_reference": 15}
    assert outputs == {"wrench_cmd": 4, "sigma": 4, "alpha": 4, "u_ff": 4, "u_sm": 4, "published_state": 25}
    for i in range(ctrl.num_input_ports()):
        for j in range(ctrl.num_output_ports()):
            assert not ctrl.HasDirectFeedthrough(i, j)
    context = ctrl.CreateDefaultContext()
    np.testing.assert_allclose(ctrl.wrench_cmd_output.Eval(context), [PARAMS.weight_N, 0, 0, 0])
    np.testing.assert_allclose(ctrl.alpha_output.Eval(context), [1.0] * 4)


def test_controller_at_hover_equilibrium_holds_the_weight_and_lowers_its_gains():
    """At the reference, at rest, level, with p'' = 0: sigma = 0, u_ff = 0 (no thrust rate, no torque),
    thrust stays m g and every alpha falls by omega_alpha sqrt(gamma/2) T_e per sample."""
    x = np.zeros(STATE_SIZE)
    x[P_W] = [0.3, -0.2, 1.0]
    x[RPY][2] = 0.4
    diagram, ctrl = _hover_controller_diagram(PARAMS, x, np.zeros(3))
    sim = Simulator(diagram)
    n = 10
    sim.AdvanceTo((n - 0.5) * 1e-3)   # updates at t = 0, 1, ..., n-1 ms
    c = ctrl.GetMyContextFromRoot(sim.get_context())
    np.testing.assert_allclose(ctrl.sigma_output.Eval(c), 0.0, atol=1e-12)
    np.testing.assert_allclose(ctrl.u_ff_output.Eval(c), 0.0, atol=1e-9)
    np.testing.assert_allclose(ctrl.wrench_cmd_output.Eval(c), [PARAMS.weight_N, 0, 0, 0], atol=1e-9)
    expected = 1.0 - n * 1e-3 * np.array([200, 200, 200, 20]) * math.sqrt(0.4)
    np.testing.assert_allclose(ctrl.alpha_output.Eval(c), np.maximum(expected, 0.1), atol=1e-12)


FREEZING = AstcParams(super_twisting=SuperTwistingParams(freeze_on_saturation=True))


@pytest.mark.parametrize("flags, frozen", [([0, 0, 0, 0], False), ([0, 1, 0, 0], True), ([0, 0, 0, -1], True)])
def test_freeze_on_saturation_holds_alpha_at_a_saturated_tick_only(flags, frozen):
    """The hover equilibrium above with ``freeze_on_saturation``: alpha falls by omega_alpha sqrt(gamma/2) T_e
    per sample while no flag is set, and holds at alpha(0) while any rotor reads clipped (+1 or -1); the
    command (sigma = 0, v = 0) is the same either way."""
    x = np.zeros(STATE_SIZE)
    x[P_W] = [0.3, -0.2, 1.0]
    diagram, ctrl = _hover_controller_diagram(PARAMS, x, np.zeros(3), params=FREEZING, saturation=flags)
    sim = Simulator(diagram)
    n = 10
    sim.AdvanceTo((n - 0.5) * 1e-3)
    c = ctrl.GetMyContextFromRoot(sim.get_context())
    falling = np.maximum(1.0 - n * 1e-3 * np.array([200, 200, 200, 20]) * math.sqrt(0.4), 0.1)
    np.testing.assert_allclose(ctrl.alpha_output.Eval(c), 1.0 if frozen else falling, atol=1e-12)
    np.testing.assert_allclose(ctrl.wrench_cmd_output.Eval(c), [PARAMS.weight_N, 0, 0, 0], atol=1e-9)


def test_freeze_on_saturation_needs_the_saturation_input():
    ctrl = AdaptiveSuperTwistingController(PARAMS, FREEZING)
    assert ctrl.saturation_input.size() == PARAMS.num_rotors
    assert AdaptiveSuperTwistingController(PARAMS).saturation_input is None  # the thesis' law reads none
    fixed = AstcParams(super_twisting=SuperTwistingParams(freeze_on_saturation=True, adaptive=False))
    assert AdaptiveSuperTwistingController(PARAMS, fixed).saturation_input is None  # the STC: nothing to freeze
    x = np.zeros(STATE_SIZE)
    x[P_W] = [0.0, 0.0, 1.0]
    diagram, ctrl = _hover_controller_diagram(PARAMS, x, np.zeros(3), params=FREEZING)
    with pytest.raises(ValueError, match="'saturation' input, which is not connected"):
        Simulator(diagram).AdvanceTo(1e-3)


def test_station_wires_the_freeze_and_alpha_holds_at_every_tick_after_a_clipped_command():
    """ch4_astc_nominal with a 40 N downward push for 0.5 s, more than the rotors can hold: the station feeds
    the allocation's flags to the controller, and alpha changes at no tick whose flown command (the flags
    logged at the tick before) was clipped. Without the freeze, (4.27) raises alpha by omega_alpha
    sqrt(gamma/2) T_e = 0.126 at such ticks (the wind-up the option removes)."""
    from drake_hri import scenarios
    overrides = ("{duration_s: 6.0, log_periods_s: {alpha: 0.001, saturation: 0.001}, vehicles: {quadrotor: "
                 "{disturbances: [!WrenchStep {t_start_s: 5.0, t_end_s: 5.5, force_N: [0.0, 0.0, -40.0]}], "
                 "controller: !Astc {params: {super_twisting: {freeze_on_saturation: %s}}}}}}")
    rate_T_e = 200.0 * math.sqrt(0.4) * 1e-3
    for freeze in (True, False):
        result = scenarios.run("ch4_astc_nominal", overrides_yaml=overrides % str(freeze).lower(), progress=False)
        alpha, flags = result.logs["quadrotor/alpha"], result.logs["quadrotor/saturation"]
        np.testing.assert_array_equal(alpha.t, flags.t)
        after_clipped = np.any(flags.values[:-1] != 0, axis=1)
        assert after_clipped.sum() > 100   # the push saturates the rotors for > 0.1 s
        step = np.diff(alpha.values, axis=0)[after_clipped]
        if freeze:
            assert np.all(step == 0.0)
        else:
            assert np.max(step) == pytest.approx(rate_T_e, rel=1e-12)


def test_controller_thrust_integrates_the_dynamic_extension():
    """1 cm below a hover reference, at rest, level: sigma_z = l1 e_z = -0.15 m/s^3, the nominal inversion
    asks for nothing (a = 0, nu = 0), the STC for w_z = -alpha sqrt|sigma| sign(sigma) = +sqrt(0.15), i.e.
    zeta_dot = m w_z (b_z = [e3 / m, 0] at level); after one sample rho = m g + T_e^2 / 2 zeta_dot and
    zeta = T_e zeta_dot (4.12)."""
    x = np.zeros(STATE_SIZE)
    x[P_W] = [0.0, 0.0, 0.99]
    diagram, ctrl = _hover_controller_diagram(PARAMS, x, np.zeros(3), reference_position=[0.0, 0.0, 1.0])
    sim = Simulator(diagram)
    sim.AdvanceTo(0.5e-3)            # one update, at t = 0
    c = ctrl.GetMyContextFromRoot(sim.get_context())
    np.testing.assert_allclose(ctrl.sigma_output.Eval(c), [0, 0, -0.15, 0], atol=1e-12)
    zeta_dot = M * math.sqrt(0.15)
    np.testing.assert_allclose(ctrl.u_ff_output.Eval(c), 0.0, atol=1e-12)
    np.testing.assert_allclose(ctrl.u_sm_output.Eval(c), [zeta_dot, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(ctrl.wrench_cmd_output.Eval(c), [M * G + 0.5e-6 * zeta_dot, 0, 0, 0], atol=1e-12)
    sim.AdvanceTo(1.5e-3)            # second update: rho gains T_e zeta = T_e^2 zeta_dot more
    assert ctrl.wrench_cmd_output.Eval(c)[0] > M * G + 1.5e-6 * zeta_dot * 0.99


def test_controller_refuses_zero_thrust_during_simulation():
    x = np.zeros(STATE_SIZE)
    diagram, ctrl = _hover_controller_diagram(PARAMS, x, np.zeros(3))
    sim = Simulator(diagram)
    ctrl.set_initial_thrust(ctrl.GetMyMutableContextFromRoot(sim.get_mutable_context()), 0.0)
    with pytest.raises(ValueError, match="thrust"):
        sim.AdvanceTo(1e-3)


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle([0.1, math.pi + 0.1, -math.pi - 0.1, 4 * math.pi]),
                               [0.1, -math.pi + 0.1, math.pi - 0.1, 0.0], atol=1e-12)


def test_params_refuse_a_law_with_the_wrong_number_of_channels():
    """The quadrotor's ASTC needs 4 channels (x, y, z, psi), the fully actuated one 6; anything else is refused
    naming the field (one check, shared by both params classes)."""
    from drake_hri.control.astc import AstcParams, FullyActuatedAstcParams, SuperTwistingParams
    six = FullyActuatedAstcParams().super_twisting
    with pytest.raises(ValueError, match=r"AstcParams.super_twisting has 6 channels: .* needs 4 \(x, y, z, psi\)"):
        AstcParams(super_twisting=six)
    with pytest.raises(ValueError, match=r"FullyActuatedAstcParams.super_twisting has 4 channels: .* needs 6 "
                                         r"\(x, y, z, roll, pitch, yaw\)"):
        FullyActuatedAstcParams(super_twisting=SuperTwistingParams())
    with pytest.raises(ValueError, match=r"AstcParams.super_twisting = 3: must be SuperTwistingParams"):
        AstcParams(super_twisting=3)
