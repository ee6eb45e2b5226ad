"""Tests for drake_hri.so3 against Drake's RollPitchYaw, hand-written closed forms and finite differences."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hri import so3

ORDERS = ("ZYX", "XYZ", "XZY", "YXZ", "YZX", "ZXY")
# Central differences with h = 1e-5 have truncation error ~h^2 |f'''| ~ 1e-10 and rounding error
# ~eps/h ~ 1e-11 for these O(1) signals, so 1e-8 is a safe bound.
FD_STEP = 1e-5
FD_TOL = 1e-8


def _random_rpy(rng, n):
    """Random attitudes with |pitch| <= 1.2 rad (away from the singularity)."""
    rpy = rng.uniform(-np.pi, np.pi, size=(n, 3))
    rpy[:, 1] = rng.uniform(-1.2, 1.2, size=n)
    return rpy


def _elementary(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    if axis == "X":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "Y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _skew_part_vee(S):
    """vee of the skew part of a finite-difference estimate of a skew matrix."""
    return so3.vee(0.5 * (S - S.T))


def _thesis_T(rpy):
    """Thesis eq. (2.9), typed from the text."""
    phi, theta, _ = rpy
    return np.array([
        [1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
        [0, np.cos(phi), -np.sin(phi)],
        [0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)],
    ])


def test_hat_vee_round_trip_and_cross_product():
    rng = np.random.default_rng(0)
    for _ in range(20):
        v, u = rng.normal(size=3), rng.normal(size=3)
        S = so3.hat(v)
        np.testing.assert_allclose(S, -S.T, atol=0)
        np.testing.assert_allclose(S @ u, np.cross(v, u), atol=1e-14)
        np.testing.assert_array_equal(so3.vee(S), v)


def test_vee_rejects_bad_input():
    with pytest.raises(ValueError, match="skew-symmetric"):
        so3.vee(np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        so3.vee(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="v must have shape"):
        so3.hat([1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        so3.hat([1.0, np.nan, 0.0])


@pytest.mark.parametrize("order", ORDERS)
def test_rotation_from_euler_matches_product_of_elementary_rotations(order):
    rng = np.random.default_rng(1)
    for rpy in _random_rpy(rng, 10):
        expected = np.eye(3)
        for axis in order:
            expected = expected @ _elementary(axis, rpy["XYZ".index(axis)])
        np.testing.assert_allclose(so3.rotation_from_euler(rpy, order).matrix(), expected, atol=1e-14)


def test_zyx_rotation_is_drake_roll_pitch_yaw():
    rng = np.random.default_rng(2)
    for rpy in _random_rpy(rng, 10):
        np.testing.assert_allclose(so3.rotation_from_euler(rpy).matrix(),
                                   RollPitchYaw(rpy).ToRotationMatrix().matrix(), atol=1e-15)


def test_euler_rate_matrix_matches_thesis_2_9_and_drake():
    rng = np.random.default_rng(3)
    for rpy in _random_rpy(rng, 20):
        w_B = rng.normal(size=3)
        T = so3.euler_rate_matrix(rpy)
        np.testing.assert_allclose(T, _thesis_T(rpy), atol=1e-12)
        drake_rpy = RollPitchYaw(rpy)
        np.testing.assert_allclose(T @ w_B, drake_rpy.CalcRpyDtFromAngularVelocityInChild(w_B), atol=1e-12)
        rpy_dot = rng.normal(size=3)
        np.testing.assert_allclose(so3.angular_velocity_from_euler(rpy, rpy_dot),
                                   drake_rpy.CalcAngularVelocityInChildFromRpyDt(rpy_dot), atol=1e-12)
        np.testing.assert_allclose(so3.euler_rate_matrix_inverse(rpy) @ T, np.eye(3), atol=1e-12)


def test_angular_acceleration_matches_drake():
    rng = np.random.default_rng(4)
    for rpy in _random_rpy(rng, 20):
        rpy_dot, rpy_ddot = rng.normal(size=3), rng.normal(size=3)
        w_dot = so3.angular_acceleration_from_euler(rpy, rpy_dot, rpy_ddot)
        # Drake's inverse map: rpy_ddot from (rpy_dot, alpha_B).
        np.testing.assert_allclose(
            RollPitchYaw(rpy).CalcRpyDDtFromAngularAccelInChild(rpy_dot, w_dot), rpy_ddot, atol=1e-10)


@pytest.mark.parametrize("order", ORDERS)
def test_angular_velocity_and_acceleration_match_finite_differences_of_R(order):
    """w_B = vee(R^T dR/dt) and dw_B/dt along a smooth nonlinear Euler path, for every order."""
    rng = np.random.default_rng(5)
    a, b, c = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)

    def q(t):  # rpy(t), pitch stays within +-0.9 rad for |t| < 0.1
        return np.array([a[0], 0.5 * np.tanh(a[1]), a[2]]) + b * np.sin(t) + c * t ** 2

    def q_dot(t):
        return b * np.cos(t) + 2 * c * t

    def q_ddot(t):
        return -b * np.sin(t) + 2 * c

    def w(t):
        return so3.angular_velocity_from_euler(q(t), q_dot(t), order)

    t, h = 0.03, FD_STEP
    R = so3.rotation_from_euler(q(t), order).matrix()
    R_dot = (so3.rotation_from_euler(q(t + h), order).matrix()
             - so3.rotation_from_euler(q(t - h), order).matrix()) / (2 * h)
    np.testing.assert_allclose(w(t), _skew_part_vee(R.T @ R_dot), atol=FD_TOL)
    w_dot_fd = (w(t + h) - w(t - h)) / (2 * h)
    np.testing.assert_allclose(so3.angular_acceleration_from_euler(q(t), q_dot(t), q_ddot(t), order),
                               w_dot_fd, atol=FD_TOL)
    w_both, w_dot_both = so3.body_rates_from_euler(q(t), q_dot(t), q_ddot(t), order)
    np.testing.assert_allclose(w_both, w(t), atol=1e-15)
    np.testing.assert_allclose(w_dot_both, w_dot_fd, atol=FD_TOL)
    E_dot_fd = (so3.euler_rate_matrix_inverse(q(t + h), order)
                - so3.euler_rate_matrix_inverse(q(t - h), order)) / (2 * h)
    np.testing.assert_allclose(so3.euler_rate_matrix_inverse_dot(q(t), q_dot(t), order), E_dot_fd, atol=FD_TOL)


@pytest.mark.parametrize("order", ORDERS)
def test_euler_rates_from_angular_velocity_inverts_forward_maps(order):
    rng = np.random.default_rng(6)
    for rpy in _random_rpy(rng, 10):
        if abs(np.cos(rpy["XYZ".index(order[1])])) < 0.3:
            continue  # keep the middle angle of this order away from its singularity
        rpy_dot, rpy_ddot = rng.normal(size=3), rng.normal(size=3)
        w = so3.angular_velocity_from_euler(rpy, rpy_dot, order)
        w_dot = so3.angular_acceleration_from_euler(rpy, rpy_dot, rpy_ddot, order)
        back_dot, back_ddot = so3.euler_rates_from_angular_velocity(rpy, w, w_dot, order)
        np.testing.assert_allclose(back_dot, rpy_dot, atol=1e-9)
        np.testing.assert_allclose(back_ddot, rpy_ddot, atol=1e-9)


def test_euler_rate_matrix_raises_near_pitch_singularity():
    margin = so3.PITCH_SINGULARITY_MARGIN
    for pitch in (np.pi / 2 - 0.5 * margin, -np.pi / 2 + 0.1 * margin, np.pi / 2):
        with pytest.raises(ValueError, match=r"rpy\[1\] \(pitch\).*pi/2"):
            so3.euler_rate_matrix([0.1, pitch, 0.2])
        with pytest.raises(ValueError, match=r"pitch"):
            so3.euler_rate_matrix([0.1, pitch, 0.2], order="XYZ")
    # ZXY has roll in the middle: pitch = pi/2 is fine there, roll = pi/2 is not.
    so3.euler_rate_matrix([0.1, np.pi / 2, 0.2], order="ZXY")
    with pytest.raises(ValueError, match=r"rpy\[0\] \(roll\)"):
        so3.euler_rate_matrix([np.pi / 2, 0.1, 0.2], order="ZXY")
    # Just outside the margin T exists and matches the closed form.
    rpy = [0.1, np.pi / 2 - 2 * margin, 0.2]
    np.testing.assert_allclose(so3.euler_rate_matrix(rpy), _thesis_T(rpy), rtol=1e-9)
    # E itself is defined at the singularity.
    assert np.linalg.matrix_rank(so3.euler_rate_matrix_inverse([0.1, np.pi / 2, 0.2])) == 2


def test_bad_order_and_shapes_raise():
    with pytest.raises(ValueError, match="order must be one of"):
        so3.rotation_from_euler([0, 0, 0], order="ZYZ")
    with pytest.raises(ValueError, match="rpy must have shape"):
        so3.euler_rate_matrix([0, 0])
    with pytest.raises(ValueError, match="rpy_dot must have shape"):
        so3.euler_rate_matrix_inverse_dot([0, 0, 0], [0, 0, 0, 0])


def test_attitude_error_is_sin_of_relative_angle_about_its_axis():
    """For R = R_d Rot(n, a): R_d^T R - R^T R_d = 2 sin(a) [n]^, so e_R = sin(a) n (B frame)."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        R_d = RotationMatrix(RollPitchYaw(rng.uniform(-1, 1, size=3)))
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        angle = rng.uniform(-np.pi, np.pi)
        K = so3.hat(n)
        R_rel = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K  # Rodrigues
        R = R_d.matrix() @ R_rel
        np.testing.assert_allclose(so3.attitude_error(R, R_d), np.sin(angle) * n, atol=1e-12)
        np.testing.assert_allclose(so3.attitude_error(RotationMatrix(R), R_d.matrix()), np.sin(angle) * n,
                                   atol=1e-12)
    np.testing.assert_array_equal(so3.attitude_error(R_d, R_d), np.zeros(3))


def test_angular_velocity_error_is_relative_body_rate():
    """e_w equals vee(R_e^T dR_e/dt) of the relative attitude R_e = R_d^T R (finite differences)."""
    rng = np.random.default_rng(8)
    rpy, rpy_dot = rng.uniform(-1, 1, size=3), rng.normal(size=3)
    rpy_d, rpy_d_dot = rng.uniform(-1, 1, size=3), rng.normal(size=3)

    def R_e(t):
        return (so3.rotation_from_euler(rpy_d + t * rpy_d_dot).matrix().T
                @ so3.rotation_from_euler(rpy + t * rpy_dot).matrix())

    h = FD_STEP
    expected = _skew_part_vee(R_e(0).T @ (R_e(h) - R_e(-h)) / (2 * h))
    e_w = so3.angular_velocity_error(so3.rotation_from_euler(rpy), so3.rotation_from_euler(rpy_d).matrix(),
                                     so3.angular_velocity_from_euler(rpy, rpy_dot),
                                     so3.angular_velocity_from_euler(rpy_d, rpy_d_dot))
    np.testing.assert_allclose(e_w, expected, atol=FD_TOL)


def test_attitude_errors_reject_non_rotations():
    with pytest.raises(ValueError, match="R_d must be a proper rotation"):
        so3.attitude_error(np.eye(3), 2 * np.eye(3))
    with pytest.raises(ValueError, match="R must be a proper rotation"):
        so3.attitude_error(-np.eye(3), np.eye(3))
    with pytest.raises(ValueError, match="w_d must have shape"):
        so3.angular_velocity_error(np.eye(3), np.eye(3), np.zeros(3), np.zeros(2))


def test_rpy_from_matrix_and_euler_matrix_agree_with_drake():
    from drake_hri.so3 import euler_matrix, rotation_from_euler, rpy_from_matrix
    rng = np.random.default_rng(21)
    for _ in range(100):
        rpy = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi])
        R = RollPitchYaw(rpy).ToRotationMatrix()
        np.testing.assert_allclose(rpy_from_matrix(R.matrix()), RollPitchYaw(R).vector(), atol=1e-12)
        np.testing.assert_allclose(euler_matrix(rpy, "ZYX"), R.matrix(), atol=1e-14)
        np.testing.assert_allclose(euler_matrix(rpy, "XYZ"), rotation_from_euler(rpy, "XYZ").matrix(), atol=1e-15)


def test_the_euler_rate_kernels_compile_once_for_module_and_user_axes():
    """The reference kernels pass the module's ZYX axes, the public functions a user's order: both are the
    same read-only int64 array type, so each kernel is compiled (and loaded from numba's cache) once."""
    from drake_hri.trajectories import HoverReference, WaypointReference
    HoverReference(p=[0.0, 0.0, 1.0], yaw=0.3).attitude(0.0)
    WaypointReference([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]], rpys=[[0.0, 0.0, 0.0], [0.1, 0.0, 0.2]], v_max=1.0,
                      a_max=1.0, rpy_rate_max=1.0, rpy_accel_max=1.0,
                      euler_order="XYZ").attitude(0.5)
    so3.body_rates_from_euler([0.1, 0.2, 0.3], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1], "ZYX")
    so3.euler_rate_matrix_inverse([0.1, 0.2, 0.3], "XYZ")
    assert not so3.euler_axes("ZYX").flags.writeable
    for kernel in (so3.body_rates_into, so3.rate_matrix):   # called from Python and from the kernels
        assert len(kernel.signatures) == 1, (kernel.py_func.__name__, kernel.signatures)
    # called only from kernels: compiled with its first caller, and not at all when the callers come from
    # numba's cache
    assert len(so3.rate_matrix_dot.signatures) <= 1, so3.rate_matrix_dot.signatures
