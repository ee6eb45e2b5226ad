"""Rotation helpers shared by every chapter: hat/vee, Euler-angle kinematics, attitude errors.

Conventions (see docs/architecture.md):

* ``rpy = [phi, theta, psi]`` always holds roll (about x), pitch (about y) and yaw (about z), in rad.
* An Euler *order* names the factors of the rotation from left to right. The library default
  ``"ZYX"`` is the thesis' (2.2), ``R = Rz(psi) Ry(theta) Rx(phi)``, i.e. Drake's
  :class:`pydrake.math.RollPitchYaw`. Sec. 5.5.1 builds ``R = Rx(phi) Ry(theta) Rz(psi)``
  (order ``"XYZ"``). Any of the six Tait-Bryan orders is accepted; the middle factor is the one
  whose angle must stay away from +-pi/2 (the gimbal-lock singularity).
* Body angular velocity ``w_B = vee(R^T dR/dt)`` relates to the Euler rates by
  ``w_B = E(rpy) rpy_dot`` (:func:`euler_rate_matrix_inverse`) and
  ``rpy_dot = T(rpy) w_B`` with ``T = E^-1`` (:func:`euler_rate_matrix`, thesis (2.9) for ZYX).
"""

import math

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hri.systems_util import kernel
from drake_hri.validation import vector as as_vector  # noqa: F401 (public: shape + finiteness check)

#: Smallest distance [rad] the middle Euler angle keeps from +-pi/2 where T(rpy) is evaluated.
PITCH_SINGULARITY_MARGIN = 1e-3

#: Accepted Euler orders (the six Tait-Bryan sequences), factors named left to right.
EULER_ORDERS = ("ZYX", "XYZ", "XZY", "YXZ", "YZX", "ZXY")
_AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}
_AXIS_NAME = ("roll", "pitch", "yaw")


def _elementary_rotation(axis, angle):
    """3x3 numpy Rx, Ry or Rz (numbers, not Drake objects: this runs inside kHz controller loops)."""
    c, s = math.cos(angle), math.sin(angle)
    if axis == "X":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == "Y":
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def as_rotation_matrix(R, name="R"):
    """Returns the 3x3 numpy matrix of ``R`` (a RotationMatrix or a 3x3 orthonormal array)."""
    if isinstance(R, RotationMatrix):
        return R.matrix()
    array = np.asarray(R, dtype=float)
    if array.shape != (3, 3):
        raise ValueError(f"{name} must be a RotationMatrix or a 3x3 array, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array}")
    if not np.allclose(array.T @ array, np.eye(3), atol=1e-6) or np.linalg.det(array) < 0:
        raise ValueError(f"{name} must be a proper rotation (R^T R = I, det R = 1), got {array}")
    return array


def hat(v):
    """Skew-symmetric matrix ``[v]^`` with ``hat(v) @ u == cross(v, u)``."""
    x, y, z = as_vector(v, 3, "v")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(S):
    """Inverse of :func:`hat`: the vector of the skew-symmetric part of a 3x3 matrix ``S``.

    Raises ValueError if ``S`` is not skew-symmetric (|S + S^T| > 1e-9 (1 + |S|)).
    """
    S = np.asarray(S, dtype=float)
    if S.shape != (3, 3):
        raise ValueError(f"S must have shape (3, 3), got shape {S.shape}")
    if not np.all(np.isfinite(S)):
        raise ValueError(f"S must be finite, got {S}")
    if np.max(np.abs(S + S.T)) > 1e-9 * (1.0 + np.max(np.abs(S))):
        raise ValueError(f"S must be skew-symmetric (S = -S^T), got {S}")
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def check_euler_order(order, name="order"):
    """Raises ValueError unless ``order`` is one of :data:`EULER_ORDERS`."""
    if order not in EULER_ORDERS:
        raise ValueError(f"{name} must be one of {EULER_ORDERS}, got {order!r}")


def rotation_from_euler(rpy, order="ZYX"):
    """RotationMatrix ``R = R_a(q_a) R_b(q_b) R_c(q_c)`` for ``order = "abc"`` and rpy = [phi, theta, psi].

    ``order="ZYX"`` is Drake's RollPitchYaw (thesis (2.2)); ``"XYZ"`` is Rx(phi) Ry(theta) Rz(psi)
    (thesis Sec. 5.5.1).
    """
    rpy = as_vector(rpy, 3, "rpy")
    check_euler_order(order)
    if order == "ZYX":
        return RollPitchYaw(rpy).ToRotationMatrix()
    return RotationMatrix(euler_matrix(rpy, order))


def euler_matrix(rpy, order="ZYX"):
    """The 3x3 numpy matrix of :func:`rotation_from_euler` (no validation: for validated hot paths)."""
    R = np.eye(3)
    for axis in order:
        R = R @ _elementary_rotation(axis, rpy[_AXIS_INDEX[axis]])
    return R


@kernel
def rotation_zyx_into(rpy, R):
    """Writes R = Rz(psi) Ry(theta) Rx(phi) (2.2) of rpy into the 3x3 array R: Drake's RollPitchYaw matrix,
    term for term, compiled for the controllers' kHz ticks."""
    cr, sr = math.cos(rpy[0]), math.sin(rpy[0])
    cp, sp = math.cos(rpy[1]), math.sin(rpy[1])
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr


@kernel
def rpy_from_entries(r00, r10, r20, r21, r22):
    """(roll, pitch, yaw) [rad], ZYX, of R = Rz(psi) Ry(theta) Rx(phi) (2.2) from its entries R[0, 0],
    R[1, 0], R[2, 0], R[2, 1], R[2, 2]: the same angles as Drake's ``RollPitchYaw(RotationMatrix(R))`` away
    from |pitch| = pi/2, in closed form (the state adapter's, the geometric controller's and the
    references' kernels call it)."""
    return math.atan2(r21, r22), math.atan2(-r20, math.hypot(r00, r10)), math.atan2(r10, r00)


def rpy_from_matrix(R):
    """ZYX roll-pitch-yaw [rad] of a 3x3 rotation matrix, R = Rz(psi) Ry(theta) Rx(phi) (2.2)
    (:func:`rpy_from_entries`)."""
    return np.array(rpy_from_entries(R[0, 0], R[1, 0], R[2, 0], R[2, 1], R[2, 2]))


def euler_axes(order):
    """The axis indices (X 0, Y 1, Z 2) of ``order``'s factors, left to right, for the compiled kernels:
    read-only, the type numba gives a module-level array inside a kernel, so a kernel compiles once for
    both."""
    axes = np.array([_AXIS_INDEX[axis] for axis in order], dtype=np.int64)
    axes.setflags(write=False)
    return axes


@kernel
def elementary_rotation(axis, angle):
    """Rx, Ry or Rz (axis 0, 1, 2) of ``angle`` [rad], compiled."""
    c, s = math.cos(angle), math.sin(angle)
    R = np.eye(3)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


@kernel
def matmul3(A, B):
    """A B of two 3x3 arrays, compiled (sums in index order)."""
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return C


@kernel
def matvec3(A, x):
    """A x of a 3x3 array and a 3-vector, compiled (sums in index order)."""
    y = np.empty(3)
    for i in range(3):
        y[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]
    return y


@kernel
def rate_matrix(q, axes):
    """E(q) with ``w_B = E q_dot`` for ``R = R_a1(q) R_a2(q) R_a3(q)`` (``axes`` from :func:`euler_axes`).

    Factor k contributes ``c_k qdot_k`` to w_B with ``c_k = (R_{k+1} ... R_3)^T e_k``, the k-th row of
    ``R_{k+1} ... R_3``; column ``axes[k]`` of E is c_k. For ZYX this is the inverse of (2.9),
    ``[[1, 0, -s(theta)], [0, c(phi), s(phi) c(theta)], [0, -s(phi), c(phi) c(theta)]]``, exactly (the
    products with the identity's 0 and 1 are exact)."""
    E = np.empty((3, 3))
    tail = np.eye(3)
    for n in range(2, -1, -1):
        k = axes[n]
        for i in range(3):
            E[i, k] = tail[k, i]
        tail = matmul3(elementary_rotation(k, q[k]), tail)
    return E


@kernel
def rate_matrix_dot(E, q_dot, axes):
    """dE/dt along q_dot: with ``Q_k = R_{k+1} ... R_3``, ``d(Q_k^T)/dt = -[w_Q]^ Q_k^T`` and
    ``w_Q = sum_{j>k} c_j qdot_j``, so ``dc_k/dt = c_k x w_Q``."""
    E_dot = np.empty((3, 3))
    w = np.zeros(3)
    for n in range(2, -1, -1):
        k = axes[n]
        c = E[:, k]
        E_dot[0, k] = c[1] * w[2] - c[2] * w[1]
        E_dot[1, k] = c[2] * w[0] - c[0] * w[2]
        E_dot[2, k] = c[0] * w[1] - c[1] * w[0]
        for i in range(3):
            w[i] = w[i] + c[i] * q_dot[k]
    return E_dot


@kernel
def body_rates_into(q, q_dot, q_ddot, axes, w, w_dot):
    """Writes ``w_B = E q_dot`` and ``dw_B/dt = E q_ddot + dE/dt q_dot`` into ``w`` and ``w_dot``."""
    E = rate_matrix(q, axes)
    rates, from_accelerations = matvec3(E, q_dot), matvec3(E, q_ddot)
    from_rates = matvec3(rate_matrix_dot(E, q_dot, axes), q_dot)
    for i in range(3):  # element by element: no slice assignment (numba compiles its shape checks)
        w[i] = rates[i]
        w_dot[i] = from_accelerations[i] + from_rates[i]


def _rate_matrix(rpy, order):
    """E(rpy) for a validated rpy and order (:func:`rate_matrix`)."""
    return rate_matrix(np.asarray(rpy, dtype=float), euler_axes(order))


def _rate_matrix_dot(E, rpy_dot, order):
    """dE/dt for a validated order (:func:`rate_matrix_dot`)."""
    return rate_matrix_dot(np.asarray(E, dtype=float), np.asarray(rpy_dot, dtype=float), euler_axes(order))


def euler_rate_matrix_inverse(rpy, order="ZYX"):
    """E(rpy) with ``w_B = E rpy_dot``: maps Euler rates [rad/s] to body angular velocity [rad/s].

    For ZYX this is the inverse of thesis (2.9),
    ``E = [[1, 0, -s(theta)], [0, c(phi), s(phi) c(theta)], [0, -s(phi), c(phi) c(theta)]]``.
    E is defined (if rank deficient) at every attitude, so it never raises for the singularity.
    """
    check_euler_order(order)
    return _rate_matrix(as_vector(rpy, 3, "rpy"), order)


def _check_singularity(rpy, order):
    middle = _AXIS_INDEX[order[1]]
    limit = np.pi / 2 - PITCH_SINGULARITY_MARGIN
    if abs(np.cos(rpy[middle])) < np.sin(PITCH_SINGULARITY_MARGIN):
        raise ValueError(
            f"rpy[{middle}] ({_AXIS_NAME[middle]}) = {rpy[middle]} is at the {order} Euler singularity: "
            f"T(rpy) needs |{_AXIS_NAME[middle]}| < pi/2 - {PITCH_SINGULARITY_MARGIN} = {limit} "
            f"(modulo pi)")


def euler_rate_matrix(rpy, order="ZYX"):
    """T(rpy) of thesis (2.9) with ``rpy_dot = T w_B``: body angular velocity to Euler rates.

    Raises ValueError when the middle angle of ``order`` (pitch for ZYX and XYZ) is within
    ``PITCH_SINGULARITY_MARGIN`` of +-pi/2, where T does not exist.
    """
    rpy = as_vector(rpy, 3, "rpy")
    check_euler_order(order)
    _check_singularity(rpy, order)
    return np.linalg.inv(_rate_matrix(rpy, order))


def euler_rate_matrix_inverse_dot(rpy, rpy_dot, order="ZYX"):
    """dE/dt along ``rpy_dot``, so that ``w_B_dot = E rpy_ddot + dE/dt rpy_dot``."""
    return _rate_matrix_dot(euler_rate_matrix_inverse(rpy, order), as_vector(rpy_dot, 3, "rpy_dot"), order)


def angular_velocity_from_euler(rpy, rpy_dot, order="ZYX"):
    """Body angular velocity w_B = E(rpy) rpy_dot [rad/s], w_B = vee(R^T dR/dt)."""
    return euler_rate_matrix_inverse(rpy, order) @ as_vector(rpy_dot, 3, "rpy_dot")


def angular_acceleration_from_euler(rpy, rpy_dot, rpy_ddot, order="ZYX"):
    """Body angular acceleration dw_B/dt = E rpy_ddot + dE/dt rpy_dot [rad/s^2]."""
    return body_rates_from_euler(rpy, rpy_dot, rpy_ddot, order)[1]


def body_rates_from_euler(rpy, rpy_dot, rpy_ddot, order="ZYX"):
    """(w_B, dw_B/dt) = (E rpy_dot, E rpy_ddot + dE/dt rpy_dot) in one pass [rad/s, rad/s^2]."""
    check_euler_order(order)
    w, w_dot = np.empty(3), np.empty(3)
    body_rates_into(as_vector(rpy, 3, "rpy"), as_vector(rpy_dot, 3, "rpy_dot"), as_vector(rpy_ddot, 3, "rpy_ddot"),
                    euler_axes(order), w, w_dot)
    return w, w_dot


def euler_rates_from_angular_velocity(rpy, w_B, w_B_dot, order="ZYX"):
    """Inverse of :func:`body_rates_from_euler`: (rpy_dot, rpy_ddot) from (w_B, dw_B/dt) via T = E^-1 (2.9).

    Raises ValueError at the Euler singularity (see :func:`euler_rate_matrix`).
    """
    rpy = as_vector(rpy, 3, "rpy")
    check_euler_order(order)
    _check_singularity(rpy, order)
    E = _rate_matrix(rpy, order)
    if order == "ZYX":  # T of (2.9) in closed form
        sp, cp = math.sin(rpy[0]), math.cos(rpy[0])
        tt, sec = math.tan(rpy[1]), 1.0 / math.cos(rpy[1])
        T = np.array([[1.0, sp * tt, cp * tt], [0.0, cp, -sp], [0.0, sp * sec, cp * sec]])
    else:
        T = np.linalg.inv(E)
    rpy_dot = T @ as_vector(w_B, 3, "w_B")
    rpy_ddot = T @ (as_vector(w_B_dot, 3, "w_B_dot") - _rate_matrix_dot(E, rpy_dot, order) @ rpy_dot)
    return rpy_dot, rpy_ddot


def attitude_error(R, R_d):
    """Attitude error e_R = 1/2 vee(R_d^T R - R^T R_d) of thesis (3.25) / (5.21) / (6.28).

    Args:
        R: current attitude R_WB (RotationMatrix or 3x3 array).
        R_d: desired attitude R_WD (RotationMatrix or 3x3 array).
    Returns:
        e_R (3,), dimensionless, expressed in the body frame B. |e_R| = sin(angle of R_d^T R).
    """
    R = as_rotation_matrix(R, "R")
    R_d = as_rotation_matrix(R_d, "R_d")
    return 0.5 * vee(R_d.T @ R - R.T @ R_d)


def angular_velocity_error(R, R_d, w, w_d):
    """Angular velocity error e_w = w - R^T R_d w_d of thesis (3.26) / (5.22) / (6.29) [rad/s, B].

    Args:
        R: current attitude R_WB; R_d: desired attitude R_WD (RotationMatrix or 3x3 arrays).
        w: current body angular velocity w_WB_B [rad/s]; w_d: desired w_WD_D [rad/s] (in frame D).
    """
    R = as_rotation_matrix(R, "R")
    R_d = as_rotation_matrix(R_d, "R_d")
    return as_vector(w, 3, "w") - R.T @ R_d @ as_vector(w_d, 3, "w_d")
