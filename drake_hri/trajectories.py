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
"""

import abc
import dataclasses
from math import comb, sqrt
from typing import Optional

import numpy as np
from numpy.polynomial import polynomial as npoly
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_hri.so3 import (
    as_vector,
    body_rates_from_euler,
    check_euler_order,
    euler_matrix,
    euler_rates_from_angular_velocity,
    rotation_from_euler,
    rpy_from_matrix,
)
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


def smooth_step(t, duration):
    """Minimum-snap step s(t / duration) and its time derivatives 1..4, as a (5,) array.

    Zero for t <= 0, one (derivatives zero) for t >= duration; continuous up to the 4th derivative.
    ``duration == 0`` is the unit step at t = 0 (only used for zero-length moves).
    """
    if duration < 0 or not np.isfinite(duration):
        raise ValueError(f"duration must be finite and >= 0, got {duration}")
    if t <= 0:
        return np.zeros(5)
    if t >= duration:
        return np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    return (_SMOOTH_STEP_DERIVATIVES @ (t / duration) ** _POWERS) / duration ** _ORDERS


def _smooth_step_integral(t, duration):
    """Integral of smooth_step(., duration) from 0 to t (duration > 0), in s."""
    if t <= 0:
        return 0.0
    if t >= duration:
        return duration * npoly.polyval(1.0, _SMOOTH_STEP_INTEGRAL) + (t - duration)
    return duration * npoly.polyval(t / duration, _SMOOTH_STEP_INTEGRAL)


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
    """A desired position p_d(t) (W) and attitude R_d(t) with derivatives (see the module docstring)."""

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
        q, q_dot, q_ddot = self.euler_angles(t)
        w, w_dot = body_rates_from_euler(q, q_dot, q_ddot, self.euler_order)
        if self.euler_order == "ZYX":
            # Keep the defining angles as given (no wrapping of yaw into (-pi, pi]).
            out = np.empty((5, 3))
            out[0], out[1], out[2], out[3], out[4] = q, q_dot, q_ddot, w, w_dot
            return out
        return attitude_reference_from_rotation(euler_matrix(q, self.euler_order), w, w_dot)

    def rotation(self, t):
        """Desired attitude R_WD(t) as a RotationMatrix."""
        return rotation_from_euler(self.euler_angles(t)[0], self.euler_order)


@dataclasses.dataclass(frozen=True, eq=False)
class HoverReference(Reference):
    """Constant position p [m, W] and constant attitude R_d = Rz(yaw) Ry(pitch) Rx(roll) [rad]."""

    p: np.ndarray
    yaw: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "p", _frozen(as_vector(self.p, 3, "p")))
        for name in ("yaw", "roll", "pitch"):
            object.__setattr__(self, name, finite(getattr(self, name), name))

    def position(self, t):
        _check_time(t)
        return np.vstack([self.p, np.zeros((4, 3))])

    def euler_angles(self, t):
        _check_time(t)
        return np.vstack([[self.roll, self.pitch, self.yaw], np.zeros((2, 3))])


@dataclasses.dataclass(frozen=True, eq=False)
class WaypointReference(Reference):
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

    def _segment(self, t):
        """(i, sigma): the segment under way or last finished and its blend s(t) with derivatives 1..4;
        (0, zeros) before the first move starts."""
        t = _check_time(t)
        i = int(np.searchsorted(self.segment_start_times, t, side="right")) - 1
        if i < 0:
            return 0, np.zeros(5)
        return i, smooth_step(t - self.segment_start_times[i], self.segment_durations[i])

    @staticmethod
    def _blend(start, end, sigma, rows):
        """Rows 0..rows-1 of (1 - s) start + s end and its derivatives (exact at s = 0 and s = 1)."""
        out = np.empty((rows, 3))
        out[0] = (1.0 - sigma[0]) * start + sigma[0] * end
        out[1:] = sigma[1:rows, None] * (end - start)
        return out

    def position(self, t):
        i, sigma = self._segment(t)
        return self._blend(self.points[i], self.points[i + 1], sigma, 5)

    def euler_angles(self, t):
        i, sigma = self._segment(t)
        return self._blend(self._angles[i], self._angles[i + 1], sigma, 3)


def _ramped_sinusoid(t, *, amplitude, frequency, phase, offset, ramp_time, start_time):
    """(5, n): offset + e(t - t0) A sin(w (t - t0) + phase) and its derivatives 1..4 (Leibniz rule).

    e is :func:`smooth_step` over ``ramp_time`` (e = 1 for all t if ramp_time == 0).
    """
    u = t - start_time
    envelope = smooth_step(u, ramp_time) if ramp_time > 0 else np.array([1.0, 0, 0, 0, 0])
    carrier = np.array([amplitude * frequency ** k * np.sin(frequency * u + phase + k * np.pi / 2)
                        for k in range(5)])
    result = np.array([sum(comb(k, j) * envelope[j] * carrier[k - j] for j in range(k + 1)) for k in range(5)])
    result[0] += offset
    return result


@dataclasses.dataclass(frozen=True, eq=False)
class SinusoidReference(Reference):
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

    def position(self, t):
        return _ramped_sinusoid(_check_time(t), amplitude=self.amplitude, frequency=self.frequency,
                                phase=self.phase, offset=self.offset, ramp_time=self.ramp_time,
                                start_time=self.start_time)

    def euler_angles(self, t):
        yaw = _ramped_sinusoid(_check_time(t), amplitude=self.yaw_amplitude, frequency=self.yaw_frequency,
                               phase=self.yaw_phase, offset=self.yaw_offset, ramp_time=self.ramp_time,
                               start_time=self.start_time)
        angles = np.zeros((3, 3))
        angles[:, 2] = yaw[:3]
        return angles


@dataclasses.dataclass(frozen=True, eq=False)
class CircleReference(Reference):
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

    @classmethod
    def thesis_sec_3_8_2(cls, *, center=(0.0, 0.0, 1.0), ramp_time=5.0, start_time=0.0):
        """Sec. 3.8.2: circle of 3 m diameter flown at 0.3 m/s (center height is not given: 1 m default)."""
        return cls(center, 1.5, 0.3, ramp_time=ramp_time, start_time=start_time)

    def _angle_derivatives(self, t):
        """Polar angle a and its derivatives 1..4 [rad, rad/s^k]."""
        rate = (-1.0 if self.clockwise else 1.0) * self.speed / self.radius
        u = t - self.start_time
        if self.ramp_time == 0:
            return np.array([self.phase + rate * u, rate, 0.0, 0.0, 0.0])
        envelope = smooth_step(u, self.ramp_time)
        return np.concatenate([[self.phase + rate * _smooth_step_integral(u, self.ramp_time)],
                               rate * envelope[:4]])

    def position(self, t):
        a = self._angle_derivatives(_check_time(t))
        x1, x2, x3, x4 = 1j * a[1:]
        bell = np.array([1.0, x1, x1 ** 2 + x2, x1 ** 3 + 3 * x1 * x2 + x3,
                         x1 ** 4 + 6 * x1 ** 2 * x2 + 4 * x1 * x3 + 3 * x2 ** 2 + x4])
        z = self.radius * np.exp(1j * a[0]) * bell
        result = np.column_stack([z.real, z.imag, np.zeros(5)])
        result[0] += self.center
        return result

    def euler_angles(self, t):
        _check_time(t)
        return np.array([[0.0, 0.0, self.yaw], np.zeros(3), np.zeros(3)])


class ReferenceSource(LeafSystem):
    """Publishes a :class:`Reference` evaluated at the context time (no state, no inputs).

    .. pydrake_system::

        name: ReferenceSource
        output_ports:
        - position_reference
        - attitude_reference

    Output ports (layouts in the module docstring):

    * ``position_reference`` (15): [p_d, pdot_d, pddot_d, jerk_d, snap_d], W frame, m and s.
    * ``attitude_reference`` (15): [rpy_d (ZYX), rpydot_d, rpyddot_d, w_d_D, wdot_d_D], rad and s.

    Args:
        reference: the :class:`Reference` to publish.
    """

    def __init__(self, reference):
        super().__init__()
        if not isinstance(reference, Reference):
            raise ValueError(f"reference must be a drake_hri.trajectories.Reference, got {type(reference).__name__}")
        self._reference = reference
        self._position_port = self.DeclareVectorOutputPort(
            "position_reference", POSITION_REFERENCE_SIZE, self._calc_position,
            prerequisites_of_calc={self.time_ticket()})
        self._attitude_port = self.DeclareVectorOutputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE, self._calc_attitude,
            prerequisites_of_calc={self.time_ticket()})

    @property
    def reference(self):
        """The wrapped Reference."""
        return self._reference

    def _calc_position(self, context, output):
        output.SetFromVector(self._reference.position(context.get_time()).reshape(-1))

    def _calc_attitude(self, context, output):
        output.SetFromVector(self._reference.attitude(context.get_time()).reshape(-1))
