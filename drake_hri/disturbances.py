"""External wrenches on the vehicle: scheduled force/torque steps (and, below, wind and human contact).

Every source outputs a list of ``ExternallyAppliedSpatialForce`` for the plant's external-force input and
publishes its ground truth for logs as ``wrench_true = [f_W (N, world frame); tau_B (N m, about the centre
of mass, body frame)]`` -- the total effect at the centre of mass, including ``p x f`` of forces applied at
an offset point.
"""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from drake_hri.plant import RPY, STATE_SIZE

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


class ExternalWrenchSchedule(LeafSystem):
    """Piecewise-constant external force/torque steps, each in W, H or B, at a body point.

    .. pydrake_system::

        name: ExternalWrenchSchedule
        input_ports:
        - x
        output_ports:
        - spatial_forces
        - wrench_true

    ``x`` (12): thesis state, for the H and B frames (direct feedthrough). ``spatial_forces``: list of
    ExternallyAppliedSpatialForce on ``body_index``. ``wrench_true`` (6): ``[f_W; tau_B]`` about the centre
    of mass. Windows are half open, ``[t_start, t_end)``; overlapping steps add.

    Args:
        body_index: the vehicle body's BodyIndex (``Multirotor.body.index()``).
        steps: the schedule.
    """

    def __init__(self, body_index, steps: typing.Sequence[WrenchStep]):
        super().__init__()
        for s in steps:
            s.validate()
        self._body_index = body_index
        self._steps = list(steps)
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.spatial_forces_output = self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: Value[list[ExternallyAppliedSpatialForce]](),
            self._calc_spatial_forces)
        self.wrench_true_output = self.DeclareVectorOutputPort("wrench_true", 6, self._calc_wrench_true)

    def _active(self, t):
        return [s for s in self._steps if s.t_start_s <= t < s.t_end_s]

    def _world_components(self, context):
        """(step, f_W, tau_W) for each active step.

        The state is read only when an active step is in H or B: with nothing active (or only world-frame
        steps) the plant's force input does not pull the state adapter at every integrator stage.
        """
        active = self._active(context.get_time())
        if not active:
            return []
        rpy = self.x_input.Eval(context)[RPY] if any(s.frame != "W" for s in active) else None
        out = []
        for s in active:
            R_WF = frame_rotation(s.frame, rpy)
            out.append((s, R_WF.multiply(np.asarray(s.force_N, float)),
                        R_WF.multiply(np.asarray(s.torque_Nm, float))))
        return out

    def _calc_spatial_forces(self, context, output):
        forces = []
        for s, f_W, tau_W in self._world_components(context):
            F = ExternallyAppliedSpatialForce()
            F.body_index = self._body_index
            F.p_BoBq_B = np.asarray(s.point_B_m, dtype=float)
            F.F_Bq_W = SpatialForce(tau=tau_W, f=f_W)
            forces.append(F)
        output.set_value(forces)

    def _calc_wrench_true(self, context, output):
        rpy = self.x_input.Eval(context)[RPY]
        R_WB = RollPitchYaw(rpy).ToRotationMatrix()
        f_W = np.zeros(3)
        tau_W = np.zeros(3)
        for s, f, tau in self._world_components(context):
            p_W = R_WB.multiply(np.asarray(s.point_B_m, dtype=float))
            f_W += f
            tau_W += tau + np.cross(p_W, f)
        output.SetFromVector(np.concatenate([f_W, R_WB.inverse().multiply(tau_W)]))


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

    Ports as :class:`ExternalWrenchSchedule`: ``x`` (12) thesis state (for the H and B frames),
    ``spatial_forces`` (list of ExternallyAppliedSpatialForce on ``body_index``), ``wrench_true`` (6):
    ``[f_W (N); tau_B (N m)]`` (the torque is zero: the force acts at the centre of mass).

    Args:
        body_index: the vehicle body's BodyIndex.
        config: :class:`WindGustConfig`.
    """

    def __init__(self, body_index, config: WindGustConfig):
        config.validate()
        super().__init__(body_index, [])
        self._config = config
        rng = np.random.default_rng(config.seed)
        n = config.num_components
        weights = rng.uniform(0.2, 1.0, size=(3, n))
        self._weights = weights / weights.sum(axis=1, keepdims=True)
        self._omega = 2 * np.pi * rng.uniform(config.min_frequency_hz, config.max_frequency_hz, size=(3, n))
        self._phase = rng.uniform(0.0, 2 * np.pi, size=(3, n))
        self._lo = np.asarray(config.min_force_N, dtype=float)
        self._hi = np.asarray(config.max_force_N, dtype=float)
        self._at_com = WrenchStep(frame=config.frame)

    def force(self, t: float) -> np.ndarray:
        """The gust force (3) [N] in the config's frame at time t (zero outside the window)."""
        c = self._config
        if not c.t_start_s <= t < c.t_end_s:
            return np.zeros(3)
        s = np.sum(self._weights * np.sin(self._omega * (t - c.t_start_s) + self._phase), axis=1)
        return self._lo + (self._hi - self._lo) * 0.5 * (1.0 + s)

    def _world_components(self, context):
        t = context.get_time()
        c = self._config
        if not c.t_start_s <= t < c.t_end_s:
            return []
        R_WF = frame_rotation(c.frame, self.x_input.Eval(context)[RPY])
        return [(self._at_com, R_WF.multiply(self.force(t)), np.zeros(3))]


# --------------------------------------------------------------------------------------------------
# Chapter 3: a human pushing the sensor ring
# --------------------------------------------------------------------------------------------------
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
        """Magnitude factor in [0, 1] at time t [s]."""
        if not self.t_start_s <= t < self.t_end_s:
            return 0.0
        if self.ramp_s == 0.0:
            return 1.0
        u = min(t - self.t_start_s, self.t_end_s - t, self.ramp_s) / self.ramp_s
        return 0.5 * (1.0 - np.cos(np.pi * u))

    def point_B(self, ring_radius_m: float) -> np.ndarray:
        a = np.deg2rad(self.angle_deg)
        return ring_radius_m * np.array([np.cos(a), np.sin(a), 0.0])

    def force(self, t: float) -> np.ndarray:
        """The force (3) [N] at time t, in ``frame``."""
        a = np.deg2rad(self.angle_deg)
        e_r = np.array([np.cos(a), np.sin(a), 0.0])
        e_t = np.array([-np.sin(a), np.cos(a), 0.0])
        return self.envelope(t) * (-self.inward_N * e_r + self.tangential_N * e_t
                                   + self.vertical_N * np.array([0.0, 0.0, 1.0]))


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
        - buttons_override

    * ``x`` (12): thesis state (the pushes are given in H or B; the plant wants them in W).
    * ``spatial_forces``: one ExternallyAppliedSpatialForce per active push, at its ring point, for the
      plant and for :class:`drake_hri.sensors.SensorRing` (which derives the button states from them).
    * ``wrench_true`` (6): ground truth ``[f_W (N); tau_B (N m, about the CoM)]`` of all pushes.
    * ``buttons_override`` (n): 1.0 for sensors pressed by a :class:`ButtonPress`, else 0.0 (for
      ``SensorRing.buttons_override``; reproduces the hardware-in-the-loop test of sec 3.7, where buttons
      were pressed by hand while the simulated force acted elsewhere).

    Args:
        body_index: the vehicle body's BodyIndex.
        ring_radius_m: L [m], > 0.
        pushes: the RingPush schedule.
        button_presses: the ButtonPress schedule.
        num_sensors: n, size of ``buttons_override`` (every pressed sensor number must be <= n).
    """

    def __init__(self, body_index, *, ring_radius_m: float, pushes: typing.Sequence[RingPush] = (),
                 button_presses: typing.Sequence[ButtonPress] = (), num_sensors: int = 8):
        super().__init__(body_index, [])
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
        self._pushes = [(push, WrenchStep(frame="B", point_B_m=list(push.point_B(ring_radius_m))))
                        for push in pushes]
        self._presses = list(button_presses)
        self._num_sensors = num_sensors
        self.buttons_override_output = self.DeclareVectorOutputPort(
            "buttons_override", num_sensors, self._calc_buttons_override,
            prerequisites_of_calc={self.time_ticket()})

    def _world_components(self, context):
        t = context.get_time()
        active = [(push, at) for push, at in self._pushes if push.t_start_s <= t < push.t_end_s]
        if not active:
            return []
        rpy = self.x_input.Eval(context)[RPY]
        return [(at, frame_rotation(push.frame, rpy).multiply(push.force(t)), np.zeros(3)) for push, at in active]

    def _calc_buttons_override(self, context, output):
        t = context.get_time()
        pressed = np.zeros(self._num_sensors)
        for press in self._presses:
            if press.t_start_s <= t < press.t_end_s:
                pressed[np.asarray(press.sensors, dtype=int) - 1] = 1.0
        output.SetFromVector(pressed)
