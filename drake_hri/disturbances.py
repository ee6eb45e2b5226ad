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
        """(step, f_W, tau_W) for each active step."""
        rpy = self.x_input.Eval(context)[RPY]
        out = []
        for s in self._active(context.get_time()):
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
