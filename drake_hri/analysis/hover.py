"""Open-loop hover drift (the ``hover`` scenario): how far each vehicle moves under its exact ``u_hover``.

Metrics per vehicle ``v``: ``max_position_drift_m_<v>`` (max over the run of |p - p0| [m]) and
``max_attitude_drift_rad_<v>`` (max rotation angle between R and R0 [rad]).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hri.analysis.series import RunData
from drake_hri.plant import P_W, RPY
from drake_hri.viz import figure, plot_series


def rotation_angle_between(rpy_a: np.ndarray, rpy_b: np.ndarray) -> np.ndarray:
    """Angle [rad] of R_a^T R_b for rows of roll-pitch-yaw (ZYX) angles."""
    out = np.empty(len(rpy_a))
    for k, (a, b) in enumerate(zip(rpy_a, rpy_b)):
        R = RollPitchYaw(a).ToRotationMatrix().inverse() @ RollPitchYaw(b).ToRotationMatrix()
        out[k] = R.ToAngleAxis().angle()
    return out


def _drifts(run: RunData, name: str):
    def compute():
        x = run.logs[f"{name}/x"]
        x0 = run.loops[name].x0
        drift = np.linalg.norm(x.values[:, P_W] - x0[P_W], axis=1)
        angle = rotation_angle_between(np.tile(x0[RPY], (len(x.t), 1)), x.values[:, RPY])
        return x.t, drift, angle
    return run.derived(("hover_drift", name), compute)


@dataclasses.dataclass
class HoverDrift:
    """Drift of every vehicle from its initial pose (module docstring)."""

    def evaluate(self, run: RunData) -> dict:
        metrics = {}
        for name in run.loops:
            _, drift, angle = _drifts(run, name)
            metrics[f"max_position_drift_m_{name}"] = float(drift.max())
            metrics[f"max_attitude_drift_rad_{name}"] = float(angle.max())
        return metrics

    def figures(self, run: RunData) -> dict:
        fig, axes = figure(2, 1, title="Open-loop hover under u_hover")
        for k, name in enumerate(run.loops):
            t, drift, angle = _drifts(run, name)
            color = ("tab:blue", "tab:orange", "tab:green")[k % 3]
            plot_series(axes[0, 0], t, drift, labels=[name], ylabel="|p - p0| [m]", colors=(color,))
            plot_series(axes[1, 0], t, angle, labels=[name], ylabel="attitude drift [rad]", colors=(color,))
        return {"hover_drift": fig}
