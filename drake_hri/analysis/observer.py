"""The momentum observer's estimate and the tracking error, for any vehicle loop with an observer.

Metrics (first vehicle's observer, every vehicle's tracking; errors from ``transient_s`` on):

* the observer metrics of :func:`drake_hri.analysis.near_hover.observer_metrics` (steady and peak estimate
  errors over the steady segments of the wrench steps, the fitted time constant of the first step);
* ``rms_position_error_m``, ``max_position_error_m``: |p - p_d| [m] of the vehicle against its reference
  (the admittance's when there is one), suffixed ``_<vehicle>`` when the scenario has several.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_hri.analysis.near_hover import first_observer_metrics
from drake_hri.analysis.series import RunData, require
from drake_hri.plant import P_W
from drake_hri.viz import figure, plot_series


@dataclasses.dataclass
class ObserverAnalysis:
    """Observer estimate and tracking (module docstring).

    Args:
        transient_s: start of the tracking window [s].
        steady_after_s: time after a change of the applied wrench before a segment counts as steady [s].
    """

    transient_s: float = 0.0
    steady_after_s: float = 1.0

    def validate(self, scenario) -> None:
        require(scenario, "!ObserverAnalysis", closed_loop=True, sampled_together=(
            "x", "position_reference", "disturbance_true", "wrench_ext_H", "F_ext_W"))
        require(scenario, "!ObserverAnalysis", parts=("observer",), first_only=True)

    def evaluate(self, run: RunData) -> dict:
        metrics = {}
        several = len(run.loops) > 1
        for name in run.loops:
            logs = run.vehicle_logs(name)
            t = logs["x"].t
            k = t >= self.transient_s
            e = np.linalg.norm(logs["x"].values[k][:, P_W] - logs["position_reference"].values[k][:, :3], axis=1)
            suffix = f"_{name}" if several else ""
            metrics[f"rms_position_error_m{suffix}"] = float(np.sqrt(np.mean(e ** 2))) if e.size else float("nan")
            metrics[f"max_position_error_m{suffix}"] = float(e.max()) if e.size else float("nan")
        metrics.update(first_observer_metrics(run, self.steady_after_s))
        return metrics

    def figures(self, run: RunData) -> dict:
        name = next(iter(run.loops))
        logs = run.vehicle_logs(name)
        fig, axes = figure(3, 1, title=f"{name}: external force, its estimate, tracking error")
        t = logs["x"].t
        plot_series(axes[0, 0], t, logs["disturbance_true"].values[:, :3], labels=["f_x", "f_y", "f_z"],
                    ylabel="applied F (W) [N]")
        plot_series(axes[1, 0], t, logs["F_ext_W"].values, labels=["f_x est", "f_y est", "f_z est"],
                    ylabel="estimated F (W) [N]")
        plot_series(axes[2, 0], t, logs["x"].values[:, P_W] - logs["position_reference"].values[:, :3],
                    labels=["e_x", "e_y", "e_z"], ylabel="p - p_ref [m]")
        return {"observer_and_tracking": fig}
