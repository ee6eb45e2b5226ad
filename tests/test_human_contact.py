"""HumanContact, RingPush, ButtonPress: force profiles, application points, ground truth against Drake's
SpatialForce.Shift, the HIL button timeline, and bad input."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.tree import BodyIndex

from drake_hri.disturbances import ButtonPress, HumanContact, RingPush

L = 0.34


def make(pushes=(), presses=()):
    return HumanContact(BodyIndex(1), ring_radius_m=L, pushes=list(pushes), button_presses=list(presses))


def at(system, t, rpy=(0.0, 0.0, 0.0)):
    context = system.CreateDefaultContext()
    context.SetTime(t)
    x = np.zeros(12)
    x[3:6] = rpy
    system.x_input.FixValue(context, x)
    return context


def test_envelope_is_a_raised_cosine_ramp():
    push = RingPush(1.0, 2.0, angle_deg=0.0, inward_N=4.0, ramp_s=0.2)
    assert push.envelope(0.999) == 0.0 and push.envelope(2.0) == 0.0  # half-open window
    assert push.envelope(1.1) == pytest.approx(0.5)  # half way up the ramp: (1 - cos(pi/2)) / 2
    assert push.envelope(1.5) == 1.0
    assert push.envelope(1.95) == pytest.approx(0.5 * (1 - math.cos(math.pi * 0.25)))
    assert RingPush(0.0, 0.3, ramp_s=0.0).envelope(0.0) == 1.0  # a step


def test_force_and_point_on_the_ring():
    push = RingPush(0.0, 1.0, angle_deg=135.0, inward_N=2.0, tangential_N=0.5, vertical_N=-0.3, frame="B")
    a = math.radians(135.0)
    np.testing.assert_allclose(push.point_B(L), L * np.array([math.cos(a), math.sin(a), 0.0]))
    expected = (-2.0 * np.array([math.cos(a), math.sin(a), 0]) + 0.5 * np.array([-math.sin(a), math.cos(a), 0])
                + [0, 0, -0.3])
    np.testing.assert_allclose(push.force(0.5), expected, atol=1e-15)


def test_spatial_forces_and_ground_truth_match_drake_shift():
    rpy = (0.1, -0.2, 0.6)
    pushes = [RingPush(0.0, 1.0, angle_deg=30.0, inward_N=2.0, tangential_N=1.0, frame="B"),
              RingPush(0.0, 1.0, angle_deg=200.0, inward_N=1.0, vertical_N=0.5, frame="B")]
    system = make(pushes)
    context = at(system, 0.5, rpy)
    forces = system.spatial_forces_output.Eval(context)
    assert len(forces) == 2
    R_WB = RollPitchYaw(rpy).ToRotationMatrix()
    total = SpatialForce(np.zeros(3), np.zeros(3))
    for F, push in zip(forces, pushes):
        np.testing.assert_allclose(F.p_BoBq_B, push.point_B(L), atol=1e-15)
        np.testing.assert_allclose(F.F_Bq_W.translational(), R_WB.multiply(push.force(0.5)), atol=1e-14)
        # Shift the spatial force from the contact point Bq to the centre of mass Bo (vector Bq->Bo in W).
        total += F.F_Bq_W.Shift(-R_WB.multiply(F.p_BoBq_B))
    truth = system.wrench_true_output.Eval(context)
    np.testing.assert_allclose(truth[:3], total.translational(), atol=1e-14)
    np.testing.assert_allclose(truth[3:], R_WB.inverse().multiply(total.rotational()), atol=1e-14)
    # An inward radial push passes through the centre of mass: no torque.
    radial = make([RingPush(0.0, 1.0, angle_deg=30.0, inward_N=2.0, frame="B")])
    np.testing.assert_allclose(radial.wrench_true_output.Eval(at(radial, 0.5))[3:], 0.0, atol=1e-15)
    # Outside every window: nothing.
    assert system.spatial_forces_output.Eval(at(system, 1.0)) == []


def test_horizontal_push_ignores_tilt():
    # frame "H": a person pushing horizontally towards the vehicle's vertical axis; only yaw turns it.
    push = RingPush(0.0, 1.0, angle_deg=90.0, inward_N=2.0)
    system = make([push])
    rpy = (0.2, -0.15, 0.5)
    F = system.spatial_forces_output.Eval(at(system, 0.5, rpy))[0]
    Rz = RollPitchYaw(0.0, 0.0, rpy[2]).ToRotationMatrix()
    np.testing.assert_allclose(F.F_Bq_W.translational(), Rz.multiply([0.0, -2.0, 0.0]), atol=1e-14)
    np.testing.assert_allclose(F.p_BoBq_B, [0.0, L, 0.0], atol=1e-15)


def test_button_override_timeline():
    system = make(presses=[ButtonPress(1.0, 2.0, [4, 5]), ButtonPress(1.5, 3.0, [7])])
    np.testing.assert_array_equal(system.buttons_override_output.Eval(at(system, 0.5)), np.zeros(8))
    np.testing.assert_array_equal(system.buttons_override_output.Eval(at(system, 1.7)), [0, 0, 0, 1, 1, 0, 1, 0])
    np.testing.assert_array_equal(system.buttons_override_output.Eval(at(system, 2.0)), [0, 0, 0, 0, 0, 0, 1, 0])
    assert not system.HasDirectFeedthrough(0, system.buttons_override_output.get_index())  # time only
    # The same timeline as a zero-order-hold trajectory (the station's TrajectorySource), at every switch
    # time, between them and outside them; None without presses.
    trajectory = system.buttons_override_trajectory()
    for t in (-5.0, 0.5, 1.0, 1.2, 1.5, 1.7, 2.0, 2.5, 3.0, 10.0):
        np.testing.assert_array_equal(trajectory.value(t).ravel(), system.buttons_override_output.Eval(at(system, t)))
    pushing = make(pushes=[RingPush(1.0, 2.0)])
    assert pushing.buttons_override_trajectory() is None and pushing.pushes_ring and not system.pushes_ring
    assert system.presses_buttons and not pushing.presses_buttons


def test_presses_beyond_a_trajectorys_reach_are_the_ring_override_all_the_same():
    # A press ending near the largest float cannot be tabulated (its hold's last break overflows): no
    # trajectory, and the station wires the human's own override, so the press still holds the button.
    from drake_hri import scenarios
    from drake_hri.station import BuildScenario, Simulate
    assert make(presses=[ButtonPress(1.0, 1.0e308, [3])]).buttons_override_trajectory() is None
    scenario = scenarios.load("ch3_hil", overrides_yaml=(
        "{duration_s: 0.1, vehicles: {quadrotor: {disturbances: [!Press {t_start_s: 0.05, t_end_s: 1.0e+308, "
        "sensors: [3]}]}}}"))
    diagram, handles = BuildScenario(scenario)
    reads = {(s.get_name(), s.get_input_port(i).get_name()): (o.get_name(), o.get_output_port(j).get_name())
             for (s, i), (o, j) in diagram.connection_map().items()}
    assert reads[("quadrotor/ring", "buttons_override")] == ("quadrotor/human", "buttons_override")
    buttons = Simulate(scenario, diagram, handles, progress=False).logs["quadrotor/buttons"]
    np.testing.assert_array_equal(buttons.values[:, 2], (buttons.t >= 0.05).astype(float))
    assert (buttons.t >= 0.05).sum() >= 5 and not buttons.values[:, [0, 1, 3, 4, 5, 6, 7]].any()


def test_bad_input():
    with pytest.raises(ValueError, match="ramp_s"):
        RingPush(0.0, 0.2, ramp_s=0.15)
    with pytest.raises(ValueError, match="t_end_s > t_start_s"):
        RingPush(1.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        RingPush(0.0, 1.0, inward_N=float("nan"))
    with pytest.raises(ValueError, match="sensors"):
        ButtonPress(0.0, 1.0, [0])
    with pytest.raises(ValueError, match="frame"):
        RingPush(0.0, 1.0, frame="W")
    with pytest.raises(ValueError, match="8 sensors"):
        make(presses=[ButtonPress(0.0, 1.0, [9])])
    with pytest.raises(ValueError, match="ring_radius_m"):
        HumanContact(BodyIndex(1), ring_radius_m=0.0)


def test_ramped_pushes_reach_the_plant_scaled_by_their_envelopes():
    """Two overlapping ramped pushes (H and B) at the port: each force is envelope(t) times its full
    force, rotated by Drake's Rz(psi) or R_WB, at its ring point."""
    pushes = [RingPush(0.0, 2.0, angle_deg=60.0, inward_N=3.0, tangential_N=-1.0, ramp_s=0.4),
              RingPush(0.5, 1.5, angle_deg=250.0, inward_N=1.0, vertical_N=2.0, ramp_s=0.3, frame="B")]
    system = make(pushes)
    rpy = (-0.1, 0.25, 2.0)
    R = {"H": RollPitchYaw(0.0, 0.0, rpy[2]).ToRotationMatrix(), "B": RollPitchYaw(rpy).ToRotationMatrix()}
    for t in (0.1, 0.6, 1.0, 1.4, 1.9):
        forces = system.spatial_forces_output.Eval(at(system, t, rpy))
        active = [p for p in pushes if p.t_start_s <= t < p.t_end_s]
        assert len(forces) == len(active)
        for F, push in zip(forces, active):
            a = math.radians(push.angle_deg)
            full = (-push.inward_N * np.array([math.cos(a), math.sin(a), 0.0])
                    + push.tangential_N * np.array([-math.sin(a), math.cos(a), 0.0]) + [0.0, 0.0, push.vertical_N])
            np.testing.assert_allclose(F.F_Bq_W.translational(), R[push.frame].multiply(push.envelope(t) * full),
                                       rtol=1e-13, atol=1e-14)
            np.testing.assert_allclose(F.p_BoBq_B, L * np.array([math.cos(a), math.sin(a), 0.0]), atol=1e-15)


def test_sources_reading_the_plant_state_give_the_outputs_of_the_thesis_state():
    """``plant_state=True``: the input is the free body's plant state (13), converted as the state adapter
    converts it, so every output is the same number as with the adapter's x (12) on the input."""
    from drake_hri.disturbances import ExternalWrenchSchedule, WindGust, WindGustConfig, WrenchStep
    from drake_hri.plant import plant_state_from_thesis_state, thesis_state_from_plant_state
    x = thesis_state_from_plant_state(plant_state_from_thesis_state(
        np.array([0.3, -0.2, 1.1, 0.2, -0.15, 0.9, 0.4, 0.1, -0.3, 0.5, -0.2, 0.1])))
    pushes = [RingPush(1.0, 3.0, angle_deg=30.0, inward_N=4.0, ramp_s=0.5),
              RingPush(1.5, 2.5, angle_deg=200.0, tangential_N=1.0, frame="B")]
    steps = [WrenchStep(t_start_s=1.0, force_N=[0.5, -1.0, 0.2], frame="H", point_B_m=[0.1, 0.0, -0.05])]
    gust = WindGustConfig(t_start_s=0.0, min_force_N=[0.0, 0.0, 0.0], max_force_N=[1.0, 1.0, 1.0], frame="B", seed=3)
    makers = (lambda **k: HumanContact(BodyIndex(1), ring_radius_m=L, pushes=pushes, **k),
              lambda **k: ExternalWrenchSchedule(BodyIndex(1), steps, **k),
              lambda **k: WindGust(BodyIndex(1), gust, **k))
    for make_source in makers:
        outputs = []
        for plant_state, value in ((False, x), (True, plant_state_from_thesis_state(x))):
            source = make_source(plant_state=plant_state)
            assert source.x_input.get_name() == ("plant_state" if plant_state else "x")
            assert source.x_input.size() == value.size
            context = source.CreateDefaultContext()
            context.SetTime(1.7)
            source.x_input.FixValue(context, value)
            forces = source.spatial_forces_output.Eval(context)
            outputs.append([source.wrench_true_output.Eval(context), source.generalized_force_output.Eval(context),
                            *[np.concatenate([F.p_BoBq_B, F.F_Bq_W.get_coeffs()]) for F in forces]])
        assert len(outputs[0]) == len(outputs[1]) > 2
        for a, b in zip(*outputs):
            np.testing.assert_array_equal(a, b)
