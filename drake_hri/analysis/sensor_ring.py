"""Chapter 3: human-UAV physical interaction through the sensor ring (sec 3.7, 3.8).

The scenarios (``scenarios/ch3.yaml``) fly the table-3.1 quadrotor in the loop of thesis Fig. 3.3::

    wind / constant force ─┐                      ┌──────── ring ◄── human (pushes, presses)
    human ─────────────────┴► plant (table 3.1) ──┤ x
                                 ▲                └─► SampledState ─► x_measured
                     RotorAllocation ◄── Geometric ◄── Admittance ◄── interaction_filter
                          │ produced_wrench_B   ▲ wrench_dis_B   ▲ reference   ▲ F_int_W
                          └──► MomentumObserver ──► WrenchSplitter ─┴─────────────┘ (buttons)

Analyses:

* :class:`HilAnalysis` (sec 3.7, Fig. 3.6): a constant force in H from the first wrench step's start; buttons
  pressed by a timeline independent of the force (``!Press``) or by pushes (``!Push``). Metrics
  ``hil_<window>_F_int_<axis>_N`` and ``hil_<window>_F_dis_<axis>_N``: mean estimated interaction and
  disturbance force in H over the last half of each window (``none``: after the force starts, before the
  first press or push; a held press is named by its sensors, ``s4s5``; a push group ``push<k>``);
  ``hil_<window>_F_int_error_N`` / ``_F_dis_error_N``: the norm of that mean minus the mean applied human
  force / wind in H (the split's separation errors);
  ``hil_<window>_F_int_B_<axis>_N`` the interaction force in B, ``hil_<window>_max_tilt_rad`` the largest
  tilt of z_B in that half window.
* :class:`PushAnalysis` (sec 3.8.1, Fig. 3.8): real pushes (continuous, impacts, two points); buttons from
  the ring model. Metrics per push group k (pushes sharing a window): ``push<k>_displacement_along_m`` /
  ``_across_m`` (from the push's start to ``settle_s`` after its end, along / across the push direction),
  ``push<k>_drift_after_m`` (from then to the next push); ``max_tilt_change_rad`` (largest change of roll or
  pitch from the start); with a controller that commands the attitude (geometric): ``max_step_pddot_a_mps2``
  (largest per-period change of the admittance acceleration), ``max_step_rpy_d_rad_at_button_change`` and
  ``max_step_rpy_d_rad_elsewhere`` (of the commanded roll/pitch).
* :class:`CircleStiffnessAnalysis` (sec 3.8.2, Fig. 3.10): one vehicle per stiffness S on the same circle
  under the same pushes. Metrics ``offset_after_push_m_S<s>``: distance [m] of the vehicle from where the
  original circle puts it (p_d(t)) ``settle_after_push_s`` after the last push; ``return_time_s_S<s>``
  (S > 0): time after the last push's end from which that distance stays below ``return_tolerance_m`` (inf,
  None in metrics.json, if not within the run); ``max_offset_m_S<s>``.

Every analysis also reports ``solver_failures`` and the QP solve time (``qp_solve_time_us_median``,
``qp_solve_time_us_p99``), per vehicle suffixed as its other metrics.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hri.analysis.series import RunData, ThesisValue, require
from drake_hri.disturbances import ButtonPress, RingPush
from drake_hri.plant import P_W
from drake_hri.viz import figure, plot_series

XYZ = ("x", "y", "z")


def solver_metrics(run: RunData, name: str, suffix: str = "") -> dict:
    """Solver failures and solve-time statistics of one vehicle's splitter."""
    times = run.loops[name].systems["splitter"].solve_times_s() * 1e6
    return {
        f"solver_failures{suffix}": float(run.logs[f"{name}/solver_failures"].values[-1, 0]),
        f"qp_solve_time_us_median{suffix}": float(np.median(times)) if times.size else 0.0,
        f"qp_solve_time_us_p99{suffix}": float(np.percentile(times, 99)) if times.size else 0.0,
    }


def _interaction_figure(logs, title: str):
    """Thesis-style panels (Figs. 3.6, 3.8): buttons, estimated interaction/disturbance force, admittance."""
    fig, axes = figure(4, 1, title=title, height_per_row=2.2)
    b = logs["buttons"]
    offsets = b.values + 1.2 * np.arange(b.values.shape[1])
    plot_series(axes[0, 0], b.t, offsets, labels=b.labels, ylabel="button state (offset) [-]",
                colors=("tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple", "tab:brown",
                        "tab:pink", "black"))
    i, d = logs["wrench_int_H"], logs["wrench_dis_H"]
    plot_series(axes[1, 0], i.t, i.values[:, :3], labels=["F_int x (H)", "F_int y (H)", "F_int z (H)"],
                ylabel="F_int [N]")
    plot_series(axes[2, 0], d.t, d.values[:, :3], labels=["F_dis x (H)", "F_dis y (H)", "F_dis z (H)"],
                ylabel="F_dis [N]")
    r, d = logs["position_reference"], logs["desired_position"]
    dev = r.values[:, :3] - np.column_stack([np.interp(r.t, d.t, d.values[:, k]) for k in range(3)])
    plot_series(axes[3, 0], r.t, dev, labels=["x_a - x_d", "y_a - y_d", "z_a - z_d"],
                ylabel="admittance offset [m]")
    return fig


# --------------------------------------------------------------------------------------------------
# ch3_hil
# --------------------------------------------------------------------------------------------------
def hil_windows(presses: typing.Sequence[ButtonPress], force_start_s: float, pushes=()):
    """{name: (t0, t1)} of the HIL metric windows: "none" (force on, no button yet) and one per held press,
    named by its sensors (s4s5), and one per push group, ``push<k>`` in time order; the short impacts
    (< 1 s) get none."""
    starts = [p.t_start_s for p in presses] + [p.t_start_s for p in pushes]
    windows = {"none": (force_start_s, min(starts) if starts else math.inf)}
    for p in presses:
        if p.t_end_s - p.t_start_s >= 1.0:
            windows["".join(f"s{s}" for s in sorted(p.sensors))] = (p.t_start_s, p.t_end_s)
    for k, ((t0, t1), _) in enumerate(push_groups(pushes)):
        if t1 - t0 >= 1.0:
            windows[f"push{k + 1}"] = (t0, t1)
    return windows


def _in_H(log, x) -> np.ndarray:
    """The force rows [:3] of a [f_W; ...] log rotated into H (yaw of the state log at the same samples)."""
    out = np.empty((len(log.t), 3))
    for k, (f, yaw) in enumerate(zip(log.values[:, :3], x.values[:, 5])):
        out[k] = RollPitchYaw(0.0, 0.0, yaw).ToRotationMatrix().inverse().multiply(f)
    return out


def _only_vehicle(run: RunData) -> str:
    if len(run.loops) != 1:
        raise ValueError(f"analysis: needs exactly one vehicle; the scenario has {sorted(run.loops)}")
    return next(iter(run.loops))


def _hil_vector(window: str, key: str, value, reference: str, relation: str = "=") -> dict:
    """Thesis values of the three components ``hil_<window>_<key>_<axis>_N``."""
    return {f"hil_{window}_{key}_{axis}_N": ThesisValue(v, reference, relation) for axis, v in zip(XYZ, value)}


@dataclasses.dataclass
class HilAnalysis:
    """The HIL test's window means (module docstring); the force starts with the vehicle's first wrench step."""

    #: Sec 3.7's split of F_ext = [2, -2, 0] N (in H) for each held press (Fig. 3.6(d-f)).
    THESIS_VALUES: typing.ClassVar[dict] = {"3.7": {
        **_hil_vector("none", "F_dis", [2.0, -2.0, 0.0], "sec 3.7: no sensor active, the whole F_ext is disturbance"),
        **_hil_vector("s3", "F_int", [0.0, -2.0, 0.0], "sec 3.7: s3, F_int approx. [0 -2 0] N", "≈"),
        **_hil_vector("s4", "F_int", [2.0, -2.0, 0.0], "sec 3.7: F_int = [2 -2 0] N at t = 35 s (s4)"),
        **_hil_vector("s5", "F_int", [2.0, 0.0, 0.0], "sec 3.7: F_int = [2 0 0] N at t = 45 s (s5)"),
        **_hil_vector("s4s5", "F_int", [2.0, -2.0, 0.0], "sec 3.7: F_int = [2 -2 0] N at t = 54 s (s4 and s5)"),
        **_hil_vector("s7", "F_dis", [2.0, -2.0, 0.0], "sec 3.7: s7, all of F_ext is disturbance"),
    }}

    def validate(self, scenario) -> None:
        require(scenario, "!HilAnalysis", one_vehicle=True, parts=("ring", "splitter"))

    def evaluate(self, run: RunData) -> dict:
        name = _only_vehicle(run)
        logs, config = run.vehicle_logs(name), run.loops[name].config
        metrics = solver_metrics(run, name)
        steps = config.wrench_steps()
        force_start = min((s_.t_start_s for s_ in steps), default=0.0)
        x = logs["x"]
        log_period = run.scenario.log_period_s
        truth = {"F_int": _in_H(logs["human_true"], x), "F_dis": _in_H(logs["disturbance_true"], x)}
        for window, (t0, t1) in hil_windows(config.presses(), force_start, config.pushes()).items():
            t1 = min(t1, run.scenario.duration_s)
            if t1 - t0 < 2 * log_period:
                continue  # window outside the run
            half = 0.5 * (t0 + t1)
            inside = (x.t >= half) & (x.t <= t1)
            for key, log in (("F_int", logs["wrench_int_H"]), ("F_dis", logs["wrench_dis_H"])):
                mean = log.window(half, t1).values[:, :3].mean(axis=0)
                for axis, value in zip(XYZ, mean):
                    metrics[f"hil_{window}_{key}_{axis}_N"] = float(value)
                metrics[f"hil_{window}_{key}_error_N"] = float(np.linalg.norm(
                    mean - truth[key][inside].mean(axis=0)))
            # The same interaction force in B (the frame of the sensors), and the tilt that separates B from H.
            states = x.window(half, t1).values
            F_W = logs["wrench_int_W"].window(half, t1).values[:, :3]
            F_B = np.mean([RollPitchYaw(s_[3:6]).ToRotationMatrix().inverse().multiply(f)
                           for s_, f in zip(states, F_W)], axis=0)
            for axis, value in zip(XYZ, F_B):
                metrics[f"hil_{window}_F_int_B_{axis}_N"] = float(value)
            metrics[f"hil_{window}_max_tilt_rad"] = float(np.max(np.arccos(
                np.cos(states[:, 3]) * np.cos(states[:, 4]))))
        return metrics

    def figures(self, run: RunData) -> dict:
        logs = run.vehicle_logs(_only_vehicle(run))
        return {"ch3_hil": _interaction_figure(
            logs, "HIL: constant force [2, -2, 0] N in H, buttons pressed by hand (Fig. 3.6)")}


# --------------------------------------------------------------------------------------------------
# ch3_push_hover
# --------------------------------------------------------------------------------------------------
def push_groups(pushes: typing.Sequence[RingPush]):
    """Pushes grouped by identical windows (a multi-contact push is one group), in time order."""
    groups: typing.Dict[tuple, list] = {}
    for p in pushes:
        groups.setdefault((p.t_start_s, p.t_end_s), []).append(p)
    return sorted(groups.items())


def continuity_metrics(logs, guard_steps: int = 2) -> dict:
    """Largest per-period step of the admittance acceleration pddot_a [m/s^2] and of the commanded roll and
    pitch [rad], the latter separately within ``guard_steps`` periods of a button change (where the split,
    hence the disturbance feedforward, switches) and elsewhere; NaN (a value the run never reached) for a run
    shorter than two log periods, which has no step."""
    a = logs["position_reference"].values[:, 6:9]
    rpy = logs["rpy_d"]
    if len(rpy.t) < 2 or len(a) < 2:
        return dict.fromkeys(("max_step_pddot_a_mps2", "max_step_rpy_d_rad_at_button_change",
                              "max_step_rpy_d_rad_elsewhere"), math.nan)
    steps = np.max(np.abs(np.diff(rpy.values[:, :2], axis=0)), axis=1)
    b = logs["buttons"]
    changes = b.t[1:][np.any(np.diff(b.values, axis=0) != 0, axis=1)]
    T = rpy.t[1] - rpy.t[0]
    near = np.zeros(len(steps), dtype=bool)
    for t in changes:
        near |= np.abs(rpy.t[1:] - t) <= guard_steps * T + 1e-9
    return {"max_step_pddot_a_mps2": float(np.max(np.linalg.norm(np.diff(a, axis=0), axis=1))),
            "max_step_rpy_d_rad_at_button_change": float(steps[near].max()) if near.any() else 0.0,
            "max_step_rpy_d_rad_elsewhere": float(steps[~near].max()) if not near.all() else 0.0}


@dataclasses.dataclass
class PushAnalysis:
    """Displacements per push and the continuity of the reference (module docstring).

    Args:
        settle_s: time after each push's end at which the vehicle's rest position is measured [s]; the drift
            after a push is measured from then to the next push's start (or the end of the run).
    """

    settle_s: float = 8.0

    def validate(self, scenario) -> None:
        require(scenario, "!PushAnalysis", one_vehicle=True, parts=("ring", "splitter"), closed_loop=True)

    def evaluate(self, run: RunData) -> dict:
        name = _only_vehicle(run)
        logs, config = run.vehicle_logs(name), run.loops[name].config
        duration = run.scenario.duration_s
        metrics = solver_metrics(run, name)
        x = logs["x"]
        groups = push_groups(config.pushes())
        for k, ((t0, t1), group) in enumerate(groups):
            if t0 >= duration:  # a push the run never reached
                for key in ("displacement_along_m", "displacement_across_m", "drift_after_m"):
                    metrics[f"push{k + 1}_{key}"] = math.nan
                continue
            total = sum(p.force(0.5 * (t0 + t1)) for p in group)  # in H; H = W at the reference's zero yaw
            direction = np.array([total[0], total[1], 0.0]) / np.linalg.norm(total[:2])
            t_next = groups[k + 1][0][0] if k + 1 < len(groups) else duration
            p_before = x.at(t0)[P_W]
            p_rest = x.at(min(t1 + self.settle_s, t_next))[P_W]
            moved = p_rest - p_before
            metrics[f"push{k + 1}_displacement_along_m"] = float(moved @ direction)
            metrics[f"push{k + 1}_displacement_across_m"] = float(np.linalg.norm(moved[:2] - (moved @ direction)
                                                                                 * direction[:2]))
            metrics[f"push{k + 1}_drift_after_m"] = float(np.linalg.norm(x.at(t_next)[P_W] - p_rest))
        rpy = x.values[:, 3:5]
        metrics["max_tilt_change_rad"] = float(np.abs(rpy - rpy[0]).max())
        if "rpy_d" in logs:  # a controller that commands an attitude (the geometric one)
            metrics.update(continuity_metrics(logs))
        return metrics

    def figures(self, run: RunData) -> dict:
        logs = run.vehicle_logs(_only_vehicle(run))
        x = logs["x"]
        fig = _interaction_figure(logs, f"{run.scenario.description[:70]}... (cf. Fig. 3.8)")
        fig_xy, ax = figure(1, 1, title="XY path during the interaction (Fig. 3.8(b))", width=5.0,
                            height_per_row=4.5, sharex=False)
        ax = ax[0, 0]
        ax.plot(x.values[:, 0], x.values[:, 1], color="tab:red", label="vehicle")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.axis("equal")
        ax.grid(True, alpha=0.3)
        ax.legend()
        return {"ch3_push_hover": fig, "ch3_push_hover_xy": fig_xy}


# --------------------------------------------------------------------------------------------------
# ch3_circle_stiffness
# --------------------------------------------------------------------------------------------------
def stiffness_suffix(S: float) -> str:
    """Metric suffix of a stiffness: 0 -> S0, 0.1 -> S0_1, 0.5 -> S0_5."""
    return "S" + f"{S:g}".replace(".", "_")


def return_time(t, distance, t_from: float, tolerance: float) -> float:
    """Time after ``t_from`` from which ``distance`` stays <= ``tolerance`` to the end (inf if it never settles,
    i.e. it is still outside at the last sample)."""
    outside = np.flatnonzero((t >= t_from) & (distance > tolerance))
    if not outside.size:
        return 0.0
    if outside[-1] == len(t) - 1:
        return math.inf
    return float(t[outside[-1] + 1] - t_from)


@dataclasses.dataclass
class CircleStiffnessAnalysis:
    """Offset from the original circle and return time, one vehicle per stiffness (module docstring).

    Args:
        settle_after_push_s: when, after the last push's end, the offset metric is taken [s].
        return_tolerance_m: "back on the circle" distance [m].
    """

    settle_after_push_s: float = 20.0
    return_tolerance_m: float = 0.05

    def _offsets(self, run: RunData, name: str):
        logs = run.vehicle_logs(name)
        x, desired = logs["x"], logs["desired_position"]
        return x.t, np.linalg.norm(x.values[:, :3] - desired.values[:, :3], axis=1)

    def validate(self, scenario) -> None:
        require(scenario, "!CircleStiffnessAnalysis", parts=("ring", "splitter", "admittance"), closed_loop=True,
                pushes=True, sampled_together=("x", "desired_position"))

    def evaluate(self, run: RunData) -> dict:
        metrics = {}
        for name, loop in run.loops.items():
            S = loop.config.admittance.stiffness_Npm
            tag = stiffness_suffix(S)
            t_last = max(p.t_end_s for p in loop.config.pushes())
            metrics.update(solver_metrics(run, name, "_" + tag))
            t, offset = self._offsets(run, name)
            t_eval = min(t_last + self.settle_after_push_s, run.scenario.duration_s)
            metrics[f"offset_after_push_m_{tag}"] = float(np.interp(t_eval, t, offset))
            after = t >= t_last
            if S > 0:
                metrics[f"return_time_s_{tag}"] = return_time(t, offset, t_last, self.return_tolerance_m)
            metrics[f"max_offset_m_{tag}"] = float(offset[after].max()) if after.any() else 0.0
        return metrics

    def figures(self, run: RunData) -> dict:
        n = len(run.loops)
        fig_xy, axes_xy = figure(1, n, title="Circle under pushes (Fig. 3.10(a-c))", width=4.2 * n,
                                 height_per_row=4.2, sharex=False)
        fig_f, axes_f = figure(2, n, title="Estimated forces (Fig. 3.10(d-i))", width=4.2 * n)
        for k, (name, loop) in enumerate(run.loops.items()):
            logs = run.vehicle_logs(name)
            x, desired = logs["x"], logs["desired_position"]
            ax = axes_xy[0, k]
            ax.plot(desired.values[:, 0], desired.values[:, 1], color="tab:blue", label="original circle p_d")
            ax.plot(x.values[:, 0], x.values[:, 1], color="tab:red", label="vehicle")
            ax.set_title(f"S = {loop.config.admittance.stiffness_Npm:g} N/m")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.axis("equal")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
            i, d = logs["wrench_int_H"], logs["wrench_dis_H"]
            plot_series(axes_f[0, k], i.t, i.values[:, :2], labels=["F_int x (H)", "F_int y (H)"],
                        ylabel="F_int [N]")
            plot_series(axes_f[1, k], d.t, d.values[:, :2], labels=["F_dis x (H)", "F_dis y (H)"],
                        ylabel="F_dis [N]")
        return {"ch3_circle_xy": fig_xy, "ch3_circle_forces": fig_f}
