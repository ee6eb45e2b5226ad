"""Chapter 3 experiments (sec 3.7, 3.8.1, 3.8.2): the scenarios of scenarios/ch3.yaml as they are, against
the thesis' own numbers: HIL interaction forces [0, -2, 0], [2, -2, 0], [2, 0, 0], [2, -2, 0] N and a small
activation force with s7 (Fig. 3.6); S = 0.1 takes more than a lap, S = 0.5 "a small bump"."""

import math

import numpy as np
import pytest

from drake_hri.params import MultirotorParams

PARAMS = MultirotorParams.thesis_table_3_1()
F_SA = 0.1  # ring.activation_threshold_N of scenarios/ch3.yaml
T = 0.008


@pytest.fixture(scope="module")
def hil(catalogue_run):
    return catalogue_run("ch3_hil")


# Fig. 3.6 / sec 3.7: the interaction force the thesis reports with each button held.
HIL_EXPECTED_INT = {"s3": [0.0, -2.0, 0.0], "s4": [2.0, -2.0, 0.0], "s5": [2.0, 0.0, 0.0],
                    "s4s5": [2.0, -2.0, 0.0]}


def window_mean(m, window, key, frame=""):
    return np.array([m[f"hil_{window}_{key}{frame}_{a}_N"] for a in "xyz"])


def test_hil_no_button_all_disturbance(hil):
    m = hil.metrics
    np.testing.assert_allclose(window_mean(m, "none", "F_dis"), [2.0, -2.0, 0.0], atol=0.15)
    np.testing.assert_array_equal(window_mean(m, "none", "F_int"), 0.0)
    assert m["solver_failures"] == 0


@pytest.mark.parametrize("window", sorted(HIL_EXPECTED_INT))
def test_hil_interaction_force_per_window(hil, window):
    m = hil.metrics
    expected = np.array(HIL_EXPECTED_INT[window])
    # In H, the frame the thesis reports (F_int = sum J_Hi F_int_i^B), every component within 0.15 N.
    F_H = window_mean(m, window, "F_int")
    np.testing.assert_allclose(F_H, expected, atol=0.15)
    # Split consistency: interaction + disturbance is the external force.
    np.testing.assert_allclose(F_H + window_mean(m, window, "F_dis"), [2.0, -2.0, 0.0], atol=0.05)


def test_hil_s7_only_activation_force(hil):
    m = hil.metrics
    # s7 faces +Y against a -Y force: the bound f >= F_sa is active (interaction = F_sa along +Y) and the
    # disturbance carries the external force (less that F_sa, which it must cancel).
    np.testing.assert_allclose(window_mean(m, "s7", "F_int"), [0.0, F_SA, 0.0], atol=0.02)
    np.testing.assert_allclose(window_mean(m, "s7", "F_dis"), [2.0, -2.0, 0.0], atol=0.15)


def test_hil_impacts_switch_the_split(hil):
    i = hil.logs["quadrotor/wrench_int_H"]
    # During each 0.2 s impact on s3 (60, 63, ..., 72 s) the estimated interaction jumps to the s3 split.
    for t in (60.1, 63.1, 66.1, 69.1, 72.1):
        assert i.at(t)[1] < -1.5
        assert abs(i.at(t + 0.5)[1]) < 1e-9  # and back to zero after it


@pytest.fixture(scope="module")
def push_hover(catalogue_run):
    result = catalogue_run("ch3_push_hover")
    return result, result.scenario.vehicles["quadrotor"].pushes()


def test_push_moves_the_vehicle_along_each_push_and_it_stays(push_hover):
    result, _ = push_hover
    m = result.metrics
    for k in range(1, 7):  # continuous at s2 and s6, impacts at s5 and s3, continuous at s4, s4 + s6
        assert m[f"push{k}_displacement_along_m"] > 0.1
        assert m[f"push{k}_displacement_across_m"] < 0.2 * m[f"push{k}_displacement_along_m"]
        # S = 0: after the push the admittance velocity decays with M / D = 1.5 s; 8 s later what is left
        # to coast is below v_max (M/D) exp(-8 D/M) < 2 m/s * 1.5 s * 0.005 = 1.5 cm.
        assert m[f"push{k}_drift_after_m"] < 0.05
    assert m["solver_failures"] == 0


def test_push_commands_stay_continuous(push_hover):
    result, pushes = push_hover
    m = result.metrics
    U = max(math.hypot(p.inward_N, p.tangential_N) for p in pushes)  # largest push [N]
    M, D, tau = 1.5, 1.0, 0.35
    # pddot_a = (F_a - D edot - S e)/M: the critically damped filter's slope is at most 2 U / (e tau) for
    # |F_int| <= U (integral of |h'|), and |eddot| <= U / M, so per period |dpddot_a| <= T (2U/(e tau) + D U/M)/M.
    assert m["max_step_pddot_a_mps2"] <= T * (2 * U / (math.e * tau) + D * U / M) / M
    # Away from button changes the commanded tilt moves smoothly: < 0.02 rad per 8 ms (2.5 rad/s).
    assert m["max_step_rpy_d_rad_elsewhere"] < 0.02
    # At a button change the disturbance feedforward switches by at most the estimated external force,
    # itself at most U (the observer (2.20) is a unit-gain first-order filter), tilting F_c by at most
    # asin(U / (m g - U)).
    assert m["max_step_rpy_d_rad_at_button_change"] <= math.asin(U / (PARAMS.weight_N - U)) + 0.02


@pytest.fixture(scope="module")
def circle(catalogue_run):
    return catalogue_run("ch3_circle_stiffness")


def test_circle_stiffness(circle):
    m = circle.metrics
    # S = 0: the circle stays displaced (by meters for a 2 N, 2 s push with D = 1).
    assert m["offset_after_push_m_S0"] > 0.5
    # S = 0.5 is back on the original circle within 5 cm well before S = 0.1 is.
    assert m["offset_after_push_m_S0_5"] < 0.05
    assert m["return_time_s_S0_5"] < 20.0
    assert m["offset_after_push_m_S0_1"] > 0.05
    assert m["return_time_s_S0_1"] > 1.5 * m["return_time_s_S0_5"]
    # The thesis saw more than one lap (3 m diameter at 0.3 m/s: 31.4 s) before S = 0.1 was back.
    assert m["return_time_s_S0_1"] > math.pi * 3.0 / 0.3
    for tag in ("S0", "S0_1", "S0_5"):
        assert m[f"solver_failures_{tag}"] == 0


def test_meshcat_overlay_draws_buttons_and_force():
    from drake_hri.sensors import ContactSensorLayout
    from drake_hri.viz import InteractionOverlay, StartMeshcat

    meshcat = StartMeshcat()
    overlay = InteractionOverlay(meshcat, ContactSensorLayout.ring())
    context = overlay.CreateDefaultContext()
    x = np.zeros(12)
    x[2] = 1.0
    overlay.x_input.FixValue(context, x)
    overlay.buttons_input.FixValue(context, np.eye(8)[2])
    overlay.F_int_input.FixValue(context, [0.0, -2.0, 0.0])
    overlay.ForcedPublish(context)
    assert all(meshcat.HasPath(f"/drake/ch3_overlay/body/s{i}") for i in range(1, 9))
    assert meshcat.HasPath("/drake/ch3_overlay/force/shaft")


def test_hil_separation_errors_against_the_applied_forces(hil):
    """The presses carry no force of their own (HIL): the true interaction is 0 and the true disturbance is
    the wind, so with a button held the split's interaction error is the force it assigns to the human, and
    (the two parts summing to the observed wind) its disturbance error is the same amount."""
    m = hil.metrics
    assert m["hil_none_F_int_error_N"] == 0.0
    assert m["hil_none_F_dis_error_N"] < 0.01  # the observer has converged to the 2.83 N wind
    for window in HIL_EXPECTED_INT:
        F_int = np.linalg.norm(window_mean(m, window, "F_int"))
        assert m[f"hil_{window}_F_int_error_N"] == pytest.approx(F_int, abs=1e-9)
        assert m[f"hil_{window}_F_dis_error_N"] == pytest.approx(F_int, abs=0.05)
