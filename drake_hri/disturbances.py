"""External wrenches on the vehicle: scheduled force/torque steps (and, below, wind and human contact).

Every source outputs a list of ``ExternallyAppliedSpatialForce`` for the plant's external-force input and
publishes its ground truth for logs as ``wrench_true = [f_W (N, world frame); tau_B (N m, about the centre
of mass, body frame)]`` -- the total effect at the centre of mass, including ``p x f`` of forces applied at
an offset point.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
import typing

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from drake_hri.plant import STATE_SIZE, write_thesis_state
from drake_hri.so3 import rotation_zyx_into
from drake_hri.systems_util import kernel

FRAMES = ("W", "H", "B")


@dataclasses.dataclass
class WrenchStep:
    """A constant force and torque applied during ``[t_start_s, t_end_s)``.

    Args:
        t_start_s, t_end_s: the window [s]; ``t_end_s`` may be ``inf``.
        force_N: force (3) [N], expressed in ``frame``.
        torque_Nm: pure torque (3) [N m], expressed in ``frame``.
        frame: ``"W"`` world, ``"H"`` horizontal frame Rz(psi) (sec 2.2), or ``"B"`` body.
        point_B_m: where the force acts, in B [m] (the centre of mass by default).
    """

    t_start_s: float = 0.0
    t_end_s: float = float("inf")
    force_N: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    torque_Nm: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    frame: str = "W"
    point_B_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])

    def __post_init__(self):
        self.validate()

    def validate(self):
        if self.frame not in FRAMES:
            raise ValueError(f"WrenchStep.frame = {self.frame!r}: must be one of {FRAMES}")
        for name in ("force_N", "torque_Nm", "point_B_m"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"WrenchStep.{name} = {getattr(self, name)!r}: must be 3 finite numbers")
        if not (np.isfinite(self.t_start_s) and self.t_end_s > self.t_start_s):
            raise ValueError(f"WrenchStep window [{self.t_start_s}, {self.t_end_s}): needs a finite start "
                             "and t_end_s > t_start_s")


def frame_rotation(frame: str, rpy) -> RotationMatrix:
    """R_WF for F in {W, H, B} at the vehicle attitude ``rpy`` (ZYX)."""
    if frame == "W":
        return RotationMatrix()
    if frame == "H":
        return RotationMatrix.MakeZRotation(rpy[2])
    return RollPitchYaw(rpy).ToRotationMatrix()


#: Kernel codes of the frames.
_FRAME_CODE = {"W": 0, "H": 1, "B": 2}


@kernel
def _rotation_WF(code, rpy, R):
    """Writes R_WF (3x3) of frame ``code`` (0 W, 1 H = Rz(psi), 2 B = Rz Ry Rx) at ``rpy`` into R: the
    entries of Drake's RotationMatrix.MakeZRotation and RollPitchYaw.ToRotationMatrix
    (:func:`drake_hri.so3.rotation_zyx_into`)."""
    for i in range(3):
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    if code == 1:
        c, s = math.cos(rpy[2]), math.sin(rpy[2])
        R[0, 0], R[0, 1], R[1, 0], R[1, 1] = c, -s, s, c
    elif code == 2:
        rotation_zyx_into(rpy, R)


@kernel
def _world_wrenches(x, codes, scales, local, R, out):
    """``out[k] = [R_WF f_k; R_WF tau_k]`` for the rows ``local[k] = [f_k; tau_k]`` (in frame ``codes[k]``)
    scaled by ``scales[k]``, at the attitude ``x[3:6]`` of the thesis state x; R (3x3) is scratch."""
    rpy = x[3:6]
    for k in range(local.shape[0]):
        _rotation_WF(codes[k], rpy, R)
        for block in (0, 3):
            for i in range(3):
                out[k, block + i] = (R[i, 0] * (scales[k] * local[k, block])
                                     + R[i, 1] * (scales[k] * local[k, block + 1])
                                     + R[i, 2] * (scales[k] * local[k, block + 2]))


@kernel
def _wrench_at_com_W(x, points_B, wrenches_W, R, out):
    """``out = [sum f_W; sum (tau_W + (R_WB p_B) x f_W)]``: the total at the centre of mass, in W, of the
    wrenches ``wrenches_W[k] = [f_W; tau_W]`` applied at the body points ``points_B[k]``; R (3x3) is left
    holding R_WB at the attitude ``x[3:6]``."""
    _rotation_WF(2, x[3:6], R)
    f0 = f1 = f2 = 0.0
    t0 = t1 = t2 = 0.0
    for k in range(points_B.shape[0]):
        p0 = R[0, 0] * points_B[k, 0] + R[0, 1] * points_B[k, 1] + R[0, 2] * points_B[k, 2]
        p1 = R[1, 0] * points_B[k, 0] + R[1, 1] * points_B[k, 1] + R[1, 2] * points_B[k, 2]
        p2 = R[2, 0] * points_B[k, 0] + R[2, 1] * points_B[k, 1] + R[2, 2] * points_B[k, 2]
        g0, g1, g2 = wrenches_W[k, 0], wrenches_W[k, 1], wrenches_W[k, 2]
        f0 += g0
        f1 += g1
        f2 += g2
        t0 += wrenches_W[k, 3] + (p1 * g2 - p2 * g1)
        t1 += wrenches_W[k, 4] + (p2 * g0 - p0 * g2)
        t2 += wrenches_W[k, 5] + (p0 * g1 - p1 * g0)
    out[0], out[1], out[2] = f0, f1, f2
    out[3], out[4], out[5] = t0, t1, t2


@kernel
def _true_wrench(x, points_B, wrenches_W, R, out):
    """``out = [f_W; tau_B]``: the :func:`_wrench_at_com_W` total with its torque in B; R is scratch."""
    _wrench_at_com_W(x, points_B, wrenches_W, R, out)
    t0, t1, t2 = out[3], out[4], out[5]
    for i in range(3):
        out[3 + i] = R[0, i] * t0 + R[1, i] * t1 + R[2, i] * t2


@kernel
def _generalized_wrench(x, points_B, wrenches_W, R, out):
    """``out = [tau_W; f_W]``: the :func:`_wrench_at_com_W` total in the floating joint's velocity order
    ``[w_WB; v_WB]`` (Bo at the centre of mass), the generalized force it makes; R is scratch."""
    _wrench_at_com_W(x, points_B, wrenches_W, R, out)
    for i in range(3):
        out[i], out[3 + i] = out[3 + i], out[i]


@kernel
def _rotated_total(state, convert, table, x, R, generalized, out):
    """``out`` = :func:`_generalized_wrench` (``generalized``) or :func:`_true_wrench` of the sources of a
    segment's ``table`` (:class:`_Segment`), rotated into W first (:func:`_world_wrenches`, into the table's
    ``f_W``, ``tau_W`` columns) at the attitude of ``state``: the thesis state, or with ``convert`` the
    plant's (13), converted into ``x`` by :func:`~drake_hri.plant.write_thesis_state`. The same arithmetic
    as those kernels called one by one, in one dispatch; x (12) and R (3x3) are scratch."""
    if convert:
        write_thesis_state(state, x)
    else:
        for i in range(x.shape[0]):
            x[i] = state[i]
    wrenches_W = table[:, 11:17]
    _world_wrenches(x, table[:, 0], table[:, 1], table[:, 2:8], R, wrenches_W)
    if generalized:
        _generalized_wrench(x, table[:, 8:11], wrenches_W, R, out)
    else:
        _true_wrench(x, table[:, 8:11], wrenches_W, R, out)


class _Segment:
    """The sources active between two consecutive switch times: their body points and wrenches in their
    own frames (``rows``: (frame, [f; tau], p_B) per source), their wrenches in W (``wrenches_W``, filled by
    :func:`_world_wrenches`), one reusable plant force object per source, and, when ``constant`` and none of
    them needs the attitude (all in W), the plant's force list, built once."""

    def __init__(self, body_index, items, rows, constant=True):
        self.items = items
        self.codes = np.array([_FRAME_CODE[frame] for frame, _, _ in rows], dtype=np.int64)
        #: One row per source, ``[code, scale, f (3), tau (3), p_B (3), f_W (3), tau_W (3)]``, the one array
        #: :func:`_rotated_total` reads; ``scales``, ``local``, ``points_B`` and ``wrenches_W`` are views of it.
        self.table = np.zeros((len(rows), 17))
        self.table[:, 0] = self.codes
        self.scales, self.local = self.table[:, 1], self.table[:, 2:8]
        self.points_B, self.wrenches_W = self.table[:, 8:11], self.table[:, 11:17]
        self.scales[:] = 1.0
        self.local[:] = np.array([wrench for _, wrench, _ in rows], dtype=float).reshape(-1, 6)
        self.points_B[:] = np.array([p for _, _, p in rows], dtype=float).reshape(-1, 3)
        self.x = None  # the thesis state wrenches_W were rotated at (ExternalWrenchSchedule._to_world)
        self._applied = [_applied(body_index, p, w) for p, w in zip(self.points_B, self.local)]
        self.forces = None
        if constant and not self.codes.any():
            self.wrenches_W[:] = self.local
            self.forces = Value[list[ExternallyAppliedSpatialForce]](self.applied())

    def set_row(self, k: int, wrench, point_B) -> None:
        """Replaces source k's wrench ``[f; tau]`` (in its frame) and body point."""
        self.local[k] = wrench
        self.points_B[k] = point_B
        self._applied[k].p_BoBq_B = self.points_B[k]

    def applied(self) -> list:
        """The plant's force list of ``wrenches_W`` (the segment's own force objects, updated in place)."""
        for F, w in zip(self._applied, self.wrenches_W):
            F.F_Bq_W = SpatialForce(tau=w[3:], f=w[:3])
        return self._applied


def _segments(body_index, windows, row, constant=True):
    """(switch times, segments) of sources ``windows`` (each with ``t_start_s``, ``t_end_s``): segment k
    covers [times[k-1], times[k]) and holds the sources active there, ``row(source)`` giving each one's
    row of :class:`_Segment`."""
    times, actives = _switches(windows)
    return times, [_Segment(body_index, active, [row(w) for w in active], constant) for active in actives]


def _hold_breaks(times):
    """The breaks of a zero-order-hold PiecewisePolynomial over the switch ``times`` (one segment before the
    first and one after the last, at least 1 s long), or None when they overflow: switch times within a
    factor 2 of the largest float, which only a lookup of the times themselves can serve."""
    breaks = [times[0] - max(1.0, abs(times[0]))] + list(times) + [times[-1] + max(1.0, abs(times[-1]))]
    return breaks if math.isfinite(breaks[0] + breaks[-1]) else None


def _switches(windows):
    """(switch times, the windows active in each segment) of ``windows``: segment k covers
    [times[k-1], times[k]) (segment 0 starts at -inf, the last one ends at inf)."""
    times = sorted({w.t_start_s for w in windows} | {w.t_end_s for w in windows if math.isfinite(w.t_end_s)})
    return times, [[w for w in windows if w.t_start_s <= t < w.t_end_s] for t in [-math.inf] + times]


class StepsForce(typing.NamedTuple):
    """The generalized force of wrench steps at the centre of mass, ``[tau_W; f_W] = world(t) + A(x) local(t)``
    (:func:`generalized_force_of_steps`).

    ``world`` (6): the W steps' sum, or None if there is none. ``local`` (6 per frame of ``frames``): the
    sum ``[tau_F; f_F]`` of the steps in each frame F, in F; None when every step is in W. ``A(x)``
    (:class:`FrameRotations` of ``frames``) rotates each frame's block into W. ``world`` and ``local`` are
    zero-order-hold PiecewisePolynomials over the steps' switch times, for Drake's ``TrajectorySource``.
    """

    world: typing.Optional[PiecewisePolynomial]
    local: typing.Optional[PiecewisePolynomial]
    frames: typing.Tuple[str, ...]


def generalized_force_of_steps(steps: typing.Sequence[WrenchStep], attitude_held: bool
                               ) -> typing.Optional[StepsForce]:
    """The free body's generalized force of ``steps`` (:class:`StepsForce`), or None when the steps are not
    of that form: one acts off the centre of mass (the plant shifts it by its own, continuous attitude), or
    one is in H or B and ``attitude_held`` is False (A would change at every integrator stage).

    The order is the velocity order of the vehicle's floating joint, ``[w_WB; v_WB]`` with Bo at the centre
    of mass (``Multirotor.generalized_force_input``); windows are half open as in
    :class:`ExternalWrenchSchedule`. The station evaluates ``world(t) + A local(t)`` in C++ at every stage:
    two TrajectorySources and Drake's ``LinearTransformDensity`` (``w_out = A w_in + b``, the one C++
    primitive that multiplies two signals), with A from the held sample, computed once per sample.
    """
    if not steps or any(any(s.point_B_m) for s in steps):
        return None
    frames = tuple(f for f in ("H", "B") if any(s.frame == f for s in steps))
    if frames and not attitude_held:
        return None
    for s in steps:
        s.validate()
    times, actives = _switches(steps)
    breaks = _hold_breaks(times)
    if breaks is None:
        return None  # the schedule's own lookup
    columns = {frame: np.zeros((6, len(actives) + 1)) for frame in ("W",) + frames}
    for k, active in enumerate(actives):
        for s in active:
            columns[s.frame][:, k] += np.concatenate([s.torque_Nm, s.force_N])
    for c in columns.values():
        c[:, -1] = c[:, -2]

    def hold(values):
        return PiecewisePolynomial.ZeroOrderHold(breaks, values)

    world = hold(columns["W"]) if any(s.frame == "W" for s in steps) else None
    local = hold(np.vstack([columns[f] for f in frames])) if frames else None
    return StepsForce(world, local, frames)


class FrameRotations(LeafSystem):
    """The rotation A into W of wrenches given in the load frames, at the attitude of the thesis state
    (:func:`generalized_force_of_steps`).

    .. pydrake_system::

        name: FrameRotations
        input_ports:
        - x
        output_ports:
        - rotations

    ``x`` (12): thesis state (only its rpy is read; the station feeds the held disturbance-frame sample).
    ``rotations`` (36 per frame): A = [blockdiag(R_WF, R_WF) for F in ``frames``] (6 x 6 per frame), column
    by column -- the ``A`` input of ``LinearTransformDensity``; R_WH = Rz(psi), R_WB = Rz Ry Rx (the entries
    of :func:`_rotation_WF`). Direct feedthrough from ``x`` only: with a held sample it is computed once per
    sample, not at every integrator stage.

    Args:
        frames: some of ``"H"``, ``"B"``, in the order of the wrench blocks A multiplies.
    """

    def __init__(self, frames: typing.Sequence[str] = ("H", "B")):
        super().__init__()
        if not frames or any(f not in ("H", "B") for f in frames):
            raise ValueError(f"FrameRotations.frames = {frames!r}: need some of 'H', 'B'")
        self.frames = tuple(frames)
        self._codes = np.array([_FRAME_CODE[f] for f in self.frames], dtype=np.int64)
        self._R = np.empty((3, 3))
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.rotations_output = self.DeclareVectorOutputPort(
            "rotations", 36 * len(self.frames), self._calc, prerequisites_of_calc={self.x_input.ticket()})

    def _calc(self, context, output):
        _frame_rotations(self._codes, self.x_input.Eval(context), self._R, output.get_mutable_value())


@kernel
def _frame_rotations(codes, x, R, out):
    """``out`` = [blockdiag(R_WF, R_WF) for F in codes] (6 x 6 each) column by column at the attitude
    x[3:6]; R (3x3) is scratch."""
    for k in range(codes.shape[0]):
        _rotation_WF(codes[k], x[3:6], R)
        for col in range(6):
            for row in range(6):
                same_block = (row < 3) == (col < 3)
                out[36 * k + 6 * col + row] = R[row % 3, col % 3] if same_block else 0.0


def _applied(body_index, p_B, wrench_W) -> ExternallyAppliedSpatialForce:
    """The plant's force ``wrench_W = [f_W; tau_W]`` at the body point ``p_B``."""
    F = ExternallyAppliedSpatialForce()
    F.body_index = body_index
    F.p_BoBq_B = p_B
    F.F_Bq_W = SpatialForce(tau=wrench_W[3:], f=wrench_W[:3])
    return F


class ExternalWrenchSchedule(LeafSystem):
    """Piecewise-constant external force/torque steps, each in W, H or B, at a body point.

    .. pydrake_system::

        name: ExternalWrenchSchedule
        input_ports:
        - x
        output_ports:
        - spatial_forces
        - wrench_true
        - generalized_force

    ``x`` (12): thesis state, for the H and B frames (direct feedthrough). ``spatial_forces``: list of
    ExternallyAppliedSpatialForce on ``body_index``. ``wrench_true`` (6): ``[f_W; tau_B]`` about the centre
    of mass. ``generalized_force`` (6): the same wrench as the free body's generalized force ``[tau_W; f_W]``
    (``Multirotor.generalized_force_input``), with the lever arms of the body points rotated by the attitude
    of ``x``: equal to what the plant makes of ``spatial_forces`` when ``x`` is the vehicle's own state, one
    vector instead of a list of force objects. Windows are half open, ``[t_start, t_end)``; overlapping
    steps add.

    The switch times cut time into segments with a fixed set of active steps, tabulated at construction;
    an output call looks its segment up. A segment of world-frame steps only hands the plant a force list
    built once; one with H or B steps rotates them by the attitude in a compiled kernel, and reuses its
    last list while neither the segment nor the attitude changed. Without H or B steps ``spatial_forces``
    depends on time alone (not on ``x``). Subclasses with other sources override :meth:`_active_at` (or
    :meth:`_active`, for sources in their own state).

    With ``plant_state`` the input is ``plant_state`` (13) instead of ``x``: the free body's MultibodyPlant
    state, converted to x by :class:`~drake_hri.plant.ThesisStateAdapter`'s own kernel (the same numbers).
    A source whose ``generalized_force`` the plant reads at every integrator stage then does not pull the
    adapter's Python output there. ``x_input`` is the input either way.

    Args:
        body_index: the vehicle body's BodyIndex (``Multirotor.body.index()``).
        steps: the schedule.
        plant_state: read the plant's state (13) rather than the thesis state (12).
    """

    def __init__(self, body_index, steps: typing.Sequence[WrenchStep], *, plant_state: bool = False):
        super().__init__()
        for s in steps:
            s.validate()
        self._body_index = body_index
        self._steps = list(steps)
        self._no_forces = Value[list[ExternallyAppliedSpatialForce]]([])
        self._last_key = None  # (segment, attitude) of _last_forces
        self._last_forces = Value[list[ExternallyAppliedSpatialForce]]([])
        self._R = np.empty((3, 3))
        self._times, self._segments = _segments(
            body_index, self._steps, lambda s: (s.frame, list(s.force_N) + list(s.torque_Nm), s.point_B_m))
        self._plant_state = plant_state
        self._x = np.empty(STATE_SIZE)  # the converted plant state, and _rotated_total's scratch
        self._own_active = type(self)._active is ExternalWrenchSchedule._active  # else a subclass' sources
        self.x_input = (self.DeclareVectorInputPort("plant_state", 13) if plant_state
                        else self.DeclareVectorInputPort("x", STATE_SIZE))
        forces_depend = ({self.time_ticket()} if steps and all(s.frame == "W" for s in steps)
                         else {self.all_sources_ticket()})
        self.spatial_forces_output = self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: Value[list[ExternallyAppliedSpatialForce]](),
            self._calc_spatial_forces, prerequisites_of_calc=forces_depend)
        self.wrench_true_output = self.DeclareVectorOutputPort(
            "wrench_true", 6, lambda context, output: self._write_total(context, output, False))
        self.generalized_force_output = self.DeclareVectorOutputPort(
            "generalized_force", 6, lambda context, output: self._write_total(context, output, True))

    def _segment(self, t) -> _Segment:
        return self._segments[bisect.bisect_right(self._times, t)]

    def _active(self, context) -> typing.Optional[_Segment]:
        """The segment of the sources active at the context's time with its ``wrenches_W`` filled, or None
        if none is.

        The state is read only when an active step is in H or B: with nothing active (or only world-frame
        steps) the plant's force input does not pull the state adapter at every integrator stage. A segment
        whose ``forces`` is None has been through :meth:`_to_world` in this call (overrides too), so its ``x``
        is the state just read. The segment's buffers are overwritten by the next call."""
        seg = self._active_at(context.get_time())
        if seg is None:
            return None
        return self._to_world(context, seg) if seg.forces is None else seg

    def _active_at(self, t: float) -> typing.Optional[_Segment]:
        """The segment of the sources active at ``t`` with its wrenches in their frames (``local``, ``scales``)
        set, or None if none is (subclasses with other sources override it, or :meth:`_active`)."""
        seg = self._segment(t)
        return seg if seg.items else None

    def wrench_true_of_samples(self, t, x) -> np.ndarray:
        """``wrench_true`` (k, 6) at the times ``t`` (k) and thesis states ``x`` (k, 12) its input holds then:
        the same kernels on the same numbers as the output, for logs that record ``x`` and derive the truth
        after the run (no Python at a log sample). Only for sources that are functions of time and ``x``."""
        if type(self)._active is not ExternalWrenchSchedule._active:
            raise TypeError(f"{type(self).__name__}.wrench_true_of_samples: its sources are in its own state; "
                            "evaluate wrench_true_output in a context instead")
        out = np.zeros((len(t), 6))
        for k in range(len(t)):
            seg = self._active_at(float(t[k]))
            if seg is None:
                continue
            if seg.forces is None:
                _world_wrenches(x[k], seg.codes, seg.scales, seg.local, self._R, seg.wrenches_W)
            _true_wrench(x[k], seg.points_B, seg.wrenches_W, self._R, out[k])
        return out

    def _state(self, context) -> np.ndarray:
        """The thesis state x of the input (with ``plant_state``, converted into a buffer that the next call
        overwrites)."""
        value = self.x_input.Eval(context)
        if not self._plant_state:
            return value
        write_thesis_state(value, self._x)
        return self._x

    def _to_world(self, context, seg: _Segment) -> _Segment:
        """Fills ``seg.wrenches_W`` at the attitude of the context's state (kept as ``seg.x``) and returns
        ``seg``."""
        seg.x = self._state(context)
        _world_wrenches(seg.x, seg.codes, seg.scales, seg.local, self._R, seg.wrenches_W)
        return seg

    def _segment_of(self, rows) -> _Segment:
        """A segment of ``rows`` ((frame, [f; tau], p_B) per source; :meth:`_Segment.set_row` changes them)
        for a subclass' own :meth:`_active`."""
        return _Segment(self._body_index, rows, rows, constant=False)

    def _calc_spatial_forces(self, context, output):
        if self._steps:
            k = bisect.bisect_right(self._times, context.get_time())
            seg = self._segments[k]
            if seg.forces is not None:
                output.SetFrom(seg.forces)
                return
            # H or B steps: the forces are a function of the segment and the attitude. The attitude is
            # often a held sample (the station's disturbance-frame sample), the same at many consecutive
            # integrator stages: the last list is reused while both are unchanged.
            x = self._state(context)
            key = (k, x[3], x[4], x[5])
            if key != self._last_key:
                _world_wrenches(x, seg.codes, seg.scales, seg.local, self._R, seg.wrenches_W)
                self._last_forces.set_value(seg.applied())
                self._last_key = key
            output.SetFrom(self._last_forces)
            return
        active = self._active(context)
        if active is None:
            output.SetFrom(self._no_forces)
        else:
            output.set_value(active.applied())

    def _write_total(self, context, output, generalized: bool):
        """Writes the total of the active sources, :func:`_generalized_wrench` (``generalized``) or
        :func:`_true_wrench`, or zeros. Unless a subclass has its own :meth:`_active`, a segment that needs
        the attitude is read, rotated and totalled by one kernel (:func:`_rotated_total`): the plant reads
        ``generalized_force`` at every integrator stage."""
        if self._own_active:
            active = self._active_at(context.get_time())
            if active is not None and active.forces is None:
                _rotated_total(self.x_input.Eval(context), self._plant_state, active.table, self._x,
                               self._R, generalized, output.get_mutable_value())
                return
        else:
            active = self._active(context)
        if active is None:
            output.SetZero()  # without the array view of the value, which costs more than the zeros
            return
        x = active.x if active.forces is None else self._state(context)  # the state read once
        (_generalized_wrench if generalized else _true_wrench)(x, active.points_B, active.wrenches_W, self._R,
                                                               output.get_mutable_value())


# --------------------------------------------------------------------------------------------------
# Varying wind (thesis sec 2.5.2, 2.5.4)
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class WindGustConfig:
    """A smooth, seeded, bounded wind force (thesis 2.5.2: each axis of F_ext between 0 and 1.5 N in H).

    Each axis is ``f_i(t) = lo_i + (hi_i - lo_i) (1 + sum_k c_ik sin(2 pi nu_ik (t - t_start) + phi_ik)) / 2``
    with ``sum_k |c_ik| = 1``, so ``lo_i <= f_i <= hi_i`` holds for every t; the frequencies nu_ik are
    drawn uniformly from ``[min_frequency_hz, max_frequency_hz]``, the weights and phases at random, all
    from ``seed``. Active on ``[t_start_s, t_end_s)``, zero outside.

    Args:
        t_start_s, t_end_s: the window [s] (t_end_s may be inf).
        min_force_N, max_force_N: per-axis bounds lo, hi [N] in ``frame``; lo <= hi.
        frame: "W", "H" (default, as in the thesis) or "B"; the force acts at the centre of mass.
        num_components: sinusoids per axis, >= 1.
        min_frequency_hz, max_frequency_hz: band of the gust frequencies [Hz], 0 < min <= max.
        seed: random seed (same seed, same gust).
    """

    t_start_s: float = 0.0
    t_end_s: float = float("inf")
    min_force_N: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    max_force_N: typing.List[float] = dataclasses.field(default_factory=lambda: [1.5, 1.5, 1.5])
    frame: str = "H"
    num_components: int = 4
    min_frequency_hz: float = 0.05
    max_frequency_hz: float = 0.5
    seed: int = 0

    def __post_init__(self):
        self.validate()

    def validate(self):
        lo = np.asarray(self.min_force_N, dtype=float)
        hi = np.asarray(self.max_force_N, dtype=float)
        for name, v in (("min_force_N", lo), ("max_force_N", hi)):
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"WindGustConfig.{name} = {getattr(self, name)!r}: must be 3 finite numbers")
        if np.any(lo > hi):
            raise ValueError(f"WindGustConfig.min_force_N = {self.min_force_N!r} exceeds max_force_N = "
                             f"{self.max_force_N!r} on some axis: need min <= max per axis")
        if self.frame not in FRAMES:
            raise ValueError(f"WindGustConfig.frame = {self.frame!r}: must be one of {FRAMES}")
        if not (isinstance(self.num_components, int) and self.num_components >= 1):
            raise ValueError(f"WindGustConfig.num_components = {self.num_components!r}: must be an int >= 1")
        if not (np.isfinite(self.min_frequency_hz) and 0 < self.min_frequency_hz <= self.max_frequency_hz
                and np.isfinite(self.max_frequency_hz)):
            raise ValueError(f"WindGustConfig frequencies [{self.min_frequency_hz!r}, "
                             f"{self.max_frequency_hz!r}] Hz: need 0 < min_frequency_hz <= max_frequency_hz")
        if not (np.isfinite(self.t_start_s) and self.t_end_s > self.t_start_s):
            raise ValueError(f"WindGustConfig window [{self.t_start_s}, {self.t_end_s}): needs a finite start "
                             "and t_end_s > t_start_s")


class WindGust(ExternalWrenchSchedule):
    """A varying wind force at the centre of mass (:class:`WindGustConfig`), with its ground truth.

    .. pydrake_system::

        name: WindGust
        input_ports:
        - x
        output_ports:
        - spatial_forces
        - wrench_true
        - generalized_force

    Ports as :class:`ExternalWrenchSchedule`: ``x`` (12) thesis state (for the H and B frames),
    ``spatial_forces`` (list of ExternallyAppliedSpatialForce on ``body_index``), ``wrench_true`` (6):
    ``[f_W (N); tau_B (N m)]`` (the torque is zero: the force acts at the centre of mass),
    ``generalized_force`` (6): ``[tau_W; f_W]``.

    Args:
        body_index: the vehicle body's BodyIndex.
        config: :class:`WindGustConfig`.
        plant_state: as for :class:`ExternalWrenchSchedule`.
    """

    def __init__(self, body_index, config: WindGustConfig, *, plant_state: bool = False):
        config.validate()
        super().__init__(body_index, [], plant_state=plant_state)
        self._config = config
        self._weights, self._omega, self._phase = _gust_draws(config)
        self._lo = np.asarray(config.min_force_N, dtype=float)
        self._hi = np.asarray(config.max_force_N, dtype=float)
        self._gust_times, self._gust_segments = _segments(
            body_index, [config], lambda c: (c.frame, np.zeros(6), np.zeros(3)), constant=False)

    def force(self, t: float) -> np.ndarray:
        """The gust force (3) [N] in the config's frame at time t (zero outside the window)."""
        f = np.zeros(3)
        c = self._config
        if c.t_start_s <= t < c.t_end_s:
            _gust_force(t - c.t_start_s, self._weights, self._omega, self._phase, self._lo, self._hi, f)
        return f

    def _active_at(self, t):
        seg = self._gust_segments[bisect.bisect_right(self._gust_times, t)]
        if not seg.items:
            return None
        c = self._config
        _gust_force(t - c.t_start_s, self._weights, self._omega, self._phase, self._lo, self._hi, seg.local[0])
        return seg


class GustForce(typing.NamedTuple):
    """A :class:`WindGust`'s generalized force ``[0; f_W]`` at the centre of mass as Drake's C++ systems compute
    it at every integrator stage (:func:`gust_generalized_force`): the time-based ``Sine(amplitudes,
    frequencies, phases)`` gives the n sinusoids of each axis; ``D`` (6 x 3 n) and ``y0`` (6) map them to
    ``[0; f_F]`` in an ``AffineSystem``; the frame's ``FrameRotations`` into a ``LinearTransformDensity``
    rotate it into W, and a second one multiplies it by ``window`` (a PiecewisePolynomial, for a
    ``TrajectorySource``)."""

    amplitudes: np.ndarray
    frequencies: np.ndarray
    phases: np.ndarray
    D: np.ndarray
    y0: np.ndarray
    window: PiecewisePolynomial
    frame: str


def _gust_draws(config: WindGustConfig):
    """(weights, omega [rad/s], phases), each (3, n), of ``config``'s sinusoids, drawn from its seed."""
    rng = np.random.default_rng(config.seed)
    n = config.num_components
    weights = rng.uniform(0.2, 1.0, size=(3, n))
    omega = 2 * np.pi * rng.uniform(config.min_frequency_hz, config.max_frequency_hz, size=(3, n))
    return weights / weights.sum(axis=1, keepdims=True), omega, rng.uniform(0.0, 2 * np.pi, size=(3, n))


def gust_generalized_force(config: WindGustConfig) -> typing.Optional[GustForce]:
    """The C++ form of the force of a :class:`WindGust` of ``config`` (:class:`GustForce`): ``f_i = lo_i +
    (hi_i - lo_i) (1 + sum_k w_ik sin(nu_ik (t - t_start) + phi_ik)) / 2`` in the gust's frame while
    ``t_start <= t < t_end``, else 0; None for a window too close to the largest float to tabulate.

    The Sine's phases are ``phi_ik - nu_ik t_start`` (the Python force takes the sine of
    ``nu_ik (t - t_start) + phi_ik``); that, the sums and Eigen's ``sin`` round differently, by about one
    unit in the last place of the phase."""
    config.validate()
    c = config
    weights, omega, phase = _gust_draws(c)
    n = c.num_components
    breaks = [c.t_start_s - max(1.0, abs(c.t_start_s)), c.t_start_s]
    values = [0.0, 1.0]
    if math.isfinite(c.t_end_s + max(1.0, abs(c.t_end_s))):  # an end beyond 8e307 s is never reached
        breaks.append(c.t_end_s)
        values.append(0.0)
    breaks.append(breaks[-1] + max(1.0, abs(breaks[-1])))
    values.append(values[-1])
    phases = phase - omega * c.t_start_s
    if not (math.isfinite(breaks[-1]) and np.all(np.isfinite(phases))):
        return None
    lo, hi = np.asarray(c.min_force_N, dtype=float), np.asarray(c.max_force_N, dtype=float)
    half = 0.5 * (hi - lo)
    D = np.zeros((6, 3 * n))
    for i in range(3):
        D[3 + i, i * n:(i + 1) * n] = half[i]
    return GustForce(weights.ravel(), omega.ravel(), phases.ravel(), D,
                     np.concatenate([np.zeros(3), lo + half]),
                     PiecewisePolynomial.ZeroOrderHold(breaks, np.array([values])), c.frame)


@kernel
def _gust_force(t, weights, omega, phase, lo, hi, out):
    """Writes the gust force (:class:`WindGustConfig`) at ``t`` [s] after the window's start into out[:3]."""
    for i in range(3):
        s = 0.0
        for k in range(weights.shape[1]):
            s += weights[i, k] * math.sin(omega[i, k] * t + phase[i, k])
        out[i] = lo[i] + (hi[i] - lo[i]) * 0.5 * (1.0 + s)


# --------------------------------------------------------------------------------------------------
# Chapter 3: a human pushing the sensor ring
# --------------------------------------------------------------------------------------------------
@kernel
def _envelopes(t, windows, out):
    """``out[k]``, the magnitude factor in [0, 1] at time t of the push ``windows[k] = [t_start, t_end, ramp]``
    (:class:`RingPush`): 0 outside ``[t_start, t_end)``, else ``(1 - cos(pi u)) / 2`` with
    ``u = min(t - t_start, t_end - t, ramp) / ramp`` (1 for ``ramp = 0``)."""
    for k in range(windows.shape[0]):
        t0, t1, ramp = windows[k, 0], windows[k, 1], windows[k, 2]
        if not t0 <= t < t1:
            out[k] = 0.0
        elif ramp == 0.0:
            out[k] = 1.0
        else:
            out[k] = 0.5 * (1.0 - math.cos(math.pi * (min(t - t0, t1 - t, ramp) / ramp)))


@dataclasses.dataclass
class RingPush:
    """A human force on the interaction ring at one point of contact (sec 3.4, 3.8.1).

    The force acts at the ring point ``p_B = L [cos a, sin a, 0]`` (a = ``angle_deg`` from x_B towards y_B).
    Its components are taken in ``frame``: along the inward direction ``-e_r(a)``, the tangent
    ``e_z x e_r(a)`` and e_z of that frame (a push towards the vehicle is ``inward_N > 0``). ``"H"`` (default)
    is a person standing on the ground pushing horizontally towards the vehicle's vertical axis, whatever
    the vehicle's tilt; ``"B"`` pushes along the ring's own plane. Its magnitude follows a raised-cosine rise over ``ramp_s``, holds, and
    falls over ``ramp_s`` before ``t_end_s`` (``ramp_s = 0``: a step on and off). A "sudden impact" is a
    push of a fraction of a second; overlapping pushes at several points are a multi-contact interaction.

    Args:
        t_start_s, t_end_s: the window [s], t_end_s > t_start_s.
        angle_deg: where on the ring [deg] (sensor s_i of the default ring sits at 45 (i - 1) deg).
        inward_N, tangential_N, vertical_N: force components at full magnitude [N], in ``frame``.
        ramp_s: rise and fall time [s], 0 <= ramp_s <= (t_end_s - t_start_s) / 2.
        frame: ``"H"`` (horizontal frame Rz(psi), sec 2.2) or ``"B"`` (body).
    """

    t_start_s: float = 0.0
    t_end_s: float = 1.0
    angle_deg: float = 0.0
    inward_N: float = 3.0
    tangential_N: float = 0.0
    vertical_N: float = 0.0
    ramp_s: float = 0.0
    frame: str = "H"

    def __post_init__(self):
        self.validate()

    def validate(self):
        if self.frame not in ("H", "B"):
            raise ValueError(f"RingPush.frame = {self.frame!r}: must be 'H' or 'B'")
        for name in ("t_start_s", "t_end_s", "angle_deg", "inward_N", "tangential_N", "vertical_N", "ramp_s"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"RingPush.{name} = {getattr(self, name)!r}: must be finite")
        if not self.t_end_s > self.t_start_s:
            raise ValueError(f"RingPush window [{self.t_start_s}, {self.t_end_s}): needs t_end_s > t_start_s")
        if not 0.0 <= self.ramp_s <= 0.5 * (self.t_end_s - self.t_start_s):
            raise ValueError(f"RingPush.ramp_s = {self.ramp_s!r}: must lie in [0, (t_end_s - t_start_s) / 2 = "
                             f"{0.5 * (self.t_end_s - self.t_start_s)}]")

    def envelope(self, t: float) -> float:
        """Magnitude factor in [0, 1] at time t [s] (:func:`_envelopes`)."""
        out = np.empty(1)
        _envelopes(float(t), self.window(), out)
        return float(out[0])

    def window(self) -> np.ndarray:
        """``[[t_start_s, t_end_s, ramp_s]]``, the row :func:`_envelopes` reads."""
        return np.array([[self.t_start_s, self.t_end_s, self.ramp_s]])

    def point_B(self, ring_radius_m: float) -> np.ndarray:
        a = np.deg2rad(self.angle_deg)
        return ring_radius_m * np.array([np.cos(a), np.sin(a), 0.0])

    def full_force(self) -> np.ndarray:
        """The force (3) [N] at full magnitude, in ``frame``."""
        a = np.deg2rad(self.angle_deg)
        e_r = np.array([np.cos(a), np.sin(a), 0.0])
        e_t = np.array([-np.sin(a), np.cos(a), 0.0])
        return -self.inward_N * e_r + self.tangential_N * e_t + self.vertical_N * np.array([0.0, 0.0, 1.0])

    def force(self, t: float) -> np.ndarray:
        """The force (3) [N] at time t, in ``frame``."""
        return self.envelope(t) * self.full_force()


@dataclasses.dataclass
class ButtonPress:
    """Buttons held pressed during ``[t_start_s, t_end_s)`` whatever force acts (HIL test, sec 3.7).

    Args:
        t_start_s, t_end_s: the window [s].
        sensors: 1-based sensor numbers (s_1 .. s_n, as in the thesis' figures).
    """

    t_start_s: float = 0.0
    t_end_s: float = 1.0
    sensors: typing.List[int] = dataclasses.field(default_factory=list)

    def __post_init__(self):
        self.validate()

    def validate(self):
        if not (np.isfinite(self.t_start_s) and self.t_end_s > self.t_start_s):
            raise ValueError(f"ButtonPress window [{self.t_start_s}, {self.t_end_s}): needs a finite start and "
                             "t_end_s > t_start_s")
        if not self.sensors or any(int(s) != s or s < 1 for s in self.sensors):
            raise ValueError(f"ButtonPress.sensors = {self.sensors!r}: need sensor numbers >= 1")


class HumanContact(ExternalWrenchSchedule):
    """Scripted human interaction: forces at points of the ring, and an independent button timeline.

    .. pydrake_system::

        name: HumanContact
        input_ports:
        - x
        output_ports:
        - spatial_forces
        - wrench_true
        - generalized_force
        - buttons_override

    * ``x`` (12): thesis state (the pushes are given in H or B; the plant wants them in W).
    * ``spatial_forces``: one ExternallyAppliedSpatialForce per active push, at its ring point, for the
      plant and for :class:`drake_hri.sensors.SensorRing` (which derives the button states from them).
    * ``wrench_true`` (6): ground truth ``[f_W (N); tau_B (N m, about the CoM)]`` of all pushes.
    * ``generalized_force`` (6): the pushes as the free body's generalized force ``[tau_W; f_W]``
      (:class:`ExternalWrenchSchedule`): what the plant makes of ``spatial_forces`` when ``x`` is the
      vehicle's own state.
    * ``buttons_override`` (n): 1.0 for sensors pressed by a :class:`ButtonPress`, else 0.0 (for
      ``SensorRing.buttons_override``; reproduces the hardware-in-the-loop test of sec 3.7, where buttons
      were pressed by hand while the simulated force acted elsewhere).

    Args:
        body_index: the vehicle body's BodyIndex.
        ring_radius_m: L [m], > 0.
        pushes: the RingPush schedule.
        button_presses: the ButtonPress schedule.
        num_sensors: n, size of ``buttons_override`` (every pressed sensor number must be <= n).
        plant_state: as for :class:`ExternalWrenchSchedule`.
    """

    def __init__(self, body_index, *, ring_radius_m: float, pushes: typing.Sequence[RingPush] = (),
                 button_presses: typing.Sequence[ButtonPress] = (), num_sensors: int = 8,
                 plant_state: bool = False):
        super().__init__(body_index, [], plant_state=plant_state)
        if not (np.isfinite(ring_radius_m) and ring_radius_m > 0):
            raise ValueError(f"HumanContact.ring_radius_m = {ring_radius_m!r}: must be finite and > 0 m")
        if not (isinstance(num_sensors, (int, np.integer)) and num_sensors >= 1):
            raise ValueError(f"HumanContact.num_sensors = {num_sensors!r}: must be an integer >= 1")
        for push in pushes:
            push.validate()
        for press in button_presses:
            press.validate()
            if max(press.sensors) > num_sensors:
                raise ValueError(f"ButtonPress.sensors = {press.sensors!r}: the ring has {num_sensors} sensors")
        self._push_times, self._push_segments = _segments(
            body_index, list(pushes),
            lambda push: (push.frame, list(push.full_force()) + [0.0, 0.0, 0.0], push.point_B(ring_radius_m)),
            constant=False)
        self._push_windows = [np.vstack([push.window() for push in seg.items]) if seg.items else np.empty((0, 3))
                              for seg in self._push_segments]
        self._presses = list(button_presses)
        self._num_sensors = num_sensors
        self.buttons_override_output = self.DeclareVectorOutputPort(
            "buttons_override", num_sensors, self._calc_buttons_override,
            prerequisites_of_calc={self.time_ticket()})

    @property
    def pushes_ring(self) -> bool:
        """Whether any :class:`RingPush` is scheduled (else ``spatial_forces`` is empty at every time)."""
        return any(seg.items for seg in self._push_segments)

    @property
    def presses_buttons(self) -> bool:
        """Whether any :class:`ButtonPress` is scheduled (else ``buttons_override`` is zero at every time)."""
        return bool(self._presses)

    def buttons_override_trajectory(self) -> typing.Optional[PiecewisePolynomial]:
        """``buttons_override`` as a zero-order-hold PiecewisePolynomial over the presses' switch times (for
        Drake's ``TrajectorySource``: the same values, no Python at a tick), or None without presses or with
        switch times too close to the largest float to tabulate (then only the output serves)."""
        if not self._presses:
            return None
        times, actives = _switches(self._presses)
        breaks = _hold_breaks(times)
        if breaks is None:
            return None
        return PiecewisePolynomial.ZeroOrderHold(breaks, np.column_stack([self._pressed(a) for a in actives]
                                                                         + [self._pressed(actives[-1])]))

    def _pressed(self, presses) -> np.ndarray:
        """The override (n) of ``presses`` held together."""
        pressed = np.zeros(self._num_sensors)
        for press in presses:
            pressed[np.asarray(press.sensors, dtype=int) - 1] = 1.0
        return pressed

    def _active_at(self, t):
        k = bisect.bisect_right(self._push_times, t)
        seg = self._push_segments[k]
        if not seg.items:
            return None
        _envelopes(t, self._push_windows[k], seg.scales)
        return seg

    def _calc_buttons_override(self, context, output):
        t = context.get_time()
        output.SetFromVector(self._pressed([p for p in self._presses if p.t_start_s <= t < p.t_end_s]))
