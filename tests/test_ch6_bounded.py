"""Chapter 6 beyond the thesis: the sec 6.4.1 / 6.4.2 timelines flown with the rotor bounds enforced.

``ch6_hri_fully_actuated_bounded`` and ``ch6_fully_vs_underactuated_bounded`` use the wrench-set limited
admittances; ``ch6_hri_fully_actuated_bounded_unlimited`` is their negative control (the thesis'
admittances, same bounds and allocation). All three run as ch6.yaml defines them, on two processes.

What a step push allows. The admittance is driven by the observer's estimate, a first-order lag of the
push; at the onset of a step the rotors must resist the part not yet estimated, ``F - F_hat = F
exp(-K_h t)``, whatever the reference. For the 7.1 N push of sec 6.4.1 that is more than the hexarotor
can produce in that direction (tested below from its allocation), so the requested commands leave the
rotor box after each force onset, and only then: the checks are on the commands sent to the rotors, on
the requests once the observer has converged, and on the tracking whenever the requests are inside.
"""

import concurrent.futures
import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw

from drake_hri import scenarios
from drake_hri.params import MultirotorParams
from drake_hri.wrench_set import RotorWrenchSet

K = 5.0  # observer gain K_h (1/s)
NAMES = ("ch6_hri_fully_actuated_bounded", "ch6_fully_vs_underactuated_bounded",
         "ch6_hri_fully_actuated_bounded_unlimited")


def _metrics(name):
    return scenarios.run(name).metrics


@pytest.fixture(scope="module")
def runs():
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        return dict(zip(NAMES, pool.map(_metrics, NAMES)))


def _loop(name, vehicle="hexarotor"):
    return scenarios.load(name).vehicles[vehicle]


def test_the_bounded_scenarios_are_the_thesis_timelines_with_the_bounds():
    for bounded, thesis in (("ch6_hri_fully_actuated_bounded", "ch6_hri_fully_actuated"),
                            ("ch6_fully_vs_underactuated_bounded", "ch6_fully_vs_underactuated"),
                            ("ch6_hri_fully_actuated_bounded_unlimited", "ch6_hri_fully_actuated")):
        a, b = scenarios.load(bounded), scenarios.load(thesis)
        assert a.duration_s == b.duration_s and list(a.vehicles) == list(b.vehicles)
        for vehicle in b.vehicles:
            la, lb = a.vehicles[vehicle], b.vehicles[vehicle]
            assert not la.vehicle.lift_rotor_bounds and lb.vehicle.lift_rotor_bounds
            for field in ("reference", "disturbances", "observer", "admittance", "orientation_admittance",
                          "controller", "measurement"):
                assert getattr(la, field) == getattr(lb, field), (bounded, vehicle, field)
    assert _loop(NAMES[0]).admittance_limit is not None and _loop(NAMES[2]).admittance_limit is None


def test_the_push_onset_exceeds_what_the_rotors_can_resist():
    """Why requests leave the box at each force onset: resisting the whole unestimated push at the hover
    attitude of sec 6.4.1 needs a rotor command below u_min = 0."""
    loop = _loop(NAMES[0])
    hexa = MultirotorParams.preset(loop.vehicle.name)   # its own rotor bounds, as flown here
    step = loop.wrench_steps()[0]
    R = RollPitchYaw(loop.reference.rpys_rad[-1]).ToRotationMatrix().matrix()
    need_W = np.array([0.0, 0.0, hexa.weight_N]) - R @ np.asarray(step.force_N)   # f_W = m g e3 - F
    box = RotorWrenchSet(hexa, margin=0.0)
    assert not box.contains(np.concatenate([R.T @ need_W, np.zeros(3)]))
    assert box.contains(np.concatenate([R.T @ [0.0, 0.0, hexa.weight_N], np.zeros(3)]))  # hover is inside


def test_commands_sent_to_the_rotors_stay_in_their_bounds(runs):
    for name, prefixes in ((NAMES[0], ("",)), (NAMES[1], ("hexarotor_", "quadrotor_"))):
        for p in prefixes:
            m = runs[name]
            assert m[f"{p}flown_rotor_command_min"] >= 0.0
            assert m[f"{p}flown_rotor_command_max_over_u_max"] <= 1.0 + 1e-12


def test_requests_stay_in_the_bounds_once_the_estimate_has_converged(runs):
    """Requests outside the box only in the 1.5 s after a force onset (the observer's 0.6 s to 95 % plus
    the controller's recovery), never during the torque-only window; the quadrotor, whose thrust-tilt set
    keeps its push inside, never."""
    m = runs[NAMES[0]]
    for w in ("force", "both"):
        assert m[f"{w}_outside_bounds_last_s"] <= 1.5, w
    assert m["torque_outside_bounds_s"] == 0.0
    assert m["outside_physical_bounds_fraction"] < 0.1
    c = runs[NAMES[1]]
    assert c["hexarotor_force_outside_bounds_last_s"] <= 1.5
    assert c["quadrotor_rotor_command_min"] >= 0.0 and c["quadrotor_rotor_command_max_over_u_max"] <= 1.0


def test_observer_still_converges_as_a_first_order_lag(runs):
    m = runs[NAMES[0]]
    for w in ("force", "torque"):
        assert abs(m[f"{w}_estimate_t95_s"] - math.log(20.0) / K) <= 0.05, w
        assert m[f"{w}_estimate_rel_error_after_1s"] <= 0.01, w


def test_limited_reference_is_tracked_whenever_the_requests_are_inside(runs):
    m = runs[NAMES[0]]
    assert m["max_position_error_within_bounds_m"] < 0.02
    assert m["max_orientation_error_within_bounds_rad"] < 0.03
    assert m["max_orientation_error_rad"] < 0.03          # the attitude is held through the onsets too
    assert m["torque_max_position_error_m"] < 0.02


def test_the_reference_still_yields_to_the_push_and_turns_with_the_torque(runs):
    m = runs[NAMES[0]]
    assert m["force_delta_p_ref_m"] > 0.5
    assert m["force_displacement_force_cosine"] > 0.99
    assert m["torque_delta_theta_ref_rad"] > 0.1
    assert m["force_delta_theta_ref_rad"] < 1e-9


def test_hexarotor_keeps_its_attitude_under_the_bounds(runs):
    c = runs[NAMES[1]]
    assert c["hexarotor_max_tilt_change_rad"] < 1e-3
    assert c["hexarotor_force_delta_p_ref_m"] > 0.5 and c["quadrotor_force_delta_p_ref_m"] > 0.5


def test_negative_control_saturates_and_loses_the_reference(runs):
    """The thesis' admittance with the bounds enforced needs more than the rotors make for most of the run
    and the vehicle leaves its reference by metres, where the limited one stays within centimetres."""
    bad, good = runs[NAMES[2]], runs[NAMES[0]]
    assert bad["outside_physical_bounds_fraction"] > 0.5
    assert bad["force_max_position_error_after_1s_m"] > 1.0
    assert good["force_max_position_error_after_1s_m"] < 0.05 * bad["force_max_position_error_after_1s_m"]
