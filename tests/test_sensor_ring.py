"""SensorRing and ContactSensorLayout (sec 3.2.3, 3.4, (3.5)): geometry of sec 3.4, lever-rule loads, 1-bit
activation from the force actually applied, the HIL override, and bad input."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import BodyIndex

from drake_hri.sensors import ContactSensorLayout, SensorRing

L = 0.34


def ring_force(angle_deg, F_B, *, yaw=0.0, radius=L):
    """An ExternallyAppliedSpatialForce at the ring point at angle_deg with force F_B (in B) for a vehicle
    at the given yaw (level)."""
    a = math.radians(angle_deg)
    F = ExternallyAppliedSpatialForce()
    F.body_index = BodyIndex(1)
    F.p_BoBq_B = radius * np.array([math.cos(a), math.sin(a), 0.0])
    F.F_Bq_W = SpatialForce(tau=np.zeros(3), f=RollPitchYaw(0, 0, yaw).ToRotationMatrix().multiply(F_B))
    return F


def inward(angle_deg, magnitude):
    a = math.radians(angle_deg)
    return -magnitude * np.array([math.cos(a), math.sin(a), 0.0])


def evaluate(ring, forces, *, yaw=0.0, override=None):
    context = ring.CreateDefaultContext()
    x = np.zeros(12)
    x[5] = yaw
    ring.x_input.FixValue(context, x)
    ring.contact_forces_input.FixValue(context, forces)
    if override is not None:
        ring.buttons_override_input.FixValue(context, override)
    return ring.buttons_output.Eval(context), ring.button_loads_output.Eval(context)


@pytest.fixture(scope="module")
def ring():
    return SensorRing(ContactSensorLayout.ring(radius_m=L, activation_threshold_N=0.1))


def test_layout_matches_sec_3_4():
    layout = ContactSensorLayout.ring(radius_m=L)
    for i in range(1, 9):
        Rz = RollPitchYaw(0, 0, math.pi * (i - 1) / 4).ToRotationMatrix()
        np.testing.assert_allclose(layout.positions[i - 1], Rz.multiply([L, 0, 0]), atol=1e-15)
        np.testing.assert_allclose(layout.normals[i - 1], -Rz.multiply([1.0, 0, 0]), atol=1e-15)
    # The thesis' directions: s3 points along -Y, s5 along +X, s7 along +Y (sec 3.7).
    np.testing.assert_allclose(layout.normals[2], [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(layout.normals[4], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(layout.normals[6], [0, 1, 0], atol=1e-15)


def test_ports_and_feedthrough(ring):
    assert [ring.get_input_port(i).get_name() for i in range(ring.num_input_ports())] == \
        ["x", "contact_forces", "buttons_override"]
    assert ring.buttons_output.size() == 8 and ring.button_loads_output.size() == 8
    assert ring.HasDirectFeedthrough(1, 0)  # stateless: the estimator samples it


def test_push_at_a_button_loads_only_that_button(ring):
    buttons, loads = evaluate(ring, [ring_force(90.0, inward(90.0, 2.0))])
    np.testing.assert_allclose(loads, [0, 0, 2.0, 0, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_array_equal(buttons, [0, 0, 1, 0, 0, 0, 0, 0])


def test_push_between_buttons_obeys_the_lever_rule(ring):
    # 150 deg is one third of the way from s4 (135 deg) to s5 (180 deg): moments about each support give
    # s4 2/3 and s5 1/3 of the inward load.
    _, loads = evaluate(ring, [ring_force(150.0, inward(150.0, 3.0))])
    np.testing.assert_allclose(loads, [0, 0, 0, 2.0, 1.0, 0, 0, 0], atol=1e-12)
    # Half way activates both (sec 3.4), across the 0/360 deg seam too.
    buttons, loads = evaluate(ring, [ring_force(337.5, inward(337.5, 1.0))])
    np.testing.assert_allclose(loads, [0.5, 0, 0, 0, 0, 0, 0, 0.5], atol=1e-12)
    np.testing.assert_array_equal(buttons, [1, 0, 0, 0, 0, 0, 0, 1])


def test_only_the_inward_component_counts(ring):
    tangential = np.array([-math.sin(math.radians(45.0)), math.cos(math.radians(45.0)), 0.0])
    for force in (-inward(45.0, 3.0), 3.0 * tangential, np.array([0.0, 0.0, 3.0])):
        buttons, loads = evaluate(ring, [ring_force(45.0, force)])
        assert not buttons.any() and not loads.any()
    # An oblique push: only its inward projection (2 N) is carried.
    _, loads = evaluate(ring, [ring_force(45.0, inward(45.0, 2.0) + 5.0 * tangential)])
    np.testing.assert_allclose(loads[1], 2.0, atol=1e-12)


def test_threshold_and_several_contacts(ring):
    soft = [ring_force(0.0, inward(0.0, 0.05))]
    assert not evaluate(ring, soft)[0].any()  # below F_sa = 0.1 N
    # Two soft pushes on the same button add up above the threshold.
    buttons, loads = evaluate(ring, soft * 3)
    np.testing.assert_allclose(loads[0], 0.15)
    assert buttons[0] == 1.0
    # A force somewhere else than the ring (e.g. at the centre of mass) is not sensed.
    F = ring_force(0.0, inward(0.0, 5.0))
    F.p_BoBq_B = np.zeros(3)
    assert not evaluate(ring, [F])[1].any()


def test_forces_are_read_in_the_body_frame(ring):
    # A yawed vehicle: the W force of an inward push at s3 is rotated, the button reading is not.
    buttons, loads = evaluate(ring, [ring_force(90.0, inward(90.0, 2.0), yaw=0.7)], yaw=0.7)
    np.testing.assert_allclose(loads[2], 2.0, atol=1e-12)
    assert buttons[2] == 1.0


def test_forces_in_w_at_a_tilted_attitude_load_the_buttons_as_the_same_forces_in_b(ring):
    # Nine contacts (more than the port's first buffers hold) on a rolled, pitched and yawed vehicle: the
    # port rotates their W forces into B itself; button_loads gets them rotated by Drake's RollPitchYaw.
    rpy = np.array([0.3, -0.2, 1.1])
    R_WB = RollPitchYaw(rpy).ToRotationMatrix()
    contacts_B = []
    for k, angle in enumerate(range(5, 365, 40)):
        a = math.radians(angle)
        contacts_B.append((L * np.array([math.cos(a), math.sin(a), 0.0]),
                           inward(angle, 1.0 + 0.3 * k) + np.array([0.1, -0.2, 0.3])))
    forces = []
    for p_B, f_B in contacts_B:
        F = ExternallyAppliedSpatialForce()
        F.body_index = BodyIndex(1)
        F.p_BoBq_B = p_B
        F.F_Bq_W = SpatialForce(tau=np.zeros(3), f=R_WB.multiply(f_B))
        forces.append(F)
    context = ring.CreateDefaultContext()
    x = np.zeros(12)
    x[3:6] = rpy
    ring.x_input.FixValue(context, x)
    ring.contact_forces_input.FixValue(context, forces)
    loads = ring.button_loads_output.Eval(context)
    assert np.all(loads > 0.5)
    np.testing.assert_allclose(loads, ring.button_loads(contacts_B), rtol=1e-13, atol=1e-13)


def test_override_presses_without_force(ring):
    override = np.zeros(8)
    override[6] = 1.0
    buttons, loads = evaluate(ring, [], override=override)
    np.testing.assert_array_equal(buttons, override)
    assert not loads.any()


def test_bad_input():
    with pytest.raises(ValueError, match="activation_threshold_N"):
        ContactSensorLayout.ring(activation_threshold_N=0.0)
    with pytest.raises(ValueError, match="activation_threshold_N"):
        ContactSensorLayout.ring(activation_threshold_N=-1.0)
    with pytest.raises(ValueError, match="num_sensors"):
        ContactSensorLayout.ring(num_sensors=0)
    with pytest.raises(ValueError, match="at least 1"):
        ContactSensorLayout(positions_B_m=(), normals_B=())
    with pytest.raises(ValueError, match="unit vector"):
        ContactSensorLayout(positions_B_m=((L, 0, 0),), normals_B=((-2.0, 0, 0),))
    off_plane = ContactSensorLayout(positions_B_m=((L, 0, 0), (0, L, 0.05)),
                                    normals_B=((-1, 0, 0), (0, -1, 0)))
    with pytest.raises(ValueError, match=r"positions_B_m\[1\].*off the ring plane"):
        SensorRing(off_plane)
    off_radius = ContactSensorLayout(positions_B_m=((L, 0, 0), (0, 2 * L, 0)),
                                     normals_B=((-1, 0, 0), (0, -1, 0)))
    with pytest.raises(ValueError, match="radius"):
        SensorRing(off_radius)
    outward = ContactSensorLayout(positions_B_m=((L, 0, 0),), normals_B=((1, 0, 0),))
    with pytest.raises(ValueError, match="inward radial normal"):
        SensorRing(outward)
