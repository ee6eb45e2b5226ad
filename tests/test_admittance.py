"""InteractionLowPass (3.20) and Admittance (3.21): exact discretisation against closed-form responses,
the reference layout, (3.21) itself from the outputs, and bad input."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_hri.admittance import (Admittance, AdmittanceParams, InteractionLowPass, InteractionLowPassParams,
                                  zoh_discretize)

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
