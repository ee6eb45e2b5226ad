"""OrientationAdmittance (6.16): ports, validation, closed-form step responses, reference consistency, tilt limit."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_hri.admittance import OrientationAdmittance, OrientationAdmittanceParams, TiltLimit
from drake_hri.so3 import vee
from drake_hri.trajectories import HoverReference, ReferenceSource, WaypointReference


def test_ports_and_feedthrough():
    adm = OrientationAdmittance()
    assert adm.attitude_reference_input.size() == 15
    assert adm.tau_a_input.size() == 3
    assert adm.GetOutputPort("admittance_attitude_reference").size() == 15
    assert adm.GetOutputPort("deviation").size() == 6
    # The deviation is the state (no feedthrough); the reference adds the current desired attitude.
    assert not adm.HasDirectFeedthrough(0, 1) and not adm.HasDirectFeedthrough(1, 1)
    assert adm.HasDirectFeedthrough(0, 0)
    p = adm.admittance_params
    assert np.all(p.inertia == 1.0) and np.all(p.damping == 1.0) and np.all(p.stiffness == 0.0)


@pytest.mark.parametrize("kwargs, field", [
    ({"inertia_kgm2": 0.0}, "inertia_kgm2"),
    ({"inertia_kgm2": [1.0, -1.0, 1.0]}, "inertia_kgm2"),
    ({"damping_Nmsprad": -0.1}, "damping_Nmsprad"),
    ({"stiffness_Nmprad": [1.0, 1.0]}, "stiffness_Nmprad"),
    ({"stiffness_Nmprad": math.nan}, "stiffness_Nmprad"),
    ({"period_s": 0.0}, "period_s"),
])
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        OrientationAdmittanceParams(**kwargs)


def _run(params, tau, reference, t_end):
    builder = DiagramBuilder()
    adm = builder.AddSystem(OrientationAdmittance(params))
    src = builder.AddSystem(ReferenceSource(reference))
    torque = builder.AddSystem(ConstantVectorSource(np.asarray(tau, dtype=float)))
    builder.Connect(src.GetOutputPort("attitude_reference"), adm.attitude_reference_input)
    builder.Connect(torque.get_output_port(), adm.tau_a_input)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(t_end)
    ctx = adm.GetMyContextFromRoot(sim.get_context())
    return adm, ctx


def test_step_response_free_damped_rotor_matches_closed_form():
    """S = 0: M e'' + D e' = tau from rest gives e = tau/D (t - M/D (1 - exp(-D t / M)))."""
    M, D = np.array([1.0, 2.0, 0.5]), np.array([1.0, 0.5, 3.0])
    tau = np.array([0.1, 0.15, 0.2])
    params = OrientationAdmittanceParams(inertia_kgm2=M, damping_Nmsprad=D, stiffness_Nmprad=0.0,
                                         period_s=0.004)
    t = 1.2
    adm, ctx = _run(params, tau, HoverReference([0, 0, 1]), t)
    # Updates at 0, T, ..., t - T have run when AdvanceTo(t) returns (the one at t runs on the next step): the
    # state is the exact response at t to the step applied from t = 0.
    s = t
    e_expected = tau / D * (s - M / D * (1.0 - np.exp(-D * s / M)))
    edot_expected = tau / D * (1.0 - np.exp(-D * s / M))
    dev = adm.deviation_output.Eval(ctx)
    np.testing.assert_allclose(dev[:3], e_expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(dev[3:], edot_expected, rtol=1e-9, atol=1e-12)


def test_step_response_spring_matches_closed_form():
    """S > 0, underdamped: e = tau/S (1 - exp(-z w t) (cos(w_d t) + z / sqrt(1 - z^2) sin(w_d t)))."""
    M, D, S = 1.0, 0.8, 4.0
    tau = np.array([0.2, -0.1, 0.05])
    params = OrientationAdmittanceParams(inertia_kgm2=M, damping_Nmsprad=D, stiffness_Nmprad=S, period_s=0.01)
    t = 2.0
    adm, ctx = _run(params, tau, HoverReference([0, 0, 1]), t)
    s = t
    w = math.sqrt(S / M)
    z = D / (2.0 * math.sqrt(S * M))
    wd = w * math.sqrt(1 - z * z)
    e = tau / S * (1 - math.exp(-z * w * s) * (math.cos(wd * s) + z / math.sqrt(1 - z * z) * math.sin(wd * s)))
    np.testing.assert_allclose(adm.deviation_output.Eval(ctx)[:3], e, rtol=1e-9)


def test_zero_torque_passes_the_desired_attitude_through():
    ref = WaypointReference(np.zeros((2, 3)), rpys=[[0, 0, 0], [0.1, 0.2, 0.3]], rpy_rate_max=0.3,
                            rpy_accel_max=0.3)
    adm, ctx = _run(OrientationAdmittanceParams(), np.zeros(3), ref, 1.0)
    out = adm.admittance_attitude_reference_output.Eval(ctx)
    np.testing.assert_allclose(out, ref.attitude(1.0).reshape(-1), atol=1e-12)


def test_reference_rates_are_consistent_with_the_rotation():
    """w_a = vee(R_a^T dR_a/dt) and Theta_a'' = (tau - D e' - S e) / M, checked numerically."""
    adm = OrientationAdmittance(OrientationAdmittanceParams(inertia_kgm2=2.0, damping_Nmsprad=1.0,
                                                            stiffness_Nmprad=0.5))
    ref = WaypointReference(np.zeros((2, 3)), rpys=[[0, 0, 0], [0.3, -0.4, 1.0]], rpy_rate_max=0.5,
                            rpy_accel_max=0.5)
    t, h = 1.5, 1e-6
    e, edot, tau = np.array([0.05, -0.02, 0.1]), np.array([0.01, 0.03, -0.02]), np.array([0.1, 0.15, 0.2])
    out = adm.reference_from_deviation(ref.attitude(t), e, edot, tau).reshape(5, 3)
    np.testing.assert_allclose(out[2] - ref.attitude(t)[2], (tau - 1.0 * edot - 0.5 * e) / 2.0, rtol=1e-12)

    def R(s):
        return RollPitchYaw(out[0] + s * out[1] + 0.5 * s * s * out[2]).ToRotationMatrix().matrix()

    Rdot = (R(h) - R(-h)) / (2 * h)
    np.testing.assert_allclose(out[3], vee(R(0).T @ Rdot), atol=1e-8)
    w_of = lambda s: vee(R(s).T @ (R(s + h) - R(s - h)) / (2 * h))  # noqa: E731
    np.testing.assert_allclose(out[4], (w_of(1e-4) - w_of(-1e-4)) / 2e-4, atol=1e-5)


def test_non_finite_torque_is_refused():
    builder = DiagramBuilder()
    adm = builder.AddSystem(OrientationAdmittance())
    src = builder.AddSystem(ReferenceSource(HoverReference([0, 0, 1])))
    torque = builder.AddSystem(ConstantVectorSource(np.array([0.0, math.nan, 0.0])))
    builder.Connect(src.GetOutputPort("attitude_reference"), adm.attitude_reference_input)
    builder.Connect(torque.get_output_port(), adm.tau_a_input)
    sim = Simulator(builder.Build())
    with pytest.raises(ValueError, match="tau_a"):
        sim.AdvanceTo(0.01)


def test_tilt_limit_stops_roll_and_pitch_at_the_bound_and_leaves_yaw_free():
    """tau = [0.3, -0.3, 0.2] N m on M = D = 1 for 8 s would turn roll and pitch by 1.8 rad; with a 0.2 rad
    bound they stop there (beyond it by no more than the discrete barrier's O(a_b T^2)), at rest, while yaw follows
    the closed-form free response e = tau/D (t - M/D (1 - exp(-D t / M)))."""
    bound, brake, period = 0.2, 1.0, 1e-3
    params = OrientationAdmittanceParams(period_s=period)
    builder = DiagramBuilder()
    adm = builder.AddSystem(OrientationAdmittance(params, tilt_limit=TiltLimit(bound, brake)))
    src = builder.AddSystem(ReferenceSource(HoverReference([0, 0, 1])))
    tau = np.array([0.3, -0.3, 0.2])
    torque = builder.AddSystem(ConstantVectorSource(tau))
    builder.Connect(src.GetOutputPort("attitude_reference"), adm.attitude_reference_input)
    builder.Connect(torque.get_output_port(), adm.tau_a_input)
    log = LogVectorOutput(adm.admittance_attitude_reference_output, builder, period)
    diagram = builder.Build()
    sim = Simulator(diagram)
    t = 8.0
    sim.AdvanceTo(t)
    values = log.FindLog(sim.get_context()).data().T
    assert np.max(np.abs(values[:, :2])) <= bound + 5 * brake * period ** 2
    ctx = adm.GetMyContextFromRoot(sim.get_context())
    dev = adm.deviation_output.Eval(ctx)
    np.testing.assert_allclose(np.abs(dev[:2]), bound, atol=1e-3)
    np.testing.assert_allclose(dev[3:5], 0.0, atol=1e-3)
    np.testing.assert_allclose(dev[2], tau[2] * (t - (1.0 - math.exp(-t))), rtol=1e-9)
    # Inside the band the torque passes unchanged; at the bound the limited torque balances the push.
    limited = adm.tau_a_limited_output.Eval(ctx)
    assert limited[2] == tau[2]
    assert np.all(np.abs(limited[:2]) < 0.05 * np.abs(tau[:2]))


def test_tilt_limit_rejects_bad_values():
    with pytest.raises(ValueError, match="max_tilt_rad"):
        TiltLimit(max_tilt_rad=0.0)
    with pytest.raises(ValueError, match="max_tilt_rad"):
        TiltLimit(max_tilt_rad=2.0)
    with pytest.raises(ValueError, match="brake_accel_radps2"):
        TiltLimit(max_tilt_rad=0.3, brake_accel_radps2=0.0)
    with pytest.raises(ValueError, match="tilt_limit"):
        OrientationAdmittance(tilt_limit=0.3)


def test_a_reference_at_the_euler_singularity_is_refused():
    """The class promises a ValueError when Theta_a reaches |pitch| = pi/2 - PITCH_SINGULARITY_MARGIN, where
    its Euler rates (and w_a) are singular; just inside the band it still answers."""
    from drake_hri.so3 import PITCH_SINGULARITY_MARGIN
    adm = OrientationAdmittance()
    ref = np.zeros(15)
    edge = np.pi / 2 - PITCH_SINGULARITY_MARGIN
    assert np.all(np.isfinite(adm.reference_from_deviation(ref, [0.0, edge - 1e-3, 0.0], np.zeros(3), np.zeros(3))))
    with pytest.raises(ValueError, match="pitch .* PITCH_SINGULARITY_MARGIN"):
        adm.reference_from_deviation(ref, [0.0, edge + 1e-3, 0.0], np.zeros(3), np.zeros(3))
