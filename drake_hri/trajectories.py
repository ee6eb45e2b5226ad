"""Reference trajectories shared by every controller: rest-to-rest waypoints, hover, sinusoids, circles.

Every reference is a :class:`Reference` and publishes two vectors (see :class:`ReferenceSource`):

**Position reference** (size :data:`POSITION_REFERENCE_SIZE` = 15), all in the world frame W, SI units::

    [p_d (m), pdot_d (m/s), pddot_d (m/s^2), p3_d jerk (m/s^3), p4_d snap (m/s^4)]

``Reference.position(t)`` returns the same numbers as a (5, 3) array (row k = k-th derivative);
``position_reference.reshape(5, 3)`` recovers it. Slices: :data:`P_D`, :data:`PDOT_D`, :data:`PDDOT_D`,
:data:`P3_D`, :data:`P4_D`.

**Attitude reference** (size :data:`ATTITUDE_REFERENCE_SIZE` = 15) of the desired body frame D::

    [rpy_d (rad), rpydot_d (rad/s), rpyddot_d (rad/s^2), w_d (rad/s, in D), wdot_d (rad/s^2, in D)]

``rpy_d`` is always Drake's RollPitchYaw of R_WD, i.e. ZYX, R_d = Rz(psi) Ry(theta) Rx(phi) (2.2), whatever
Euler order the reference was *defined* in, so :func:`attitude_reference_to_rotation` rebuilds R_d from the
vector alone; :func:`attitude_reference_from_rotation` builds the block from (R_d, w_d, wdot_d), e.g. for an
attitude produced by another system. ``w_d = vee(R_d^T dR_d/dt)`` and ``wdot_d = d(w_d)/dt`` are exact.
``Reference.attitude(t)`` returns the (5, 3) array, ``Reference.rotation(t)`` the RotationMatrix R_d.
A quadrotor uses yaw only: :data:`YAW_D`, :data:`YAWDOT_D`, :data:`YAWDDOT_D` index psi_d and its rates.

Rest-to-rest motions use the minimum-snap polynomial ``s(tau) = 126 tau^5 - 420 tau^6 + 540 tau^7
- 315 tau^8 + 70 tau^9`` (s(0) = 0, s(1) = 1, derivatives 1..4 zero at both ends), whose peak slope
:data:`PEAK_VELOCITY` = s'(1/2) and peak curvature :data:`PEAK_ACCELERATION` = |s''(1/2 -+ 1/sqrt(28))| give
the shortest duration meeting velocity and acceleration limits in closed form (:func:`rest_to_rest_duration`).

**Evaluation.** Each reference type has one ``numba`` kernel (:func:`drake_hri.systems_util.kernel`) that
writes, for a time t, the position block, the attitude block and the defining Euler angles with their two
rates in one pass; ``position``, ``attitude`` and ``euler_angles`` read that block, and
:class:`ReferenceSource` publishes it without Python arithmetic per tick: a constant reference from one
system whose outputs are computed once, the position of waypoints flown at a constant attitude from a
``TrajectorySource`` of the same degree-9 ``PiecewisePolynomial`` (the attitude a ``ConstantVectorSource``),
else from the kernel, evaluated once per time into one output that a ``Demultiplexer`` splits.
"""

import abc
import dataclasses
import math
from math import comb, sqrt
from typing import Optional

import numpy as np
from numpy.polynomial import polynomial as npoly
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_hri.so3 import (
    PITCH_SINGULARITY_MARGIN,
    as_vector,
    body_rates_into,
    check_euler_order,
    elementary_rotation,
    euler_axes,
    euler_rates_from_angular_velocity,
    matmul3,
    matvec3,
    rate_matrix,
    rate_matrix_dot,
    rotation_from_euler,
    rpy_from_entries,
    rpy_from_matrix,
)
from drake_hri.systems_util import kernel, prefixed
from drake_hri.validation import finite, non_negative, positive

POSITION_REFERENCE_SIZE = 15
P_D = slice(0, 3)
PDOT_D = slice(3, 6)
PDDOT_D = slice(6, 9)
P3_D = slice(9, 12)
P4_D = slice(12, 15)

ATTITUDE_REFERENCE_SIZE = 15
RPY_D = slice(0, 3)
RPYDOT_D = slice(3, 6)
RPYDDOT_D = slice(6, 9)
W_D = slice(9, 12)
WDOT_D = slice(12, 15)
YAW_D = 2
YAWDOT_D = 5
YAWDDOT_D = 8

#: Coefficients (ascending powers) of the minimum-snap rest-to-rest polynomial s(tau).
_SMOOTH_STEP = np.array([0, 0, 0, 0, 0, 126, -420, 540, -315, 70], dtype=float)
#: Row k: coefficients of d^k s / d tau^k (ascending powers, zero padded), so M @ tau^[0..9] = s^(0..4)(tau).
_SMOOTH_STEP_DERIVATIVES = np.array([np.pad(npoly.polyder(_SMOOTH_STEP, k), (0, k)) for k in range(5)])
_POWERS = np.arange(10)
_ORDERS = np.arange(5)
_SMOOTH_STEP_INTEGRAL = npoly.polyint(_SMOOTH_STEP)
#: max s'(tau) = s'(1/2) = 630 / 2^8.
PEAK_VELOCITY = 630.0 / 256.0
#: max |s''(tau)|, reached at tau = 1/2 -+ 1/sqrt(28): 5040 (1/sqrt(28)) (3/14)^3.
PEAK_ACCELERATION = 5040.0 / sqrt(28.0) * (3.0 / 14.0) ** 3

#: Layout of a kernel's block: position reference, attitude reference, then the defining Euler angles
#: [q; q_dot; q_ddot] in the reference's ``euler_order`` (rows of 3).
_A0 = POSITION_REFERENCE_SIZE
_E0 = _A0 + ATTITUDE_REFERENCE_SIZE
_BLOCK_SIZE = _E0 + 9
_ZYX_AXES = euler_axes("ZYX")
#: |cos(pitch)| below this: R_d is at the ZYX singularity, where T(rpy) (2.9) does not exist.
_SINGULAR_COS = math.sin(PITCH_SINGULARITY_MARGIN)
_BINOMIAL = np.array([[comb(k, j) for j in range(5)] for k in range(5)], dtype=float)


@kernel
def _smooth_step_into(u, duration, out):
    """Writes smooth_step(u, duration) into out (5,)."""
    out[:] = 0.0
    if u <= 0:
        return
    if u >= duration:
        out[0] = 1.0
        return
    tau = u / duration
    for k in range(5):
        value = 0.0
        for j in range(10):
            value += _SMOOTH_STEP_DERIVATIVES[k, j] * math.pow(tau, j)
        out[k] = value / math.pow(duration, k)


@kernel
def _smooth_step_integral(u, duration):
    """Integral of smooth_step(., duration) from 0 to u (duration > 0), in s (Horner, as numpy's polyval)."""
    if u <= 0:
        return 0.0
    tau, extra = (1.0, u - duration) if u >= duration else (u / duration, 0.0)
    c = _SMOOTH_STEP_INTEGRAL
    value = c[-1]
    for i in range(len(c) - 2, -1, -1):
        value = c[i] + value * tau
    return duration * value + extra


@kernel
def _attitude_from_euler(axes, out):
    """Fills the attitude block of ``out`` from its defining Euler angles (order ``axes``); False at the ZYX
    singularity of a non-ZYX reference.

    w_d = E q_dot, wdot_d = E q_ddot + dE/dt q_dot; a ZYX reference publishes q as defined, another order
    publishes Drake's RollPitchYaw of R_d and the ZYX rates through T = E^-1 in closed form (2.9)."""
    e = _E0
    q, q_dot, q_ddot = out[e:e + 3], out[e + 3:e + 6], out[e + 6:e + 9]
    a = _A0
    w, w_dot = out[a + 9:a + 12], out[a + 12:a + 15]
    body_rates_into(q, q_dot, q_ddot, axes, w, w_dot)
    if axes[0] == 2 and axes[1] == 1 and axes[2] == 0:
        for i in range(9):
            out[a + i] = out[e + i]
        return True
    R = np.eye(3)
    for n in range(3):
        R = matmul3(R, elementary_rotation(axes[n], q[axes[n]]))
    roll, pitch, yaw = rpy_from_entries(R[0, 0], R[1, 0], R[2, 0], R[2, 1], R[2, 2])
    rpy = np.empty(3)
    rpy[0], rpy[1], rpy[2] = roll, pitch, yaw
    if abs(math.cos(pitch)) < _SINGULAR_COS:
        return False
    sp, cp = math.sin(roll), math.cos(roll)
    tt, sec = math.tan(pitch), 1.0 / math.cos(pitch)
    T = np.empty((3, 3))
    T[0, 0], T[0, 1], T[0, 2] = 1.0, sp * tt, cp * tt
    T[1, 0], T[1, 1], T[1, 2] = 0.0, cp, -sp
    T[2, 0], T[2, 1], T[2, 2] = 0.0, sp * sec, cp * sec
    rpy_dot = matvec3(T, w)
    E_zyx = rate_matrix(rpy, _ZYX_AXES)
    from_rates = matvec3(rate_matrix_dot(E_zyx, rpy_dot, _ZYX_AXES), rpy_dot)
    for i in range(3):
        from_rates[i] = w_dot[i] - from_rates[i]
    rpy_ddot = matvec3(T, from_rates)
    for i in range(3):
        out[a + i], out[a + 3 + i], out[a + 6 + i] = rpy[i], rpy_dot[i], rpy_ddot[i]
    return True


@kernel
def _hover_kernel(t, p, rpy, out):
    """HoverReference: p and [roll, pitch, yaw] held, every rate zero."""
    out[:] = 0.0
    for i in range(3):
        out[i], out[_E0 + i] = p[i], rpy[i]
    return _attitude_from_euler(_ZYX_AXES, out)


@kernel
def _blend_into(x, i, sigma, rows, out, offset):
    """Rows 0..rows-1 of (1 - s) x_i + s x_(i+1) and s^(k) (x_(i+1) - x_i) into out[offset:] (exact at s = 0
    and s = 1)."""
    for a in range(3):
        start, end = x[i, a], x[i + 1, a]
        out[offset + a] = (1.0 - sigma[0]) * start + sigma[0] * end
        for k in range(1, rows):
            out[offset + 3 * k + a] = sigma[k] * (end - start)


@kernel
def _waypoint_kernel(t, starts, durations, points, angles, axes, out):
    """WaypointReference: segment i = the last started (0 before the first), blended by s(t - t_i) with
    (1 - s) x_i + s x_(i+1) and s^(k) (x_(i+1) - x_i), for the position and the Euler angles alike."""
    i = np.searchsorted(starts, t, side="right") - 1
    sigma = np.zeros(5)
    if i < 0:
        i = 0
    else:
        _smooth_step_into(t - starts[i], durations[i], sigma)
    # Rows and offsets as int64, not literals: each literal pair would compile _blend_into once more.
    _blend_into(points, i, sigma, np.int64(5), out, np.int64(0))
    _blend_into(angles, i, sigma, np.int64(3), out, np.int64(_E0))
    return _attitude_from_euler(axes, out)


@kernel
def _sinusoid_kernel(t, amplitude, frequency, phase, offset, ramp_time, start_time, out):
    """SinusoidReference: channels x, y, z, yaw of offset + e(u) A sin(w u + phase), u = t - t0, and their
    derivatives by the Leibniz rule (the k-th derivative of the carrier is A w^k sin(w u + phase + k pi/2))."""
    u = t - start_time
    envelope = np.zeros(5)
    if ramp_time > 0:
        _smooth_step_into(u, ramp_time, envelope)
    else:
        envelope[0] = 1.0
    out[:] = 0.0
    carrier = np.empty(5)
    for a in range(4):
        for k in range(5):
            carrier[k] = amplitude[a] * math.pow(frequency[a], k) * math.sin(
                frequency[a] * u + phase[a] + k * np.pi / 2)
        for k in range(5 if a < 3 else 3):
            value = 0.0
            for j in range(k + 1):
                value += _BINOMIAL[k, j] * envelope[j] * carrier[k - j]
            if k == 0:
                value += offset[a]
            out[3 * k + a if a < 3 else _E0 + 3 * k + 2] = value
    return _attitude_from_euler(_ZYX_AXES, out)


@kernel
def _circle_kernel(t, center, radius, rate, phase, yaw, ramp_time, start_time, out):
    """CircleReference: derivatives of center + radius exp(i a(t)) through the complete Bell polynomials of
    i a', i a'', ... (Faa di Bruno), a = phase + rate * integral of the ramp."""
    u = t - start_time
    a = np.zeros(5)
    if ramp_time == 0:
        a[0], a[1] = phase + rate * u, rate
    else:
        envelope = np.empty(5)
        _smooth_step_into(u, ramp_time, envelope)
        a[0] = phase + rate * _smooth_step_integral(u, ramp_time)
        for k in range(4):
            a[1 + k] = rate * envelope[k]
    x1, x2, x3, x4 = 1j * a[1], 1j * a[2], 1j * a[3], 1j * a[4]
    bell = (1.0 + 0j, x1, x1 * x1 + x2, x1 * x1 * x1 + 3 * x1 * x2 + x3,
            (x1 * x1) * (x1 * x1) + 6 * (x1 * x1) * x2 + 4 * x1 * x3 + 3 * (x2 * x2) + x4)
    rotation = radius * complex(math.cos(a[0]), math.sin(a[0]))
    out[:] = 0.0
    for k in range(5):
        z = rotation * bell[k]
        out[3 * k], out[3 * k + 1] = z.real, z.imag
    for i in range(3):
        out[i] += center[i]
    out[_E0 + 2] = yaw
    return _attitude_from_euler(_ZYX_AXES, out)


def smooth_step(t, duration):
    """Minimum-snap step s(t / duration) and its time derivatives 1..4, as a (5,) array.

    Zero for t <= 0, one (derivatives zero) for t >= duration; continuous up to the 4th derivative.
    ``duration == 0`` is the unit step at t = 0 (only used for zero-length moves).
    """
    if duration < 0 or not np.isfinite(duration):
        raise ValueError(f"duration must be finite and >= 0, got {duration}")
    out = np.empty(5)
    _smooth_step_into(float(t), float(duration), out)
    return out


def rest_to_rest_duration(distance, v_max, a_max):
    """Shortest duration [s] of a minimum-snap rest-to-rest move of ``distance`` with |v| <= v_max, |a| <= a_max.

    Peak speed is PEAK_VELOCITY d / T and peak acceleration PEAK_ACCELERATION d / T^2, so
    T = max(PEAK_VELOCITY d / v_max, sqrt(PEAK_ACCELERATION d / a_max)); the larger term is the binding limit.
    """
    if distance == 0:
        return 0.0
    return max(PEAK_VELOCITY * distance / v_max, sqrt(PEAK_ACCELERATION * distance / a_max))


def attitude_reference_to_rotation(attitude_reference):
    """Desired attitude R_WD (RotationMatrix) from an attitude reference vector (size 15) or (5, 3) array."""
    vector = np.asarray(attitude_reference, dtype=float).reshape(-1)
    rpy = as_vector(vector, ATTITUDE_REFERENCE_SIZE, "attitude_reference")[RPY_D]
    return RollPitchYaw(rpy).ToRotationMatrix()


def attitude_reference_from_rotation(R_d, w_d, w_d_dot):
    """(5, 3) attitude reference block from R_WD (RotationMatrix), w_d and its derivative (rad/s, in D).

    rpy_d is RollPitchYaw(R_d) (yaw in (-pi, pi]); the ZYX rates follow from (2.9):
    rpydot_d = T w_d, rpyddot_d = T (wdot_d - dE/dt rpydot_d). ``.reshape(-1)`` gives the port vector.
    Raises ValueError if R_d is within PITCH_SINGULARITY_MARGIN of |pitch| = pi/2.
    """
    rpy = rpy_from_matrix(R_d.matrix() if isinstance(R_d, RotationMatrix) else R_d)
    rpy_dot, rpy_ddot = euler_rates_from_angular_velocity(rpy, w_d, w_d_dot)
    out = np.empty((5, 3))
    out[0], out[1], out[2], out[3], out[4] = rpy, rpy_dot, rpy_ddot, w_d, w_d_dot
    return out


def _check_time(t):
    return finite(t, "t")


def _frozen(array):
    """A read-only copy of ``array`` (never freezes the caller's array)."""
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


class Reference(abc.ABC):
    """A desired position p_d(t) (W) and attitude R_d(t) with derivatives (see the module docstring).

    A subclass defines :meth:`position` and :meth:`euler_angles`; :meth:`attitude` follows from them (2.9).
    The library's four types instead read every number from their compiled kernel, and only those can be
    published by :class:`ReferenceSource`; a reference written in Python (``design.RollPitchSinusoidReference``)
    serves analyses that sample it.
    """

    #: Euler order in which :meth:`euler_angles` is expressed ("ZYX" = thesis (2.2)).
    euler_order = "ZYX"

    @abc.abstractmethod
    def position(self, t):
        """(5, 3) array: p_d, pdot_d, pddot_d, jerk, snap at time t [s], in W, SI units."""

    @abc.abstractmethod
    def euler_angles(self, t):
        """(3, 3) array: defining Euler angles [phi, theta, psi] in ``euler_order`` and their 1st, 2nd rates."""

    def attitude(self, t):
        """(5, 3) array: rpy_d (ZYX), rpydot_d, rpyddot_d, w_d (in D), wdot_d (in D), rad and s.

        For a non-ZYX ``euler_order`` the ZYX rates need T(rpy) (2.9): ValueError if R_d reaches
        |pitch| >= pi/2 - PITCH_SINGULARITY_MARGIN.
        """
        check_euler_order(self.euler_order, "euler_order")
        out = np.empty(_BLOCK_SIZE)
        out[_E0:] = np.asarray(self.euler_angles(t), dtype=float).reshape(-1)
        if not _attitude_from_euler(euler_axes(self.euler_order), out):
            raise ValueError(f"{type(self).__name__} at t = {t} s: R_d is at the ZYX pitch singularity "
                             f"(|pitch| must stay below pi/2 - {PITCH_SINGULARITY_MARGIN})")
        return out[_A0:_E0].reshape(5, 3)

    def rotation(self, t):
        """Desired attitude R_WD(t) as a RotationMatrix."""
        return rotation_from_euler(self.euler_angles(t)[0], self.euler_order)


class _CompiledReference(Reference):
    """A Reference whose numbers all come from its type's kernel: ``_compile(kernel, *arguments)`` (in
    ``__post_init__``) binds ``kernel(t, *arguments, out)``, which fills the block (position, attitude,
    defining Euler angles) and returns False at the attitude's ZYX singularity."""

    def _compile(self, function, *arguments):
        object.__setattr__(self, "_kernel_call", (function, arguments))

    def _evaluate_into(self, t, out):
        """Writes the block at time t [s] into out (size 39)."""
        function, arguments = self._kernel_call
        if not function(t, *arguments, out):
            raise ValueError(
                f"{type(self).__name__} at t = {t} s: R_d is at the ZYX pitch singularity, where T(rpy) (2.9) "
                f"does not exist (|pitch| must stay below pi/2 - {PITCH_SINGULARITY_MARGIN})")

    def _block(self, t):
        out = np.empty(_BLOCK_SIZE)
        self._evaluate_into(_check_time(t), out)
        return out

    def position(self, t):
        return self._block(t)[:_A0].reshape(5, 3)

    def attitude(self, t):
        return self._block(t)[_A0:_E0].reshape(5, 3)

    def euler_angles(self, t):
        return self._block(t)[_E0:].reshape(3, 3)

    def _drake_sources(self):
        """(position, attitude) as a constant vector or a Trajectory each when Drake's C++ systems reproduce
        them, else None (the kernel publishes both)."""
        return None


@dataclasses.dataclass(frozen=True, eq=False)
class HoverReference(_CompiledReference):
    """Constant position p [m, W] and constant attitude R_d = Rz(yaw) Ry(pitch) Rx(roll) [rad]."""

    p: np.ndarray
    yaw: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "p", _frozen(as_vector(self.p, 3, "p")))
        for name in ("yaw", "roll", "pitch"):
            object.__setattr__(self, name, finite(getattr(self, name), name))
        self._compile(_hover_kernel, self.p, np.array([self.roll, self.pitch, self.yaw]))

    def _drake_sources(self):
        return self.position(0.0).reshape(-1), self.attitude(0.0).reshape(-1)


@dataclasses.dataclass(frozen=True, eq=False)
class WaypointReference(_CompiledReference):
    """Rest-to-rest minimum-snap moves through waypoints, position along straight lines.

    Segment i moves from waypoint i to i+1 in position (straight line) and in the Euler angles
    (component-wise, in ``euler_order``) together, both following p = (1 - s) p_i + s p_{i+1} with the
    same s(t) (:func:`smooth_step`), so every derivative 1..4 is zero at each waypoint. Its duration is the
    smallest meeting every limit (:func:`rest_to_rest_duration`): the linear speed |pdot| <= v_max and
    |pddot| <= a_max (Euclidean norms, m/s and m/s^2), and each Euler angle rate |q_dot_k| <= rpy_rate_max,
    |q_ddot_k| <= rpy_accel_max (rad/s, rad/s^2). A limit may be None only if nothing it bounds moves.

    Timeline: at waypoint 0 until ``start_time``, then move 0 -> 1, hold ``dwell`` s, move 1 -> 2, ...,
    and stay at the last waypoint afterwards.

    Args:
        points: (N, 3) waypoints [m, W], N >= 2.
        yaws: optional (N,) yaw angles [rad] (roll = pitch = 0); exclusive with ``rpys``.
        rpys: optional (N, 3) Euler angles [phi, theta, psi] [rad] in ``euler_order``.
        v_max, a_max: linear speed [m/s] and acceleration [m/s^2] limits (> 0 or None).
        rpy_rate_max, rpy_accel_max: Euler angle rate [rad/s] and acceleration [rad/s^2] limits (> 0 or None).
        dwell: rest [s] at each intermediate waypoint (>= 0).
        start_time: time [s] the first move starts.
        euler_order: "ZYX" (default, thesis (2.2)) or e.g. "XYZ" (R_d = Rx Ry Rz, thesis Sec. 5.5.1).
    """

    points: np.ndarray
    _: dataclasses.KW_ONLY
    yaws: Optional[np.ndarray] = None
    rpys: Optional[np.ndarray] = None
    v_max: Optional[float] = None
    a_max: Optional[float] = None
    rpy_rate_max: Optional[float] = None
    rpy_accel_max: Optional[float] = None
    dwell: float = 0.0
    start_time: float = 0.0
    euler_order: str = "ZYX"

    def __post_init__(self):
        points = np.asarray(self.points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 2:
            raise ValueError(f"points must have shape (N, 3) with N >= 2, got shape {points.shape}")
        if not np.all(np.isfinite(points)):
            raise ValueError(f"points must be finite, got {points}")
        n = points.shape[0]
        if self.yaws is not None and self.rpys is not None:
            raise ValueError("give at most one of yaws and rpys, got both")
        if self.yaws is not None:
            angles = np.zeros((n, 3))
            angles[:, 2] = as_vector(self.yaws, n, "yaws")
        elif self.rpys is not None:
            angles = np.asarray(self.rpys, dtype=float)
            if angles.shape != (n, 3) or not np.all(np.isfinite(angles)):
                raise ValueError(f"rpys must be a finite array of shape ({n}, 3), got {angles}")
        else:
            angles = np.zeros((n, 3))
        check_euler_order(self.euler_order, "euler_order")
        limits = {name: positive(getattr(self, name), name, allow_none=True)
                  for name in ("v_max", "a_max", "rpy_rate_max", "rpy_accel_max")}
        dwell = non_negative(self.dwell, "dwell")
        start_time = finite(self.start_time, "start_time")

        durations = np.zeros(n - 1)
        for i in range(n - 1):
            distance = np.linalg.norm(points[i + 1] - points[i])
            angle = np.max(np.abs(angles[i + 1] - angles[i]))
            for moved, (v_name, a_name) in ((distance, ("v_max", "a_max")),
                                            (angle, ("rpy_rate_max", "rpy_accel_max"))):
                for name in (v_name, a_name):
                    if moved > 0 and limits[name] is None:
                        raise ValueError(f"{name} must be given (> 0): segment {i} moves by {moved}, got None")
            durations[i] = max(rest_to_rest_duration(distance, limits["v_max"], limits["a_max"]),
                               rest_to_rest_duration(angle, limits["rpy_rate_max"], limits["rpy_accel_max"]))
        starts = start_time + np.concatenate([[0.0], np.cumsum(durations[:-1] + dwell)])

        for name, value in limits.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "points", _frozen(points))
        object.__setattr__(self, "yaws", None if self.yaws is None else _frozen(angles[:, 2].copy()))
        object.__setattr__(self, "rpys", None if self.rpys is None else _frozen(angles))
        object.__setattr__(self, "dwell", dwell)
        object.__setattr__(self, "start_time", start_time)
        # Derived data, not dataclass fields (so YAML round trips see only the inputs).
        object.__setattr__(self, "_angles", _frozen(angles))
        object.__setattr__(self, "_starts", _frozen(starts))
        object.__setattr__(self, "_durations", _frozen(durations))
        self._compile(_waypoint_kernel, self._starts, self._durations, self.points, self._angles,
                      euler_axes(self.euler_order))

    @property
    def waypoint_angles(self):
        """(N, 3) Euler angles [rad] of the waypoints in ``euler_order`` (from yaws, rpys or zeros)."""
        return self._angles

    @property
    def segment_start_times(self):
        """(N-1,) times [s] at which each segment's move starts."""
        return self._starts

    @property
    def segment_durations(self):
        """(N-1,) move durations [s] (0 for a segment that moves nothing)."""
        return self._durations

    @property
    def end_time(self):
        """Time [s] the last waypoint is reached."""
        return float(self.segment_start_times[-1] + self.segment_durations[-1])

    @classmethod
    def thesis_sec_5_5_1(cls, *, start_time=0.0):
        """Sec. 5.5.1: hold p = 0 and reorient to roll -12, pitch 12, yaw 15 deg, R_d = Rx Ry Rz,
        Euler rates <= 5 deg/s and accelerations <= 2.5 deg/s^2."""
        return cls(np.zeros((2, 3)), rpys=np.deg2rad([[0, 0, 0], [-12, 12, 15]]),
                   rpy_rate_max=np.deg2rad(5.0), rpy_accel_max=np.deg2rad(2.5),
                   start_time=start_time, euler_order="XYZ")

    @classmethod
    def thesis_sec_5_5_2(cls, *, start_time=0.0, dwell=0.0):
        """Sec. 5.5.2: the seven 6-DoF vertices V1..V7, 0.3 m/s, 0.2 m/s^2, 15 deg/s, 5 deg/s^2 (ZYX)."""
        points = [[0, 0, 0], [2, 0, 0], [2, 3, 0], [2, 3, 1], [2, 0, 1], [2, 0, 0], [0, 0, 0]]
        rpys_deg = [[0, 0, 0], [-18, 0, 0], [-18, 12, 0], [-18, 12, 9], [-18, 12, 0], [-18, 0, 0], [0, 0, 0]]
        return cls(points, rpys=np.deg2rad(rpys_deg), v_max=0.3, a_max=0.2,
                   rpy_rate_max=np.deg2rad(15.0), rpy_accel_max=np.deg2rad(5.0),
                   start_time=start_time, dwell=dwell)

    def _drake_sources(self):
        """A constant attitude: the position is constant too, or a PiecewisePolynomial (hold, then per segment
        p_i + (p_(i+1) - p_i) s((t - t_i) / T_i) in the local time t - t_i, then the dwell's hold)."""
        if np.any(self._angles != self._angles[0]):
            return None
        attitude = self.attitude(0.0).reshape(-1)
        points, starts, durations = self.points, self._starts, self._durations
        if np.all(points == points[0]):
            return self.position(0.0).reshape(-1), attitude

        def hold(p):
            return np.array([[Polynomial(float(x))] for x in p])

        polynomials, breaks = [hold(points[0])], [starts[0] - 1.0, starts[0]]
        n = len(durations)
        for i in range(n):
            end = starts[i] + durations[i]
            after = starts[i + 1] if i + 1 < n else end + 1.0   # the next move, or one held second
            if durations[i] > 0:
                coefficients = _SMOOTH_STEP / durations[i] ** _POWERS   # of (t - t_i)^k
                polynomials.append(np.array([[Polynomial(np.concatenate([[points[i, a]],
                                                                         d * coefficients[1:]]))]
                                             for a, d in enumerate(points[i + 1] - points[i])]))
                # a rest shorter than the trajectory's time resolution is absorbed by the move
                breaks.append(end if after - end > 1e-9 else after)
            if after > breaks[-1]:
                polynomials.append(hold(points[i + 1]))
                breaks.append(after)
        return PiecewisePolynomial(polynomials, breaks), attitude


@dataclasses.dataclass(frozen=True, eq=False)
class SinusoidReference(_CompiledReference):
    """Per-axis sinusoid p_d = offset + e(t - t0) A sin(w (t - t0) + phase) in W, optionally with yaw too.

    With ``ramp_time > 0`` the envelope e(u) = smooth_step(u, ramp_time) makes the reference start from rest
    at ``offset`` at ``start_time`` (continuous up to snap) and reach the full sinusoid after ramp_time;
    with ``ramp_time == 0`` it is the plain sinusoid for every t. Yaw follows the same law with scalar
    yaw_* parameters; roll and pitch are zero.

    Args:
        amplitude [m], frequency [rad/s] (>= 0), phase [rad], offset [m]: (3,) arrays, W frame.
        yaw_amplitude [rad], yaw_frequency [rad/s] (>= 0), yaw_phase [rad], yaw_offset [rad]: scalars.
        ramp_time [s] (>= 0), start_time [s].
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    _: dataclasses.KW_ONLY
    yaw_amplitude: float = 0.0
    yaw_frequency: float = 0.0
    yaw_phase: float = 0.0
    yaw_offset: float = 0.0
    ramp_time: float = 0.0
    start_time: float = 0.0

    def __post_init__(self):
        for name in ("amplitude", "frequency", "phase", "offset"):
            object.__setattr__(self, name, _frozen(as_vector(getattr(self, name), 3, name)))
        if np.any(self.frequency < 0):
            raise ValueError(f"frequency must be >= 0 rad/s, got {self.frequency}")
        for name in ("yaw_amplitude", "yaw_phase", "yaw_offset", "start_time"):
            object.__setattr__(self, name, finite(getattr(self, name), name))
        for name in ("yaw_frequency", "ramp_time"):
            object.__setattr__(self, name, non_negative(getattr(self, name), name))
        channels = [np.append(getattr(self, name), getattr(self, f"yaw_{name}"))
                    for name in ("amplitude", "frequency", "phase", "offset")]
        self._compile(_sinusoid_kernel, *channels, self.ramp_time, self.start_time)


@dataclasses.dataclass(frozen=True, eq=False)
class CircleReference(_CompiledReference):
    """Horizontal circle p_d = center + radius [cos a(t), sin a(t), 0] at constant speed, constant yaw.

    The polar angle is a(t) = phase +- (speed / radius) integral e, with e = smooth_step(t - t0, ramp_time)
    when ``ramp_time > 0`` (at rest at the phase point before ``start_time``, continuous up to snap, full
    speed after ramp_time) and e = 1 for all t when ``ramp_time == 0``. Derivatives of
    radius exp(i a) use the complete Bell polynomials of i a', i a'', ...

    Args:
        center [m, W] (3,), radius [m] (> 0), speed [m/s] (> 0), phase [rad] (angle at start),
        clockwise (seen from +z), yaw [rad], ramp_time [s] (>= 0), start_time [s].
    """

    center: np.ndarray
    radius: float
    speed: float
    _: dataclasses.KW_ONLY
    phase: float = 0.0
    clockwise: bool = False
    yaw: float = 0.0
    ramp_time: float = 0.0
    start_time: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "center", _frozen(as_vector(self.center, 3, "center")))
        object.__setattr__(self, "radius", positive(self.radius, "radius"))
        object.__setattr__(self, "speed", positive(self.speed, "speed"))
        for name in ("phase", "yaw", "start_time"):
            object.__setattr__(self, name, finite(getattr(self, name), name))
        object.__setattr__(self, "ramp_time", non_negative(self.ramp_time, "ramp_time"))
        if not isinstance(self.clockwise, bool):
            raise ValueError(f"clockwise must be a bool, got {self.clockwise!r}")
        rate = (-1.0 if self.clockwise else 1.0) * self.speed / self.radius
        self._compile(_circle_kernel, self.center, self.radius, rate, self.phase, self.yaw, self.ramp_time,
                      self.start_time)

    @classmethod
    def thesis_sec_3_8_2(cls, *, center=(0.0, 0.0, 1.0), ramp_time=5.0, start_time=0.0):
        """Sec. 3.8.2: circle of 3 m diameter flown at 0.3 m/s (center height is not given: 1 m default)."""
        return cls(center, 1.5, 0.3, ramp_time=ramp_time, start_time=start_time)


class _CompiledReferenceOutput(LeafSystem):
    """The kernel's block of a :class:`Reference` at the context time (one output, its cache entry).

    .. pydrake_system::

        name: _CompiledReferenceOutput
        output_ports:
        - block
    """

    def __init__(self, reference):
        super().__init__()
        self._evaluate_into = reference._evaluate_into
        self.DeclareVectorOutputPort("block", _BLOCK_SIZE, self._calc, prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        self._evaluate_into(context.get_time(), output.get_mutable_value())


class _ConstantReference(LeafSystem):
    """A constant reference's two outputs, computed at their first evaluation and never invalidated (no
    prerequisites): one leaf system instead of two ``ConstantVectorSource`` systems, whose outputs every time
    change invalidates.

    .. pydrake_system::

        name: _ConstantReference
        output_ports:
        - position_reference
        - attitude_reference
    """

    def __init__(self, position: np.ndarray, attitude: np.ndarray):
        super().__init__()
        self._values = (np.array(position, dtype=float), np.array(attitude, dtype=float))
        for k, name in enumerate(("position_reference", "attitude_reference")):
            self.DeclareVectorOutputPort(name, self._values[k].size,
                                         lambda context, output, k=k: self._write(k, output),
                                         prerequisites_of_calc={self.nothing_ticket()})

    def _write(self, k: int, output) -> None:
        output.SetFromVector(self._values[k])


class ReferenceSystems:
    """The Drake systems of a :class:`ReferenceSource`, added to a builder (``AddVehicleLoop`` adds them to the
    loop's builder: a nested Diagram adds its own dependency tracking to every integrator stage), with its
    two outputs ``position_reference_output`` and ``attitude_reference_output``.

    Args:
        builder: where the systems go, named ``<prefix>/<role>`` (no prefix: the bare roles).
        reference: as for :class:`ReferenceSource`.
    """

    def __init__(self, builder: DiagramBuilder, prefix: str, reference):
        if not isinstance(reference, _CompiledReference):
            raise ValueError(f"reference must be a drake_hri.trajectories.Reference with a compiled kernel "
                             f"(HoverReference, WaypointReference, SinusoidReference or CircleReference), got "
                             f"{type(reference).__name__}")
        self.reference = reference
        name = prefixed(prefix)
        sources = reference._drake_sources()
        if sources is None:
            block = builder.AddNamedSystem(name("kernel"), _CompiledReferenceOutput(reference))
            split = builder.AddNamedSystem(name("split"), Demultiplexer([_A0, _E0 - _A0, _BLOCK_SIZE - _E0]))
            builder.Connect(block.get_output_port(), split.get_input_port())
            ports = split.get_output_port(0), split.get_output_port(1)
        elif not any(isinstance(value, PiecewisePolynomial) for value in sources):
            constant = builder.AddNamedSystem(name("constant"), _ConstantReference(*sources))
            ports = constant.get_output_port(0), constant.get_output_port(1)
        else:
            ports = []
            for role, value in zip(("position", "attitude"), sources):
                system = (TrajectorySource(value, output_derivative_order=4) if isinstance(value, PiecewisePolynomial)
                          else ConstantVectorSource(value))
                ports.append(builder.AddNamedSystem(name(role), system).get_output_port())
        self.position_reference_output, self.attitude_reference_output = ports


class ReferenceSource(Diagram):
    """Publishes a :class:`Reference` evaluated at the context time (no state, no inputs).

    .. pydrake_system::

        name: ReferenceSource
        output_ports:
        - position_reference
        - attitude_reference

    Output ports (layouts in the module docstring):

    * ``position_reference`` (15): [p_d, pdot_d, pddot_d, jerk_d, snap_d], W frame, m and s.
    * ``attitude_reference`` (15): [rpy_d (ZYX), rpydot_d, rpyddot_d, w_d_D, wdot_d_D], rad and s.

    Inside, one system of two constant outputs (computed once), ``TrajectorySource`` (derivatives 0..4) and
    ``ConstantVectorSource`` where they reproduce the reference, else the type's kernel evaluated once per
    time into one output split by a ``Demultiplexer``.

    Args:
        reference: the :class:`HoverReference`, :class:`WaypointReference`, :class:`SinusoidReference` or
            :class:`CircleReference` to publish.
    """

    def __init__(self, reference):
        super().__init__()
        builder = DiagramBuilder()
        systems = ReferenceSystems(builder, "", reference)
        self._reference = reference
        builder.ExportOutput(systems.position_reference_output, "position_reference")
        builder.ExportOutput(systems.attitude_reference_output, "attitude_reference")
        builder.BuildInto(self)

    @property
    def reference(self):
        """The wrapped Reference."""
        return self._reference
