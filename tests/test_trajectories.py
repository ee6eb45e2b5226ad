"""Tests for drake_hri.trajectories: derivatives against finite differences, attitudes against Drake's
rotations, rest-to-rest limits, ports (the C++ sources and the compiled kernel against the reference)."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource

from drake_hri import trajectories as tr
from drake_hri.so3 import vee

G = 9.81
# Central differences, h = 1e-4: truncation h^2/6 |f'''| <= 1e-8 * 40 for the signals below (|5th
# derivative| <= 40), rounding eps |f| / h ~ 1e-11: 1e-6 is a safe absolute bound.
FD_STEP = 1e-4
FD_TOL = 1e-6
# Peak locations of the rest-to-rest polynomial, derived by hand: s'(tau) = 630 tau^4 (1 - tau)^4 peaks at
# tau = 1/2; s''(tau) = -5040 u (1/4 - u^2)^3 with u = tau - 1/2 peaks where 1/4 - u^2 = 6 u^2, u^2 = 1/28.
TAU_PEAK_VELOCITY = 0.5
TAU_PEAK_ACCELERATION = 0.5 - 1.0 / np.sqrt(28.0)
THESIS_2_5_3_POINTS = [[0, 0, 1], [2, 0, 2], [2, 2, 1], [0, 2, 2], [0, 0, 1]]


class _UncompiledReference(tr.Reference):
    """A Reference defined in Python only (as design.RollPitchSinusoidReference): no kernel to publish."""

    def position(self, t):
        return np.zeros((5, 3))

    def euler_angles(self, t):
        return np.zeros((3, 3))


def _rx(a):
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def _ry(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _rz(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def _references():
    """One instance of every reference type, both Euler orders, ramps on and off."""
    return {
        "hover": tr.HoverReference([0.5, -1.0, 2.0], yaw=0.4, roll=0.1, pitch=-0.2),
        "waypoints_2_5_3": tr.WaypointReference(THESIS_2_5_3_POINTS, yaws=[0, 0.5, 1.0, 0.5, 0.0], v_max=0.8,
                                                a_max=0.6, rpy_rate_max=0.3, rpy_accel_max=0.2, dwell=1.0,
                                                start_time=2.0),
        "waypoints_5_5_1_xyz": tr.WaypointReference.thesis_sec_5_5_1(start_time=1.0),
        "waypoints_5_5_2_zyx": tr.WaypointReference.thesis_sec_5_5_2(),
        "waypoints_xyz_large": tr.WaypointReference([[0, 0, 0], [1, 1, 0]], rpys=[[0.2, -0.3, 0.1], [-0.5, 0.6, 1.2]],
                                                    v_max=1.0, a_max=1.0, rpy_rate_max=1.0, rpy_accel_max=2.0,
                                                    euler_order="XYZ"),
        "sinusoid": tr.SinusoidReference([1.0, 0.8, 0.2], [1.5, 1.0, 2.0], [0.0, np.pi / 2, 0.3], [0, 0, 1.5]),
        "sinusoid_ramped": tr.SinusoidReference([1.0, 0.8, 0.0], [1.5, 1.0, 0.0], offset=[0, 0, 1.0],
                                                yaw_amplitude=0.3, yaw_frequency=0.5, yaw_offset=0.1,
                                                ramp_time=3.0, start_time=1.0),
        "circle": tr.CircleReference([1, 2, 1], 1.5, 0.3, phase=0.4, yaw=0.2),
        "circle_ramped_cw": tr.CircleReference([0, 0, 1], 1.0, 0.8, clockwise=True, ramp_time=2.0, start_time=0.5),
    }


def _sample_times(reference, rng, n=12):
    end = getattr(reference, "end_time", 8.0)
    return rng.uniform(0.0, end + 1.0, size=n)


def _fd(f, t):
    return (f(t + FD_STEP) - f(t - FD_STEP)) / (2 * FD_STEP)


@pytest.mark.parametrize("name", list(_references()))
def test_position_derivatives_match_finite_differences(name):
    reference = _references()[name]
    rng = np.random.default_rng(10)
    for t in _sample_times(reference, rng):
        rows = reference.position(t)
        assert rows.shape == (5, 3)
        for k in range(1, 5):
            np.testing.assert_allclose(rows[k], _fd(lambda s: reference.position(s)[k - 1], t), atol=FD_TOL,
                                       err_msg=f"{name}: derivative {k} at t={t}")


@pytest.mark.parametrize("name", list(_references()))
def test_attitude_rates_and_angular_velocity_match_finite_differences(name):
    """rpy rates by FD; w_d = vee(R_d^T dR_d/dt) by FD of R_d(t); wdot_d by FD of w_d; R_d from the vector."""
    reference = _references()[name]
    rng = np.random.default_rng(11)
    for t in _sample_times(reference, rng):
        att = reference.attitude(t)
        assert att.shape == (5, 3)
        R_d = reference.rotation(t).matrix()
        np.testing.assert_allclose(tr.attitude_reference_to_rotation(att.reshape(-1)).matrix(), R_d, atol=1e-12)
        for k in (1, 2):
            np.testing.assert_allclose(att[k], _fd(lambda s: reference.attitude(s)[k - 1], t), atol=FD_TOL,
                                       err_msg=f"{name}: rpy derivative {k} at t={t}")
        R_dot = _fd(lambda s: reference.rotation(s).matrix(), t)
        S = R_d.T @ R_dot
        np.testing.assert_allclose(att[3], vee(0.5 * (S - S.T)), atol=FD_TOL, err_msg=f"{name}: w_d at t={t}")
        np.testing.assert_allclose(att[4], _fd(lambda s: reference.attitude(s)[3], t), atol=FD_TOL,
                                   err_msg=f"{name}: wdot_d at t={t}")


def test_smooth_step_boundary_values_and_peaks():
    """s(0) = 0, s(1) = 1, derivatives 1..4 vanish at both ends; peaks equal the closed-form constants."""
    # s = 126 tau^5 + O(tau^6), so |s^(k)(eps)| <= 126 * 5! / (5-k)! eps^(5-k) (1 + O(eps)) -> 0 as eps -> 0,
    # and the same at tau = 1 by the symmetry s(tau) = 1 - s(1 - tau). Evaluating the degree-9 polynomial
    # (coefficients ~ 1e3..1e5 after differentiation) near tau = 1 cancels to ~1e-11 absolute.
    for eps in (1e-3, 1e-5):
        bound = np.array([126 * 120 / np.prod(np.arange(1, 6 - k)) * eps ** (5 - k) for k in range(5)]) + 1e-11
        start, end = tr.smooth_step(eps, 1.0), tr.smooth_step(1.0 - eps, 1.0)
        assert np.all(np.abs(start) <= 1.01 * bound)
        assert np.all(np.abs(end - [1, 0, 0, 0, 0]) <= 1.01 * bound)
    grid = np.linspace(0.0, 1.0, 20001)
    values = np.array([tr.smooth_step(t, 1.0) for t in grid])
    assert np.all(np.diff(values[:, 0]) >= -1e-12)  # monotone up to rounding: no overshoot of the waypoints
    assert np.max(values[:, 1]) <= tr.PEAK_VELOCITY * (1 + 1e-12)
    assert np.max(np.abs(values[:, 2])) <= tr.PEAK_ACCELERATION * (1 + 1e-12)
    assert tr.smooth_step(TAU_PEAK_VELOCITY, 1.0)[1] == pytest.approx(630 / 256, rel=1e-14)
    assert abs(tr.smooth_step(TAU_PEAK_ACCELERATION, 1.0)[2]) == pytest.approx(tr.PEAK_ACCELERATION, rel=1e-12)
    # Symmetry s(tau) + s(1 - tau) = 1 gives integral_0^1 s = 1/2 (used by the circle ramp).
    assert np.trapezoid(values[:, 0], grid) == pytest.approx(0.5, abs=1e-9)


def _segment_peaks(reference, i):
    """(peak |pdot|, peak |pddot|, peak max_k |q_dot_k|, peak max_k |q_ddot_k|) of segment i, at the analytic
    peak instants, and the same maxima over a dense grid of the segment."""
    t0, T = reference.segment_start_times[i], reference.segment_durations[i]
    at = {}
    for label, tau in (("v", TAU_PEAK_VELOCITY), ("a", TAU_PEAK_ACCELERATION)):
        t = t0 + tau * T
        at[label] = (reference.position(t), reference.euler_angles(t))
    analytic = (np.linalg.norm(at["v"][0][1]), np.linalg.norm(at["a"][0][2]),
                np.max(np.abs(at["v"][1][1])), np.max(np.abs(at["a"][1][2])))
    grid = [(reference.position(t), reference.euler_angles(t)) for t in np.linspace(t0, t0 + T, 801)]
    dense = (max(np.linalg.norm(p[1]) for p, _ in grid), max(np.linalg.norm(p[2]) for p, _ in grid),
             max(np.max(np.abs(q[1])) for _, q in grid), max(np.max(np.abs(q[2])) for _, q in grid))
    return np.array(analytic), np.array(dense)


@pytest.mark.parametrize("reference, binding", [
    (tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=0.5, a_max=1.0), "v_max"),
    (tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=2.0, a_max=0.2), "a_max"),
    (tr.WaypointReference.thesis_sec_5_5_1(), "rpy_accel_max"),
    (tr.WaypointReference([[0, 0, 0], [0, 0, 0]], rpys=[[0, 0, 0], [0.1, 0, 2.0]], rpy_rate_max=0.1,
                          rpy_accel_max=1.0), "rpy_rate_max"),
    (tr.WaypointReference.thesis_sec_5_5_2(), None),
])
def test_rest_to_rest_peaks_equal_the_binding_limit(reference, binding):
    names = ("v_max", "a_max", "rpy_rate_max", "rpy_accel_max")
    limits = np.array([getattr(reference, name) or np.inf for name in names])
    for i in range(len(reference.segment_durations)):
        analytic, dense = _segment_peaks(reference, i)
        ratios = analytic / limits
        assert np.all(dense / limits <= 1 + 1e-9), f"segment {i} exceeds a limit: {dense} vs {limits}"
        assert np.max(ratios) == pytest.approx(1.0, abs=1e-6), f"segment {i}: no limit is binding: {ratios}"
        if binding is not None:
            assert ratios[names.index(binding)] == pytest.approx(1.0, abs=1e-6)


def test_thesis_5_5_2_binding_limits_by_hand():
    """Every 5.5.2 segment is bound by the linear speed (0.3 m/s): T = 2.4609375 d / 0.3 (d = 2, 3, 1 m)."""
    reference = tr.WaypointReference.thesis_sec_5_5_2()
    distances = np.array([2, 3, 1, 3, 1, 2])
    np.testing.assert_allclose(reference.segment_durations, 630 / 256 * distances / 0.3, rtol=1e-12)


def test_waypoints_are_reached_at_rest_and_timeline_has_dwells():
    yaws = [0.0, 0.5, 1.0, 0.5, 0.0]
    reference = tr.WaypointReference(THESIS_2_5_3_POINTS, yaws=yaws, v_max=0.5, a_max=0.3, rpy_rate_max=0.3,
                                     rpy_accel_max=0.2, dwell=2.0, start_time=3.0)
    starts, durations = reference.segment_start_times, reference.segment_durations
    assert starts[0] == 3.0
    np.testing.assert_allclose(starts[1:] - (starts[:-1] + durations[:-1]), 2.0, atol=1e-12)
    for i, point in enumerate(THESIS_2_5_3_POINTS):
        arrive = reference.start_time if i == 0 else starts[i - 1] + durations[i - 1]
        rest = arrive - 1.0 if i == 0 else arrive + 1.0  # before the start, or inside the 2 s dwell / after the end
        for t, atol in ((arrive, 1e-12), (rest, 0.0)):
            expected_p = np.vstack([point, np.zeros((4, 3))])
            np.testing.assert_allclose(reference.position(t), expected_p, atol=atol, rtol=0)
            expected_q = np.vstack([[0, 0, yaws[i]], np.zeros((2, 3))])
            np.testing.assert_allclose(reference.euler_angles(t), expected_q, atol=atol, rtol=0)
    np.testing.assert_array_equal(reference.position(0.0)[0], THESIS_2_5_3_POINTS[0])
    np.testing.assert_array_equal(reference.position(reference.end_time + 100.0)[0], THESIS_2_5_3_POINTS[-1])
    # Straight lines: mid-segment positions lie on the chord between the waypoints.
    for i in range(4):
        a, b = np.array(THESIS_2_5_3_POINTS[i]), np.array(THESIS_2_5_3_POINTS[i + 1])
        p = reference.position(starts[i] + 0.3 * durations[i])[0]
        np.testing.assert_allclose(np.cross(p - a, b - a), 0, atol=1e-12)


def test_thesis_5_5_1_holds_position_and_reaches_rx_ry_rz():
    reference = tr.WaypointReference.thesis_sec_5_5_1(start_time=2.0)
    for t in np.linspace(0, reference.end_time + 2, 37):
        np.testing.assert_array_equal(reference.position(t), np.zeros((5, 3)))
    phi, theta, psi = np.deg2rad([-12.0, 12.0, 15.0])
    R_final = _rx(phi) @ _ry(theta) @ _rz(psi)
    att = reference.attitude(reference.end_time + 1.0)
    np.testing.assert_allclose(reference.rotation(reference.end_time + 1.0).matrix(), R_final, atol=1e-14)
    np.testing.assert_allclose(RollPitchYaw(att[0]).ToRotationMatrix().matrix(), R_final, atol=1e-14)
    np.testing.assert_allclose(att[1:], 0, atol=1e-15)
    np.testing.assert_allclose(reference.euler_angles(reference.end_time + 1.0)[0], [phi, theta, psi], atol=0)
    np.testing.assert_array_equal(reference.attitude(1.0), np.zeros((5, 3)))


def test_thesis_5_5_2_visits_every_vertex():
    reference = tr.WaypointReference.thesis_sec_5_5_2()
    rpys_deg = [[0, 0, 0], [-18, 0, 0], [-18, 12, 0], [-18, 12, 9], [-18, 12, 0], [-18, 0, 0], [0, 0, 0]]
    points = [[0, 0, 0], [2, 0, 0], [2, 3, 0], [2, 3, 1], [2, 0, 1], [2, 0, 0], [0, 0, 0]]
    arrivals = reference.segment_start_times + reference.segment_durations
    for i in range(1, 7):
        t = arrivals[i - 1] + (0.0 if i == 6 else 1e-9)
        np.testing.assert_allclose(reference.position(t)[0], points[i], atol=1e-12)
        np.testing.assert_allclose(np.rad2deg(reference.attitude(t)[0]), rpys_deg[i], atol=1e-10)


def test_attitude_reference_from_rotation_inverts_the_zyx_reference():
    """Rebuilding the block from (R_d, w_d, wdot_d) gives back the ZYX angles and rates of a ZYX reference."""
    reference = _references()["waypoints_5_5_2_zyx"]
    rng = np.random.default_rng(12)
    for t in rng.uniform(0, reference.end_time, size=10):
        att = reference.attitude(t)
        rebuilt = tr.attitude_reference_from_rotation(reference.rotation(t), att[3], att[4])
        np.testing.assert_allclose(rebuilt, att, atol=1e-12)
    with pytest.raises(ValueError, match="pitch"):
        tr.attitude_reference_from_rotation(RollPitchYaw(0, np.pi / 2, 0).ToRotationMatrix(), np.zeros(3),
                                            np.zeros(3))


def test_zyx_yaw_is_not_wrapped():
    """A yaw reference past pi stays continuous (ZYX angles are published as defined)."""
    reference = tr.WaypointReference([[0, 0, 1], [0, 0, 1]], yaws=[0.0, 4.0], rpy_rate_max=1.0, rpy_accel_max=1.0)
    assert reference.attitude(reference.end_time)[0, 2] == pytest.approx(4.0, abs=1e-12)


def test_hover_reference_is_constant():
    reference = tr.HoverReference([1, 2, 3], yaw=0.3, roll=-0.1, pitch=0.2)
    for t in (0.0, 5.0):
        np.testing.assert_array_equal(reference.position(t), np.vstack([[1, 2, 3], np.zeros((4, 3))]))
        np.testing.assert_array_equal(reference.attitude(t), np.vstack([[-0.1, 0.2, 0.3], np.zeros((4, 3))]))
    np.testing.assert_allclose(reference.rotation(0).matrix(), _rz(0.3) @ _ry(0.2) @ _rx(-0.1), atol=1e-15)


def test_sinusoid_closed_form_and_ramp_from_rest():
    A, w, phase, offset = np.array([1.0, 0.5, 0.2]), np.array([1.2, 2.0, 0.7]), np.array([0.1, 0.2, 0.3]), \
        np.array([0.0, 1.0, 2.0])
    plain = tr.SinusoidReference(A, w, phase, offset, yaw_amplitude=0.5, yaw_frequency=0.4)
    t = 1.7
    arg = w * t + phase
    expected = [offset + A * np.sin(arg), A * w * np.cos(arg), -A * w ** 2 * np.sin(arg),
                -A * w ** 3 * np.cos(arg), A * w ** 4 * np.sin(arg)]
    np.testing.assert_allclose(plain.position(t), expected, atol=1e-12)
    np.testing.assert_allclose(plain.attitude(t)[:3, 2], [0.5 * np.sin(0.4 * t), 0.2 * np.cos(0.4 * t),
                                                          -0.08 * np.sin(0.4 * t)], atol=1e-14)
    ramped = tr.SinusoidReference(A, w, phase, offset, ramp_time=4.0, start_time=1.0)
    for t in (0.0, 1.0):
        np.testing.assert_allclose(ramped.position(t), np.vstack([offset, np.zeros((4, 3))]), atol=1e-15)
    late = 6.0  # after the ramp the signal is the plain sinusoid of u = t - start_time
    arg = w * (late - 1.0) + phase
    np.testing.assert_allclose(ramped.position(late)[2], -A * w ** 2 * np.sin(arg), atol=1e-12)


def test_sinusoid_for_twenty_degree_quadrotor_tilt():
    """A hovering quadrotor tilts by atan(|a_xy| / (g + a_z)); A w^2 = g tan(20 deg) peaks at 20 deg (Ch. 4)."""
    w = 1.5
    amplitude = G * np.tan(np.deg2rad(20.0)) / w ** 2
    reference = tr.SinusoidReference([amplitude, amplitude, 0], [w, w, 0], [0, np.pi / 2, 0], [0, 0, 1])
    tilts = [np.rad2deg(np.arctan(np.linalg.norm(reference.position(t)[2][:2]) / G))
             for t in np.linspace(0, 2 * np.pi / w, 200)]
    # x and y in quadrature: |a_xy| = A w^2 at every instant (a circle of constant tilt).
    np.testing.assert_allclose(tilts, 20.0, atol=1e-9)


def test_circle_steady_state_kinematics_thesis_3_8_2():
    """3 m diameter at 0.3 m/s: |v| = v, |a| = v^2/r, |jerk| = v^3/r^2, |snap| = v^4/r^3 once ramped in."""
    reference = tr.CircleReference.thesis_sec_3_8_2(center=(0.5, -0.5, 1.2), ramp_time=5.0, start_time=1.0)
    v, r = 0.3, 1.5
    for t in np.linspace(6.0, 40.0, 9):
        rows = reference.position(t)
        assert np.linalg.norm(rows[0] - [0.5, -0.5, 1.2]) == pytest.approx(r, abs=1e-12)
        for k, expected in enumerate([v, v ** 2 / r, v ** 3 / r ** 2, v ** 4 / r ** 3], start=1):
            assert np.linalg.norm(rows[k]) == pytest.approx(expected, rel=1e-12)
        np.testing.assert_allclose(rows[:, 2], [1.2, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(reference.position(0.5), np.vstack([[2.0, -0.5, 1.2], np.zeros((4, 3))]),
                               atol=1e-15)
    # Counter-clockwise seen from +z: (p - c) x v points up; the clockwise circle points down.
    rows = reference.position(10.0)
    assert np.cross(rows[0] - reference.center, rows[1])[2] > 0
    clockwise = tr.CircleReference([0, 0, 0], 1.0, 1.0, clockwise=True)
    rows = clockwise.position(0.3)
    assert np.cross(rows[0], rows[1])[2] < 0


def test_reference_source_ports_and_values():
    reference = tr.WaypointReference.thesis_sec_5_5_1()
    source = tr.ReferenceSource(reference)
    assert source.num_input_ports() == 0
    assert source.num_output_ports() == 2
    position_port = source.GetOutputPort("position_reference")
    attitude_port = source.GetOutputPort("attitude_reference")
    assert position_port.size() == tr.POSITION_REFERENCE_SIZE == 15
    assert attitude_port.size() == tr.ATTITUDE_REFERENCE_SIZE == 15
    assert source.reference is reference
    context = source.CreateDefaultContext()
    for t in (0.0, 3.0, 20.0):
        context.SetTime(t)
        np.testing.assert_array_equal(position_port.Eval(context), reference.position(t).reshape(-1))
        value = attitude_port.Eval(context)
        np.testing.assert_array_equal(value, reference.attitude(t).reshape(-1))
        np.testing.assert_array_equal(value[tr.W_D], reference.attitude(t)[3])
        assert value[tr.YAW_D] == reference.attitude(t)[0, 2]


def test_reference_source_in_a_simulated_diagram():
    reference = tr.CircleReference([0, 0, 1], 1.0, 0.5, ramp_time=1.0)
    builder = DiagramBuilder()
    source = builder.AddSystem(tr.ReferenceSource(reference))
    logger = LogVectorOutput(source.GetOutputPort("position_reference"), builder, publish_period=0.1)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(2.0)
    log = logger.FindLog(simulator.get_context())
    for t, sample in zip(log.sample_times(), log.data().T):
        np.testing.assert_allclose(sample[tr.P_D], reference.position(t)[0], atol=1e-12)
        np.testing.assert_allclose(sample[tr.P4_D], reference.position(t)[4], atol=1e-12)


_DRAKE_ROTATION = {"X": RotationMatrix.MakeXRotation, "Y": RotationMatrix.MakeYRotation,
                   "Z": RotationMatrix.MakeZRotation}


@pytest.mark.parametrize("name", list(_references()))
def test_attitude_is_drakes_roll_pitch_yaw_of_the_defining_rotation(name):
    """R_d = R_a(q_a) R_b(q_b) R_c(q_c) built from Drake's elementary rotations; rpy_d is Drake's RollPitchYaw
    of it (ZYX: the defining angles themselves, unwrapped)."""
    reference = _references()[name]
    rng = np.random.default_rng(13)
    for t in _sample_times(reference, rng):
        q = reference.euler_angles(t)[0]
        R = RotationMatrix()
        for axis in reference.euler_order:
            R = R.multiply(_DRAKE_ROTATION[axis](q["XYZ".index(axis)]))
        rpy = reference.attitude(t)[0]
        if reference.euler_order == "ZYX":
            np.testing.assert_array_equal(rpy, q)
        else:
            np.testing.assert_allclose(rpy, RollPitchYaw(R).vector(), atol=1e-13)
        np.testing.assert_allclose(RollPitchYaw(rpy).ToRotationMatrix().matrix(), R.matrix(), atol=1e-13)


def _constant_attitude_waypoints():
    return tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=0.8, a_max=0.6, dwell=1.0, start_time=2.0)


def _python_systems(source):
    return [s for s in source.GetSystems() if isinstance(s, LeafSystem) and type(s).__module__.startswith("drake_hri")]


@pytest.mark.parametrize("name", list(_references()) + ["waypoints_constant_attitude"])
def test_reference_source_publishes_the_reference(name):
    """Both ports equal Reference.position / attitude at every time (the kernel's path bit for bit, Drake's
    PiecewisePolynomial to round-off); a constant reference's ports are computed once in all, the position of
    waypoints flown at a constant attitude has no Python system, and the kernel runs once per time for both
    ports."""
    reference = _constant_attitude_waypoints() if name == "waypoints_constant_attitude" else _references()[name]
    source = tr.ReferenceSource(reference)
    python = _python_systems(source)
    moving_attitude = isinstance(reference, tr.WaypointReference) and np.ptp(reference.waypoint_angles) > 0
    constant = isinstance(reference, tr.HoverReference)
    calls = []
    if constant:
        assert [type(s) for s in source.GetSystems()] == [tr._ConstantReference]
        python[0]._write = lambda k, output, f=python[0]._write: (calls.append(k), f(k, output))
    elif name == "waypoints_constant_attitude":
        assert python == [] and {type(s) for s in source.GetSystems()} == {ConstantVectorSource, TrajectorySource}
    else:
        assert len(python) == 1 and (not isinstance(reference, tr.WaypointReference) or moving_attitude)
        kernel_system = python[0]
        kernel_system._evaluate_into = lambda t, out, f=kernel_system._evaluate_into: (calls.append(t), f(t, out))
    context = source.CreateDefaultContext()
    end = getattr(reference, "end_time", 8.0)
    times = np.concatenate([np.linspace(0.0, end + 2.0, 301), getattr(reference, "segment_start_times", [])])
    for t in times:
        context.SetTime(t)
        position = source.GetOutputPort("position_reference").Eval(context)
        attitude = source.GetOutputPort("attitude_reference").Eval(context)
        if python:
            np.testing.assert_array_equal(position, reference.position(t).reshape(-1))
        else:
            np.testing.assert_allclose(position, reference.position(t).reshape(-1), rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(attitude, reference.attitude(t).reshape(-1))
    assert calls == [0, 1] if constant else len(calls) == (len(times) if python else 0)


def test_attitude_at_the_zyx_singularity_raises():
    """An XYZ reorientation to R_d = Ry(pi/2) reaches ZYX pitch pi/2, where no rpy rates exist (2.9)."""
    reference = tr.WaypointReference([[0, 0, 0], [0, 0, 0]], rpys=[[0, 0, 0], [0, np.pi / 2, 0]],
                                     rpy_rate_max=1.0, rpy_accel_max=1.0, euler_order="XYZ")
    reference.attitude(0.5 * reference.end_time)
    with pytest.raises(ValueError, match="WaypointReference at t = .* ZYX pitch singularity"):
        reference.attitude(reference.end_time + 1.0)
    source = tr.ReferenceSource(reference)
    context = source.CreateDefaultContext()
    context.SetTime(reference.end_time + 1.0)
    with pytest.raises(ValueError, match="ZYX pitch singularity"):
        source.GetOutputPort("attitude_reference").Eval(context)


@pytest.mark.parametrize("build, match", [
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=0.0, a_max=1.0), "v_max must be finite and > 0"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=1.0, a_max=-1.0), "a_max must be finite and > 0"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=np.inf, a_max=1.0), "v_max"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, a_max=1.0), "v_max must be given"),
    (lambda: tr.WaypointReference([[0, 0, 0]], v_max=1.0, a_max=1.0), r"points must have shape \(N, 3\)"),
    (lambda: tr.WaypointReference([[0, 0, np.nan], [1, 0, 0]], v_max=1.0, a_max=1.0), "points must be finite"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, yaws=[0, 1], v_max=1.0, a_max=1.0), "yaws must have shape"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, yaws=[0] * 5, rpys=np.zeros((5, 3)), v_max=1, a_max=1),
     "at most one of yaws and rpys"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, yaws=[0, 0, 1, 0, 0], v_max=1.0, a_max=1.0),
     "rpy_rate_max must be given"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=1.0, a_max=1.0, dwell=-1.0), "dwell must be"),
    (lambda: tr.WaypointReference(THESIS_2_5_3_POINTS, v_max=1.0, a_max=1.0, euler_order="ZYZ"),
     "euler_order must be one of"),
    (lambda: tr.HoverReference([0, 0]), r"p must have shape \(3,\)"),
    (lambda: tr.HoverReference([0, 0, 1], yaw=np.nan), "yaw must be finite"),
    (lambda: tr.SinusoidReference([1, 1], [1, 1, 1]), r"amplitude must have shape \(3,\)"),
    (lambda: tr.SinusoidReference([1, 1, 1], [1, -1, 1]), "frequency must be >= 0"),
    (lambda: tr.SinusoidReference([1, 1, 1], [1, 1, 1], ramp_time=-2.0), "ramp_time must be finite and >= 0"),
    (lambda: tr.CircleReference([0, 0, 1], 0.0, 0.3), "radius must be finite and > 0"),
    (lambda: tr.CircleReference([0, 0, 1], 1.0, -0.3), "speed must be finite and > 0"),
    (lambda: tr.CircleReference([0, 0, 1], 1.0, 0.3, clockwise=1), "clockwise must be a bool"),
    (lambda: tr.ReferenceSource("circle"), "reference must be a drake_hri.trajectories.Reference"),
    (lambda: tr.ReferenceSource(_UncompiledReference()), "with a compiled kernel .* got _UncompiledReference"),
    (lambda: tr.HoverReference([0, 0, 1]).position(np.nan), "t must be finite"),
    (lambda: tr.attitude_reference_to_rotation(np.zeros(12)), "attitude_reference must have shape"),
    (lambda: tr.smooth_step(0.5, -1.0), "duration must be finite and >= 0"),
])
def test_bad_input_raises_value_error(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_references_are_immutable_and_leave_caller_arrays_alone():
    points = np.array(THESIS_2_5_3_POINTS, dtype=float)
    reference = tr.WaypointReference(points, v_max=1.0, a_max=1.0)
    with pytest.raises(AttributeError):
        reference.v_max = 2.0
    with pytest.raises(ValueError):
        reference.points[0, 0] = 5.0
    points[0, 0] = 5.0  # the caller's array stays writable and does not alias the reference
    assert reference.points[0, 0] == 0.0


@pytest.mark.parametrize("reference", [
    tr.HoverReference([0, 0, 1], yaw=0.2),
    tr.CircleReference.thesis_sec_3_8_2(),
    tr.WaypointReference.thesis_sec_5_5_1(),
    tr.WaypointReference(THESIS_2_5_3_POINTS, yaws=[0, 1, 0, 1, 0], v_max=0.5, a_max=0.2, rpy_rate_max=0.1,
                         rpy_accel_max=0.1, dwell=1.0),
    tr.SinusoidReference([1, 1, 0], [1, 1, 0], ramp_time=2.0),
])
def test_yaml_round_trip(reference):
    """References are plain frozen dataclasses: params' YAML I/O reproduces them exactly."""
    from drake_hri.params import load_dataclass, save_dataclass
    loaded = load_dataclass(type(reference), data=save_dataclass(reference))
    for t in (0.5, 7.0, 30.0):
        np.testing.assert_array_equal(loaded.position(t), reference.position(t))
        np.testing.assert_array_equal(loaded.attitude(t), reference.attitude(t))
