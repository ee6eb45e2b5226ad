"""The thesis' admittances and interaction low-pass as a loop's C++ parts (AdmittanceSystems,
OrientationAdmittanceSystems, InteractionLowPassSystems) against the LeafSystems they stand for (Admittance,
OrientationAdmittance, InteractionLowPass: the oracle, tested against the physics in test_admittance.py and
test_admittance_orientation.py), driven side by side by the same inputs."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_hri.admittance import (Admittance, AdmittanceParams, AdmittanceSystems, InteractionLowPass,
                                  InteractionLowPassParams, InteractionLowPassSystems, OrientationAdmittance,
                                  OrientationAdmittanceParams, OrientationAdmittanceSystems,
                                  deviation_derivatives_gain)

T = 0.008
TICKS = 40


def _signal(builder, rng, size, scale):
    """A smooth random signal (cubic through random knots every 3 periods), as a TrajectorySource."""
    times = np.arange(0.0, (TICKS + 3) * T, 3 * T)
    knots = scale * rng.standard_normal((size, times.size))
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(times, knots)))
    return source.get_output_port()


def _side_by_side(builder, outputs):
    """Values of each (leaf port, part port) pair in ``outputs`` between every two ticks."""
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    pairs = []
    for k in range(TICKS):
        simulator.AdvanceTo((k + 0.5) * T)
        pairs.append([(leaf.Eval(leaf.get_system().GetMyContextFromRoot(context)),
                       part.Eval(part.get_system().GetMyContextFromRoot(context))) for leaf, part in outputs])
    return pairs


@pytest.mark.parametrize("with_rates", [False, True])
@pytest.mark.parametrize("stiffness", [0.0, [0.5, 2.0, 4.0]])
def test_admittance_systems_give_the_leaf_systems_outputs(with_rates, stiffness):
    params = AdmittanceParams(mass_kg=[1.5, 0.7, 2.0], damping_Nspm=[1.0, 0.3, 2.5], stiffness_Npm=stiffness,
                              period_s=T)
    rng = np.random.default_rng(3)
    builder = DiagramBuilder()
    leaf = builder.AddSystem(Admittance(params))
    part = AdmittanceSystems(builder, "part", params, with_rates=with_rates)
    assert (part.F_a_derivatives_input is not None) == with_rates and part.limit is None
    for port, size, scale in (("position_reference", 15, 1.0), ("F_a", 3, 5.0)) + (
            (("F_a_derivatives", 6, 20.0),) if with_rates else ()):
        source = _signal(builder, rng, size, scale)
        builder.Connect(source, getattr(leaf, f"{port}_input"))
        builder.Connect(source, getattr(part, f"{port}_input"))
    pairs = _side_by_side(builder, [(leaf.admittance_reference_output, part.admittance_reference_output),
                                    (leaf.deviation_output, part.deviation_output)])
    assert np.abs(pairs[-1][1][0]).max() > 0.1   # the force moved the reference
    for ticks in pairs:
        for expected, got in ticks:
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_deviation_gain_is_the_differentiated_mass_spring_damper():
    """G applied to (e, e', u, u', u'') gives e'' = (u - D e' - S e) / M and the next two derivatives."""
    M, D, S = np.array([1.5, 0.7, 2.0]), np.array([1.0, 0.3, 2.5]), np.array([0.0, 2.0, 4.0])
    G = deviation_derivatives_gain(M, D, S)
    e, e1, u, u1, u2 = np.random.default_rng(5).standard_normal((5, 3))
    d = G @ np.concatenate([e, e1, u, u1, u2])
    e2 = (u - D * e1 - S * e) / M
    e3 = (u1 - D * e2 - S * e1) / M
    e4 = (u2 - D * e3 - S * e2) / M
    np.testing.assert_allclose(d, np.concatenate([e, e1, e2, e3, e4]), rtol=1e-14, atol=1e-14)


def test_orientation_admittance_systems_give_the_leaf_systems_outputs():
    params = OrientationAdmittanceParams(inertia_kgm2=[1.0, 0.5, 2.0], damping_Nmsprad=[1.0, 0.2, 3.0],
                                         stiffness_Nmprad=[0.0, 1.0, 0.5], period_s=T)
    rng = np.random.default_rng(4)
    builder = DiagramBuilder()
    leaf = builder.AddSystem(OrientationAdmittance(params))
    part = OrientationAdmittanceSystems(builder, "part", params)
    reference = _signal(builder, rng, 15, 0.2)
    tau = _signal(builder, rng, 3, 0.5)
    builder.Connect(reference, leaf.attitude_reference_input)
    builder.Connect(reference, part.attitude_reference_input)
    builder.Connect(tau, leaf.tau_a_input)
    part.connect_tau_a(tau)
    pairs = _side_by_side(builder, [(leaf.admittance_attitude_reference_output,
                                     part.admittance_attitude_reference_output),
                                    (leaf.deviation_output, part.deviation_output)])
    assert np.abs(pairs[-1][1][0]).max() > 1e-3
    for ticks in pairs:
        for expected, got in ticks:
            np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("with_rates", [False, True])
def test_an_orientation_admittance_carried_by_the_position_admittances_system_gives_the_same_numbers(with_rates):
    """One LinearSystem for both admittances (block diagonal) against each in its own: bit-identical outputs of
    both, the orientation's from the leaf OrientationAdmittance too; a different period is refused."""
    params = AdmittanceParams(mass_kg=[1.5, 0.7, 2.0], damping_Nspm=[1.0, 0.3, 2.5], stiffness_Npm=[0.0, 0.5, 1.0],
                              period_s=T)
    orientation = OrientationAdmittanceParams(inertia_kgm2=[1.0, 0.5, 2.0], damping_Nmsprad=[1.0, 0.2, 3.0],
                                              stiffness_Nmprad=[0.0, 1.0, 0.5], period_s=T)
    rng = np.random.default_rng(7)
    builder = DiagramBuilder()
    alone = AdmittanceSystems(builder, "alone", params, with_rates=with_rates)
    alone_orientation = OrientationAdmittanceSystems(builder, "alone_orientation", orientation)
    leaf = builder.AddSystem(OrientationAdmittance(orientation))
    pair = AdmittanceSystems(builder, "pair", params, with_rates=with_rates, orientation=orientation)
    assert alone.orientation_carried is None
    pair_orientation = OrientationAdmittanceSystems(builder, "pair_orientation", orientation,
                                                    carried=pair.orientation_carried)
    assert not builder.HasSubsystemNamed("pair_orientation/dynamics")
    for port, size, scale in (("position_reference", 15, 1.0), ("F_a", 3, 5.0)) + (
            (("F_a_derivatives", 6, 20.0),) if with_rates else ()):
        source = _signal(builder, rng, size, scale)
        for part in (alone, pair):
            builder.Connect(source, getattr(part, f"{port}_input"))
    reference, tau = _signal(builder, rng, 15, 0.2), _signal(builder, rng, 3, 0.5)
    for part in (alone_orientation, pair_orientation, leaf):
        builder.Connect(reference, part.attitude_reference_input)
    alone_orientation.connect_tau_a(tau)
    pair_orientation.connect_tau_a(tau)
    builder.Connect(tau, leaf.tau_a_input)
    pairs = _side_by_side(builder, [
        (alone.admittance_reference_output, pair.admittance_reference_output),
        (alone.deviation_output, pair.deviation_output),
        (alone_orientation.deviation_output, pair_orientation.deviation_output),
        (alone_orientation.admittance_attitude_reference_output, pair_orientation.admittance_attitude_reference_output),
        (leaf.admittance_attitude_reference_output, pair_orientation.admittance_attitude_reference_output)])
    assert np.abs(pairs[-1][1][0]).max() > 0.1 and np.abs(pairs[-1][2][0]).max() > 1e-3   # both moved
    for ticks in pairs:
        for expected, got in ticks:
            np.testing.assert_array_equal(got, expected)
    with pytest.raises(ValueError, match="orientation.period_s = 0.001 differs"):
        AdmittanceSystems(DiagramBuilder(), "bad", params,
                          orientation=OrientationAdmittanceParams(period_s=0.001))


@pytest.mark.parametrize("size", [3, 6])
def test_interaction_low_pass_systems_give_the_leaf_systems_outputs(size):
    params = InteractionLowPassParams(time_constant_s=0.05, damping_ratio=0.8, period_s=T)
    builder = DiagramBuilder()
    leaf = builder.AddSystem(InteractionLowPass(params, size=size))
    part = InteractionLowPassSystems(builder, "part", params, size=size)
    force = _signal(builder, np.random.default_rng(6), size, 5.0)
    builder.Connect(force, leaf.F_int_input)
    builder.Connect(force, part.F_int_input)
    pairs = _side_by_side(builder, [(leaf.F_a_output, part.F_a_output),
                                    (leaf.F_a_derivatives_output, part.F_a_derivatives_output)])
    assert np.abs(pairs[-1][0][0]).max() > 0.5
    for (F_leaf, F_part), (rates_leaf, rates_part) in pairs:
        np.testing.assert_array_equal(F_part, F_leaf)   # the same update, sums in the same order
        np.testing.assert_array_equal(rates_part[:size], rates_leaf[:size])
        np.testing.assert_allclose(rates_part[size:], rates_leaf[size:], rtol=1e-12, atol=1e-10)
    with pytest.raises(ValueError, match="size = 0"):
        InteractionLowPassSystems(DiagramBuilder(), "bad", params, size=0)


def test_a_loop_without_limits_wires_the_parts_and_with_limits_the_leaf_systems():
    from drake_hri import scenarios
    from drake_hri.station.scenario import BuildScenario
    for name, part in (("ch6_hri_fully_actuated", True), ("ch6_hri_fully_actuated_bounded", False)):
        _, handles = BuildScenario(scenarios.load(name))
        systems = handles.loops["hexarotor"].systems
        assert isinstance(systems["admittance"], AdmittanceSystems) == part
        assert isinstance(systems["orientation_admittance"], OrientationAdmittanceSystems) == part
        if part:  # the orientation admittance rides in the position admittance's LinearSystem
            assert systems["orientation_admittance"].deviation_output == systems["admittance"].orientation_carried[0]
            assert not any(s.get_name() == "hexarotor/orientation_admittance/dynamics"
                           for s in BuildScenario(scenarios.load(name))[0].GetSystems())
