"""Chapter 2: the momentum observer and disturbance-compensated near-hovering control (sec 2.5, 2.6).

The scenarios (``scenarios/ch2.yaml``) fly the table-2.1 quadrotor under
:class:`~drake_hri.control.near_hover.NearHoverController` fed by the
:class:`~drake_hri.observers.MomentumObserver`, once with the observer's compensation and once without
(vehicles ``compensated`` and ``uncompensated``: same gains, same disturbances)::

    reference ──► NearHoverController ──► RotorAllocation ──► plant ──► x
                      ▲          ▲            │ produced_wrench_B   ▲ wind    │
                      │ x_meas   │ wrench_ext_H                     │         ▼
                      │          └──── MomentumObserver ◄───────────┼── SampledState
                      └─────────────────────────────────────────────────────┘

Metrics (per vehicle ``c``; errors ``|p - p_d|`` in m, Euclidean, from ``disturbance_start_s`` on):

* ``max_position_error_<c>_m``: largest error.
* ``settling_time_<c>_s``: time after ``disturbance_start_s`` from which the error stays within
  ``settle_tolerance_m`` (0 if it never leaves it; inf, written as null, if it is outside at the end).
* observer, from the first vehicle: ``estimate_steady_error_N`` / ``_Nm``: over the steady segments of the
  step schedule (from ``steady_after_s`` after a change to the next change), the largest component of
  the segment-mean of (estimate - truth), force in W and torque in B; ``estimate_peak_steady_error_N`` /
  ``_Nm``: the largest instantaneous component error in those segments; ``estimate_time_constant_s``:
  the fitted time constant of the first step's largest component; with a gust,
  ``estimate_rms_error_N`` (over the gust window, after ``steady_after_s``).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hri.analysis.series import RunData, ThesisValue, require
from drake_hri.plant import P_W
from drake_hri.viz import figure, plot_series


# --------------------------------------------------------------------------------------------------
# Metrics
# --------------------------------------------------------------------------------------------------
def position_error(logs) -> np.ndarray:
    """|p - p_d| [m] at the log samples (``logs``: one vehicle's, by signal)."""
    return np.linalg.norm(logs["x"].values[:, P_W] - logs["desired_position"].values[:, :3], axis=1)


def settling_time(t: np.ndarray, error: np.ndarray, t0: float, tolerance: float) -> float:
    """Time after t0 from which ``error`` stays within ``tolerance`` (inf if it ends outside)."""
    k = t >= t0
    t, error = t[k], error[k]
    if not len(t):
        return math.nan  # the run ends before t0
    if error[-1] > tolerance:
        return math.inf
    outside = np.nonzero(error > tolerance)[0]
    return 0.0 if len(outside) == 0 else float(t[outside[-1] + 1] - t0)


def change_times(steps, duration_s: float) -> typing.List[float]:
    """Times at which the stepped wrench changes, within the run, sorted."""
    times = {s.t_start_s for s in steps} | {s.t_end_s for s in steps}
    return sorted(t for t in times if 0 <= t < duration_s)


def steady_segments(steps, duration_s: float, steady_after_s: float) -> typing.List[typing.Tuple[float, float]]:
    """Windows [change + steady_after_s, next change) of a piecewise-constant applied wrench."""
    edges = change_times(steps, duration_s) + [duration_s]
    return [(a + steady_after_s, b) for a, b in zip(edges[:-1], edges[1:]) if b > a + steady_after_s]


def fitted_time_constant(t, estimate, truth, t_step, guess_s) -> float:
    """-1 / slope of log|truth - estimate| over [t_step, t_step + 3 guess] where the gap exceeds 5 %."""
    k = (t > t_step) & (t < t_step + 3 * guess_s)
    gap = np.abs(truth[k] - estimate[k])
    use = gap > 0.05 * np.abs(truth[k]).max()
    if use.sum() < 3:
        return math.nan
    return float(-1.0 / np.polyfit(t[k][use], np.log(gap[use]), 1)[0])


def observer_metrics(logs, *, steps, gusts, duration_s: float, steady_after_s: float,
                     gains_per_s) -> typing.Dict[str, float]:
    """The observer's metrics (module docstring) from one vehicle's logs."""
    t = logs["F_ext_W"].t
    estimate = np.hstack([logs["F_ext_W"].values, logs["wrench_ext_H"].values[:, 3:]])
    truth = logs["disturbance_true"].values
    metrics = {}
    segments = steady_segments(steps, duration_s, steady_after_s)
    if not gusts and any(np.any((t >= a) & (t < b)) for a, b in segments):
        mean_err, peak_err = [], []
        for a, b in segments:
            k = (t >= a) & (t < b)
            if not k.any():
                continue
            err = estimate[k] - truth[k]
            mean_err.append(np.abs(err.mean(axis=0)))
            peak_err.append(np.abs(err).max(axis=0))
        mean_err, peak_err = np.max(mean_err, axis=0), np.max(peak_err, axis=0)
        metrics.update(estimate_steady_error_N=float(mean_err[:3].max()),
                       estimate_steady_error_Nm=float(mean_err[3:].max()),
                       estimate_peak_steady_error_N=float(peak_err[:3].max()),
                       estimate_peak_steady_error_Nm=float(peak_err[3:].max()))
    changes = change_times(steps, duration_s)
    if changes and np.any(t >= changes[0] + steady_after_s):
        t_step = changes[0]
        jump = truth[t >= t_step + steady_after_s][0] - truth[t < t_step][-1] if np.any(t < t_step) \
            else truth[t >= t_step][0]
        axis = int(np.argmax(np.abs(jump) / np.array([1, 1, 1, 0.1, 0.1, 0.1])))
        metrics["estimate_time_constant_s"] = fitted_time_constant(
            t, estimate[:, axis] - truth[t < t_step][-1, axis] if np.any(t < t_step) else estimate[:, axis],
            truth[:, axis] - (truth[t < t_step][-1, axis] if np.any(t < t_step) else 0.0), t_step,
            1.0 / gains_per_s[axis])
    if gusts:
        k = t >= gusts[0].t_start_s + steady_after_s
        metrics["estimate_rms_error_N"] = (float(np.sqrt(np.mean(np.sum((estimate[k, :3] - truth[k, :3]) ** 2,
                                                                        axis=1)))) if k.any() else math.nan)
    return metrics


def first_observer_metrics(run: RunData, steady_after_s: float) -> typing.Dict[str, float]:
    """:func:`observer_metrics` of the scenario's first vehicle (which must have an observer)."""
    first = next(iter(run.loops.values()))
    if first.config.observer is None:
        raise ValueError(f"analysis: the observer metrics need an observer on vehicle '{first.name}'")
    return observer_metrics(run.vehicle_logs(first.name), steps=first.config.wrench_steps(),
                            gusts=first.config.gusts(), duration_s=run.scenario.duration_s,
                            steady_after_s=steady_after_s, gains_per_s=first.config.observer.gains_per_s)


def truth_in_H(logs) -> np.ndarray:
    """The applied wrench with the force rotated into H (yaw of the logged state) (N x 6)."""
    truth = logs["disturbance_true"].values
    out = truth.copy()
    for k, yaw in enumerate(logs["x"].values[:, 5]):
        out[k, :3] = RollPitchYaw(0, 0, yaw).ToRotationMatrix().inverse().multiply(truth[k, :3])
    return out


# --------------------------------------------------------------------------------------------------
# The analysis
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class NearHoverAnalysis:
    """Tracking metrics of every vehicle and the first vehicle's observer metrics (module docstring).

    Args:
        disturbance_start_s: start of the window of the tracking metrics [s].
        settle_tolerance_m: error band of the settling time [m].
        steady_after_s: time after a change of the applied wrench before a segment counts as steady [s].
    """

    disturbance_start_s: float = 2.0
    settle_tolerance_m: float = 0.02
    steady_after_s: float = 1.0

    #: What sec 2.5 prints of the compensated / uncompensated ("standard near-hovering") tracking errors.
    THESIS_VALUES: typing.ClassVar[dict] = {
        "2.5.1": {"max_position_error_compensated_m": ThesisValue(0.05, "sec 2.5.1, Fig. 2.4(d): ~0.05 m", "≈"),
                  "max_position_error_uncompensated_m": ThesisValue(0.35, "sec 2.5.1, Fig. 2.4(d): ~0.35 m", "≈"),
                  "settling_time_compensated_s": ThesisValue(1.0, "sec 2.5.1, Fig. 2.4(d): less than 1 s", "<"),
                  "settling_time_uncompensated_s": ThesisValue(4.0, "sec 2.5.1, Fig. 2.4(d): more than 4 s", ">")},
        "2.5.3": {"max_position_error_compensated_m": ThesisValue(0.05, "sec 2.5.3, Fig. 2.7(d)", "<"),
                  "max_position_error_uncompensated_m": ThesisValue(0.5, "sec 2.5.3, Fig. 2.7(d)", ">")},
        "2.5.4": {"max_position_error_compensated_m": ThesisValue(0.05, "sec 2.5.4, Fig. 2.8(d)", "<"),
                  "max_position_error_uncompensated_m": ThesisValue(0.4, "sec 2.5.4, Fig. 2.8(d)", ">")},
    }

    def validate(self, scenario) -> None:
        require(scenario, "!NearHoverAnalysis", closed_loop=True, sampled_together=(
            "x", "desired_position", "disturbance_true", "wrench_ext_H", "F_ext_W"))
        require(scenario, "!NearHoverAnalysis", parts=("observer",), first_only=True)  # the observer metrics

    def evaluate(self, run: RunData) -> dict:
        metrics = {}
        for name in run.loops:
            logs = run.vehicle_logs(name)
            error = position_error(logs)
            t = logs["x"].t
            window = t >= self.disturbance_start_s
            metrics[f"max_position_error_{name}_m"] = float(error[window].max()) if window.any() else math.nan
            metrics[f"settling_time_{name}_s"] = settling_time(t, error, self.disturbance_start_s,
                                                               self.settle_tolerance_m)
        metrics.update(first_observer_metrics(run, self.steady_after_s))
        return metrics

    def figures(self, run: RunData) -> dict:
        return _figures(self, {name: run.vehicle_logs(name) for name in run.loops})


def _figures(analysis: NearHoverAnalysis, runs) -> dict:
    first_name = next(iter(runs))
    first = runs[first_name]
    truth_H = truth_in_H(first)
    estimate = first["wrench_ext_H"].values
    t = first["x"].t
    show_torque = np.abs(truth_H[:, 3:]).max() > 0
    rows = [0, 1, 2] + ([3, 4, 5] if show_torque else [])
    fig, axes = figure(len(rows) + 1, 1, title=f"Applied and estimated external wrench "
                                                f"({first_name} run); position")
    names = ("F_ext,x (X_H)", "F_ext,y (Y_H)", "F_ext,z (Z_H)", "tau_ext,x (X_B)", "tau_ext,y (Y_B)",
             "tau_ext,z (Z_B)")
    for ax, i in zip(axes[:, 0], rows):
        unit = "N" if i < 3 else "N m"
        ax.plot(t, truth_H[:, i], "k--", label="applied")
        plot_series(ax, t, estimate[:, i], labels=["estimated"], ylabel=f"{names[i]} [{unit}]",
                    colors=(("tab:red", "tab:green", "tab:blue")[i % 3],))
    ax = axes[-1, 0]
    for controller, logs in runs.items():
        style = "-" if controller == "compensated" else "--"
        plot_series(ax, logs["x"].t, logs["x"].values[:, P_W],
                    labels=[f"{a} {controller}" for a in "xyz"], ylabel="p_W [m]", styles=[style] * 3)
    ax.plot(t, first["desired_position"].values[:, :3], ":", color="0.5", lw=0.8)
    fig2, axes2 = figure(1, 1, title="Position error |p - p_d|")
    for controller, logs in runs.items():
        plot_series(axes2[0, 0], logs["x"].t, position_error(logs), labels=[controller],
                    ylabel="|p - p_d| [m]", colors=("tab:blue" if controller == "compensated" else "tab:orange",))
    axes2[0, 0].axhline(analysis.settle_tolerance_m, color="0.5", ls=":", lw=0.8)
    return {"wrench_and_position": fig, "position_error": fig2}
