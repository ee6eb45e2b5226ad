"""InteractionLowPass (3.20) and Admittance (3.21): exact discretisation against closed-form responses,
the reference layout, (3.21) itself from the outputs, the wrench-set limit against Newton and the sets'
geometry, and bad input."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator

from drake_hri.admittance import (Admittance, AdmittanceParams, InteractionLowPass, InteractionLowPassParams,
                                  zoh_discretize)
from drake_hri.geometry import solve_rotor_commands
from drake_hri.params import MultirotorParams
from drake_hri.wrench_set import RotorWrenchSet, ThrustTiltSet

T = 0.008


def test_zoh_matches_closed_forms():
    # First order: xdot = -x / tau + u / tau -> a = exp(-T / tau), b = 1 - a.
    Ad, Bd = zoh_discretize([[-1 / 0.35]], [[1 / 0.35]], T)
    assert Ad[0, 0] == pytest.approx(math.exp(-T / 0.35), rel=1e-14)
    assert Bd[0, 0] == pytest.approx(1 - math.exp(-T / 0.35), rel=1e-12)
    # Double integrator: [[1, T], [0, 1]], [T^2 / 2, T].
    Ad, Bd = zoh_discretize([[0, 1], [0, 0]], [[0], [1]], 0.5)
    np.testing.assert_allclose(Ad, [[1, 0.5], [0, 1]], atol=1e-15)
    np.testing.assert_allclose(Bd[:, 0], [0.125, 0.5], atol=1e-15)


def run(system, fix, t_end):
    context = system.CreateDefaultContext()
    fix(context)
    simulator = Simulator(system, context)
    simulator.AdvanceTo(t_end)
    return simulator.get_context()


def test_lowpass_step_response_is_the_critically_damped_one():
    tau = 0.35
    lp = InteractionLowPass(InteractionLowPassParams(time_constant_s=tau, period_s=T), size=3)
    u = np.array([2.0, -2.0, 0.5])
    k = 60  # k updates, at 0, T, ..., (k-1) T: the state is then the filter's exact value at t = k T
    context = run(lp, lambda c: lp.F_int_input.FixValue(c, u), (k - 0.5) * T)
    t = k * T
    expected = u * (1 - (1 + t / tau) * math.exp(-t / tau))   # 1 / (tau s + 1)^2 step response
    np.testing.assert_allclose(lp.F_a_output.Eval(context), expected, rtol=1e-12)
    d = lp.F_a_derivatives_output.Eval(context)
    np.testing.assert_allclose(d[:3], u * t / tau ** 2 * math.exp(-t / tau), rtol=1e-11)
    np.testing.assert_allclose(d[3:], u * (1 - t / tau) / tau ** 2 * math.exp(-t / tau), rtol=1e-10)
    assert not lp.HasDirectFeedthrough(0, 0)


def fix_admittance(adm, F, ref):
    def fix(context):
        adm.position_reference_input.FixValue(context, ref)
        adm.F_a_input.FixValue(context, F)
        adm.F_a_derivatives_input.FixValue(context, np.zeros(6))
    return fix


@pytest.mark.parametrize("S", [0.0, 0.1, 0.5])
def test_admittance_matches_the_mass_spring_damper(S):
    M, D = 1.5, 1.0
    adm = Admittance(AdmittanceParams(mass_kg=M, damping_Nspm=D, stiffness_Npm=S, period_s=T))
    F = np.array([1.0, -0.5, 0.2])
    ref = np.zeros(15)
    ref[0:3] = [0.3, 0.2, 1.0]
    k = 500
    context = run(adm, fix_admittance(adm, F, ref), (k - 0.5) * T)
    t = k * T
    # Closed-form step response of M e'' + D e' + S e = F from rest.
    if S == 0:
        e = F / D * (t - M / D * (1 - math.exp(-D * t / M)))
        edot = F / D * (1 - math.exp(-D * t / M))
    else:
        r1, r2 = np.roots([M, D, S])  # complex pair for S = 0.5, real for S = 0.1
        # e = F/S (1 + (r2 e^{r1 t} - r1 e^{r2 t}) / (r1 - r2))
        e = (F / S * (1 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))).real
        edot = (F / S * (r1 * r2 * (np.exp(r1 * t) - np.exp(r2 * t)) / (r1 - r2))).real
    np.testing.assert_allclose(adm.deviation_output.Eval(context), np.concatenate([e, edot]), rtol=1e-9,
                               atol=1e-12)
    out = adm.admittance_reference_output.Eval(context).reshape(5, 3)
    np.testing.assert_allclose(out[0], ref[0:3] + e, rtol=1e-9)
    # (3.21) from the outputs: pddot_a = (F_a + D (pdot_d - pdot_a) + S (p_d - p_a) + M pddot_d) / M.
    np.testing.assert_allclose(out[2], (F + D * (ref[3:6] - out[1]) + S * (ref[0:3] - out[0])) / M, rtol=1e-12)


def test_admittance_follows_the_desired_trajectory_without_force():
    adm = Admittance()
    ref = np.arange(15, dtype=float)
    context = run(adm, fix_admittance(adm, np.zeros(3), ref), 1.0)
    np.testing.assert_array_equal(adm.admittance_reference_output.Eval(context), ref)


def test_non_finite_force_is_refused():
    adm = Admittance()
    with pytest.raises(ValueError, match=r"Admittance\.F_a = \[ *0\. +nan +0\.\]: non-finite"):
        run(adm, fix_admittance(adm, np.array([0.0, math.nan, 0.0]), np.zeros(15)), 0.01)


def test_bad_input():
    with pytest.raises(ValueError, match="mass_kg"):
        AdmittanceParams(mass_kg=0.0)
    with pytest.raises(ValueError, match="mass_kg"):
        AdmittanceParams(mass_kg=[1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="damping_Nspm"):
        AdmittanceParams(damping_Nspm=-0.1)
    with pytest.raises(ValueError, match="stiffness_Npm"):
        AdmittanceParams(stiffness_Npm=[0.1, 0.1])
    with pytest.raises(ValueError, match="time_constant_s"):
        InteractionLowPassParams(time_constant_s=0.0)
    with pytest.raises(ValueError, match="size"):
        InteractionLowPass(size=0)


# --------------------------------------------------------------------------------------------------
# Wrench-set limit (beyond the thesis)
# --------------------------------------------------------------------------------------------------
QUAD = MultirotorParams.thesis_table_3_1()
HEXA = MultirotorParams.thesis_table_6_1()


def limited_context(adm, F, ref, x0, attitude=None, tau=None):
    context = adm.CreateDefaultContext()
    adm.position_reference_input.FixValue(context, ref)
    adm.F_a_input.FixValue(context, F)
    adm.F_a_derivatives_input.FixValue(context, np.zeros(6))
    if attitude is not None:
        adm.attitude_reference_input.FixValue(context, attitude)
        adm.tau_a_input.FixValue(context, tau)
    context.SetDiscreteState(0, np.asarray(x0, dtype=float))
    # One update computes and stores F_lim at x0; the outputs then use it with the state put back to x0.
    stored = adm.EvalUniquePeriodicDiscreteUpdate(context).get_vector(1).value().copy()
    context.SetDiscreteState(1, stored)
    return context


def test_a_limit_that_never_binds_leaves_the_admittance_unchanged():
    params = AdmittanceParams(mass_kg=1.5, damping_Nspm=1.0, period_s=T)
    roomy = ThrustTiltSet(QUAD.with_rotor_bounds(u_max=100 * QUAD.u_max), margin=0.0, max_tilt_rad=1.5)
    F = np.array([1.0, -0.5, 0.2])
    ref = np.zeros(15)
    contexts = []
    for adm in (Admittance(params), Admittance(params, limit=roomy)):
        contexts.append((adm, run(adm, fix_admittance(adm, F, ref), (200 - 0.5) * T)))
    (a0, c0), (a1, c1) = contexts
    np.testing.assert_allclose(a1.deviation_output.Eval(c1), a0.deviation_output.Eval(c0), rtol=1e-12)
    np.testing.assert_allclose(a1.admittance_reference_output.Eval(c1)[:9],
                               a0.admittance_reference_output.Eval(c0)[:9], rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(a1.F_a_limited_output.Eval(c1), F)
    assert a1.limited_force(c1)[3] == 1.0


def test_limited_reference_needs_a_force_on_the_tilt_cone():
    """A 6 N push on a reference already at 5 m/s: the admittance (M = m, D = 1) would need the damping
    force D edot, a 27 deg tilt; the limit (0.3 rad) keeps the need m (A + g e3) - F on the cone, with A
    between the free-body acceleration F / m and the admittance's."""
    m = QUAD.mass_kg
    tilt = 0.3
    limit = ThrustTiltSet(QUAD, margin=0.1, max_tilt_rad=tilt)
    adm = Admittance(AdmittanceParams(mass_kg=m, damping_Nspm=1.0, period_s=T), limit=limit)
    F = np.array([6.0, 0.0, 0.0])
    ref = np.zeros(15)
    context = limited_context(adm, F, ref, [0.0, 0.0, 0.0, 5.0, 0.0, 0.0])
    A = adm.admittance_reference_output.Eval(context)[6:9]
    need = m * (A + [0.0, 0.0, QUAD.gravity_mps2]) - F
    assert math.atan2(np.linalg.norm(need[:2]), need[2]) == pytest.approx(tilt, rel=1e-9)
    A_free, A_adm = F / m, (F - 1.0 * np.array([5.0, 0.0, 0.0])) / m
    s = (A - A_free)[0] / (A_adm - A_free)[0]
    assert 0.0 < s < 1.0
    np.testing.assert_allclose(A, A_free + s * (A_adm - A_free), atol=1e-12)
    # The state update is the exact response to the limited force: one step of the ZOH map with F_lim.
    F_lim = adm.F_a_limited_output.Eval(context)
    np.testing.assert_allclose(F_lim, m * A + 1.0 * np.array([5.0, 0.0, 0.0]), rtol=1e-12)
    Ad, Bd = zoh_discretize(np.block([[np.zeros((3, 3)), np.eye(3)], [np.zeros((3, 3)), -np.eye(3) / m]]),
                            np.vstack([np.zeros((3, 3)), np.eye(3) / m]), T)
    state = adm.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(state.get_vector(0).value(), Ad @ context.get_discrete_state(0).value()
                               + Bd @ F_lim, rtol=1e-12)
    # No direct feedthrough from the force with a limit: the outputs use the stored F_lim.
    assert not adm.HasDirectFeedthrough(adm.F_a_input.get_index(), adm.admittance_reference_output.get_index())


def test_fully_actuated_limit_keeps_the_rotor_commands_on_the_box():
    """Hexarotor at a tilted reference, pushed while its reference already moves: the rotor commands of
    the wrench the limited reference needs (Newton-Euler, Drake's allocation solver without bounds) lie
    in the margin-shrunk box with one of them on its edge."""
    margin = 0.1
    limit = RotorWrenchSet(HEXA, margin)
    m = HEXA.mass_kg
    adm = Admittance(AdmittanceParams(mass_kg=m, damping_Nspm=1.0, period_s=1e-3), limit=limit)
    rpy = np.array([0.1, 0.2, 0.3])
    w, w_dot = np.array([0.0, 0.1, 0.0]), np.array([0.0, 0.0, 0.5])
    attitude = np.concatenate([rpy, np.zeros(6), w, w_dot])
    F, tau = np.array([2.8, 4.5, 4.7]), np.array([0.0, 0.05, 0.0])
    context = limited_context(adm, F, np.zeros(15), [0, 0, 0, 2.0, 3.0, 3.0], attitude, tau)
    A = adm.admittance_reference_output.Eval(context)[6:9]
    R = RollPitchYaw(rpy).ToRotationMatrix().matrix()
    f_B = R.T @ (m * (A + [0.0, 0.0, HEXA.gravity_mps2]) - F)
    I = HEXA.inertia_matrix
    tau_B = I @ w_dot + np.cross(w, I @ w) - tau
    u = solve_rotor_commands(HEXA, np.concatenate([f_B, tau_B]), enforce_bounds=False)
    span = HEXA.u_max - HEXA.u_min
    lo, hi = HEXA.u_min + margin * span, HEXA.u_max - margin * span
    assert np.all(u >= lo - 1e-6 * span) and np.all(u <= hi + 1e-6 * span)
    assert min(np.min(u - lo), np.min(hi - u)) < 1e-6 * span[0]
    # The unlimited admittance would need more than the rotors make.
    A_adm = (F - np.array([2.0, 3.0, 3.0])) / m
    f_adm = R.T @ (m * (A_adm + [0.0, 0.0, HEXA.gravity_mps2]) - F)
    assert not limit.contains(np.concatenate([f_adm, tau_B]))


def test_bad_limit():
    with pytest.raises(ValueError, match="limit"):
        Admittance(limit="rotor box")
