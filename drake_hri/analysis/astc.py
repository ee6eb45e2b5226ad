"""Chapter 4: the adaptive super-twisting controller (ASTC) on the table-4.1 quadrotor (sec 4.4).

The scenarios (``scenarios/ch4.yaml``) fly one vehicle under the ASTC (sec 4.4.2: a sinusoid in X and Y of about
+-20 deg of tilt, an initial position error, force steps applied and removed at different times, the
controller's mass and inertia off by 10 %, noise on p, p', p'' and omega_B), or, for sec 4.4.3, the same run with
the ASTC (vehicle ``astc``) and with the standard STC (``stc``: adaptation off, fixed gains [20, 20, 20, 2]) in one
diagram, with the same noise; every metric then appears twice, suffixed ``_astc`` and ``_stc``.

Loop: reference -> AdaptiveSuperTwistingController -> RotorAllocation (true b, d, l: the thesis treats them as
known) -> plant; AdditiveNoise (``!NoisyState``) on the state (p, p', omega_B) and on p'' (the plant's
generalized acceleration), redrawn every T_e, feeds the controller with no sample of delay; the force steps act
in the world frame.

Metrics (window W = [transient_s, duration_s], the run after the initial transient; errors from the true
plant state against the reference, sampled every ``log_period_s``):

* ``rms_position_error_m``: sqrt(mean over W of |p - p_d|^2).
* ``max_position_error_m``: max over W of |p - p_d|.
* ``yaw_rms_error_rad``: sqrt(mean over W of wrap(psi - psi_d)^2).
* ``chattering_index`` [1/s]: total variation per second over W of the commanded thrust and torques,
  each normalised and summed: ``TV(rho)/(m g) + TV(tau_x)/tau_xy_max + TV(tau_y)/tau_xy_max +
  TV(tau_z)/tau_z_max``, TV = sum of |u_{k+1} - u_k| over the controller samples (logged at T_e) divided
  by the window's length; m g is the plant's hover thrust, tau_xy_max = k_f l u_max (one rotor at its
  bound, the opposite at 0) and tau_z_max = 2 k_m u_max the torque ranges of the rotor bounds.
* ``alpha_peak_<axis>`` (x, y, z, psi): max of the super-twisting gain alpha over W;
  ``alpha_baseline_<axis>``: its median over [transient_s, first force step) (the noise-driven level).
* ``max_tilt_deg``: max over W of |roll| and |pitch| (the thesis' trajectory reaches about 20 deg).
* ``position_error_hf_rms_m``: RMS over W of the norm of the high-frequency part of e_p = p - p_d (the
  "noisy tracking" of sec 4.4.3): e_p sampled every T_e minus its Savitzky-Golay smoothing (least-squares
  quadratic over a centred window of ``HF_WINDOW_S`` = 50 ms, 51 samples; the smoothing's gain is 0.98
  at 10 Hz, 0.5 at 25 Hz and below 0.21 in magnitude from 30 Hz up). The motion (the sinusoid, the
  force-step responses, below a few Hz) is removed; what the chattering leaves in the position above
  about 30 Hz remains (:func:`high_frequency_part`). The window drops the half-span at each end of W.
* ``real_time_factor``: simulated over wall-clock time.
"""

from __future__ import annotations

import dataclasses
import typing

import numpy as np

from drake_hri.analysis.series import RunData, ThesisValue, require
from drake_hri.control.astc import wrap_angle
from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY
from drake_hri.viz import AXIS_COLORS, figure, plot_series

CHANNELS = ("x", "y", "z", "psi")
#: Span of the centred smoothing window that defines the high-frequency part of e_p [s].
HF_WINDOW_S = 0.05


def position_error(logs, fast: bool = False) -> np.ndarray:
    """(N, 3) p - p_d [m] at the log samples (``fast``: at every controller sample)."""
    suffix = "_fast" if fast else ""
    return logs["x" + suffix].values[:, P_W] - logs["position_reference" + suffix].values[:, 0:3]


def high_frequency_part(values, span_samples: int) -> np.ndarray:
    """``values`` minus its Savitzky-Golay smoothing (least-squares quadratic over ``span_samples``, odd).

    ``values`` (N, m) are uniformly sampled; the result (N - span + 1, m) is aligned with
    ``values[h:N - h]``, h = span // 2 (no padding at the ends). A quadratic fit is exact for every
    polynomial of degree <= 3 on a symmetric window, so the residual of a slow signal is of order
    h^4 times its fourth derivative, and a component whose period is much shorter than the span passes
    almost whole."""
    if not (isinstance(span_samples, (int, np.integer)) and span_samples >= 5 and span_samples % 2 == 1):
        raise ValueError(f"high_frequency_part span_samples = {span_samples!r}: must be an odd integer >= 5")
    values = np.asarray(values, dtype=float)
    values = values.reshape(len(values), -1)
    if len(values) < span_samples:
        raise ValueError(f"high_frequency_part: {len(values)} samples, fewer than span_samples = "
                         f"{span_samples}")
    h = span_samples // 2
    offsets = np.arange(-h, h + 1, dtype=float)
    kernel = np.linalg.pinv(np.vander(offsets, 3, increasing=True))[0]  # the fit's value at offset 0
    windows = np.lib.stride_tricks.sliding_window_view(values, span_samples, axis=0)  # (N - 2h, m, span)
    return values[h:len(values) - h] - windows @ kernel


def position_error_hf_rms(logs, t0: float, t1: float, period_s: float) -> float:
    """RMS over [t0, t1] of |high-frequency part of e_p| (module doc), e_p sampled every ``period_s``."""
    t = logs["x_fast"].t
    span = 2 * int(round(HF_WINDOW_S / (2.0 * period_s))) + 1
    hf = np.linalg.norm(high_frequency_part(position_error(logs, fast=True), span), axis=1)
    h = span // 2
    t_hf = t[h:len(t) - h]
    inside = (t_hf >= t0) & (t_hf <= t1)
    return float(np.sqrt(np.mean(hf[inside] ** 2)))


def yaw_error(logs) -> np.ndarray:
    """(N,) wrap(psi - psi_d) [rad] at the log samples."""
    return wrap_angle(logs["x"].values[:, RPY][:, 2] - logs["attitude_reference"].values[:, 2])


def chattering_index(wrench_cmd, plant_params: MultirotorParams, t0: float, t1: float) -> float:
    """Normalised total variation per second of [rho, tau_x, tau_y, tau_z] over [t0, t1] (module doc)."""
    w = wrench_cmd.window(t0, t1)
    rotor = plant_params.rotors[0]
    u_max = float(np.max(plant_params.u_max))
    scale = np.array([plant_params.weight_N, rotor.k_f * rotor.arm_length_m * u_max,
                      rotor.k_f * rotor.arm_length_m * u_max, 2.0 * rotor.k_m * u_max])
    tv = np.sum(np.abs(np.diff(w.values, axis=0)), axis=0)
    return float(np.sum(tv / scale) / (w.t[-1] - w.t[0]))


def evaluate_metrics(logs, *, transient_s: float, duration_s: float, force_steps, sampling_time_s: float,
                     plant_params: MultirotorParams) -> dict:
    """The metrics of the module docstring from one vehicle's logs (``f_ext``: the applied wrench)."""
    t = logs["x"].t
    mask = (t >= transient_s) & (t <= duration_s)
    if np.count_nonzero(mask) < 2:  # the run ended before the window (an interrupted run)
        keys = ["rms_position_error_m", "max_position_error_m", "yaw_rms_error_rad", "chattering_index",
                "max_tilt_deg", "position_error_hf_rms_m"]
        keys += [f"alpha_{kind}_{c}" for c in CHANNELS for kind in ("peak", "baseline")]
        return dict.fromkeys(keys, float("nan"))
    e_p = np.linalg.norm(position_error(logs), axis=1)[mask]
    e_psi = yaw_error(logs)[mask]
    tilt = np.abs(logs["x"].values[mask][:, RPY][:, :2])
    metrics = {
        "rms_position_error_m": float(np.sqrt(np.mean(e_p ** 2))),
        "max_position_error_m": float(np.max(e_p)),
        "yaw_rms_error_rad": float(np.sqrt(np.mean(e_psi ** 2))),
        "chattering_index": chattering_index(logs["wrench_cmd"], plant_params, transient_s, duration_s),
        "max_tilt_deg": float(np.degrees(np.max(tilt))),
        "position_error_hf_rms_m": position_error_hf_rms(logs, transient_s, duration_s, sampling_time_s),
    }
    alpha = logs["alpha"]
    first_step = min([s.t_start_s for s in force_steps], default=duration_s)
    quiet = alpha.window(transient_s, max(first_step, transient_s))
    window = alpha.window(transient_s, duration_s)
    for k, c in enumerate(CHANNELS):
        metrics[f"alpha_peak_{c}"] = float(np.max(window.values[:, k]))
        metrics[f"alpha_baseline_{c}"] = (float(np.median(quiet.values[:, k])) if len(quiet.t)
                                          else float("nan"))
    return metrics


# --------------------------------------------------------------------------------------------------
# Figures in the style of figs 4.3 to 4.6
# --------------------------------------------------------------------------------------------------
def tracking_figure(logs, title: str):
    """Fig 4.3: p and p_d, psi and psi_d, e_p, e_psi."""
    fig, axes = figure(4, 1, title=title)
    t = logs["x"].t
    x = logs["x"].values
    ref = logs["position_reference"].values
    plot_series(axes[0, 0], t, x[:, P_W], labels=("x", "y", "z"), ylabel="p [m]")
    plot_series(axes[0, 0], t, ref[:, 0:3], labels=("x_d", "y_d", "z_d"), ylabel="p [m]",
                styles=("--", "--", "--"))
    plot_series(axes[1, 0], t, np.column_stack([x[:, 5], logs["attitude_reference"].values[:, 2]]),
                labels=("psi", "psi_d"), ylabel="yaw [rad]", styles=("-", "--"), colors=("tab:red", "k"))
    plot_series(axes[2, 0], t, position_error(logs), labels=("e_x", "e_y", "e_z"), ylabel="e_p [m]")
    plot_series(axes[3, 0], t, yaw_error(logs), labels=("e_psi",), ylabel="e_psi [rad]")
    return fig


def signals_figure(logs, title: str):
    """Fig 4.4: external force, sliding variables, adaptive gains, nominal feedforward."""
    fig, axes = figure(5, 1, title=title)
    colors = AXIS_COLORS[:3] + ("tab:purple",)
    plot_series(axes[0, 0], logs["f_ext"].t, logs["f_ext"].values[:, :3], labels=("f_x", "f_y", "f_z"),
                ylabel="f_ext (W) [N]")
    plot_series(axes[1, 0], logs["sigma"].t, logs["sigma"].values, labels=logs["sigma"].labels,
                ylabel="sigma [m/s^3, rad/s]", colors=colors)
    plot_series(axes[2, 0], logs["alpha"].t, logs["alpha"].values, labels=logs["alpha"].labels,
                ylabel="alpha [-]", colors=colors)
    plot_series(axes[3, 0], logs["u_ff"].t, logs["u_ff"].values[:, :1], labels=("zeta_dot_ff",),
                ylabel="u_ff thrust rate [N/s]")
    plot_series(axes[4, 0], logs["u_ff"].t, logs["u_ff"].values[:, 1:], labels=("tau_x", "tau_y", "tau_z"),
                ylabel="u_ff torque [N m]", colors=colors[1:])
    return fig


def inputs_figure(runs: dict, title: str):
    """Fig 4.5: thrust rho and torques tau_B of each run (one column per controller)."""
    fig, axes = figure(2, len(runs), title=title, width=6.0 * len(runs))
    for j, (name, logs) in enumerate(runs.items()):
        w = logs["wrench_cmd"]
        plot_series(axes[0, j], w.t, w.values[:, :1], labels=(f"rho ({name})",), ylabel="thrust [N]")
        plot_series(axes[1, j], w.t, w.values[:, 1:], labels=("tau_x", "tau_y", "tau_z"),
                    ylabel=f"torque ({name}) [N m]", colors=AXIS_COLORS[1:4])
    return fig


def errors_figure(runs: dict, title: str):
    """Fig 4.6: position error of each run."""
    fig, axes = figure(len(runs), 1, title=title)
    for j, (name, logs) in enumerate(runs.items()):
        plot_series(axes[j, 0], logs["x"].t, position_error(logs), labels=("e_x", "e_y", "e_z"),
                    ylabel=f"e_p {name} [m]")
    return fig


# --------------------------------------------------------------------------------------------------
# The analysis
# --------------------------------------------------------------------------------------------------
def _vehicle_logs(run: RunData, name: str) -> dict:
    logs = run.vehicle_logs(name)
    logs["f_ext"] = logs["disturbance_true"]
    return logs


@dataclasses.dataclass
class AstcAnalysis:
    """The ASTC metrics of every vehicle (module docstring), suffixed ``_<vehicle>`` when there are several.

    Args:
        transient_s: start of the metrics window W [s] (the initial error has decayed by then).
    """

    transient_s: float = 6.0

    #: Sec 4.4.2's tilt of the sinusoid and sec 4.4.3's fixed STC gains [alpha_x alpha_y alpha_z alpha_psi].
    THESIS_VALUES: typing.ClassVar[dict] = {
        "4.4.2": {"max_tilt_deg": ThesisValue(20.0, "sec 4.4.2: roll and pitch reach up to +-20 deg", "≈")},
        "4.4.3": {**{f"max_tilt_deg_{c}": ThesisValue(20.0, "sec 4.4.2 (the same simulation): up to +-20 deg",
                                                      "≈") for c in ("astc", "stc")},
                  **{f"alpha_{kind}_{axis}_stc": ThesisValue(gain, "sec 4.4.3: STC gains fixed to [20 20 20 2]")
                     for kind in ("peak", "baseline")
                     for axis, gain in zip(("x", "y", "z", "psi"), (20.0, 20.0, 20.0, 2.0))}},
    }

    def validate(self, scenario) -> None:
        from drake_hri.station import config as cfg
        require(scenario, "!AstcAnalysis", controller=cfg.Astc,  # !Stc is one too
                sampled_together=("x", "position_reference", "attitude_reference"))
        if not 0.0 <= self.transient_s < scenario.duration_s:
            raise ValueError(f"analysis.transient_s: {self.transient_s!r}; must lie in [0, duration_s = "
                             f"{scenario.duration_s!r})")

    def evaluate(self, run: RunData) -> dict:
        duration = run.scenario.duration_s
        metrics = {}
        for name, loop in run.loops.items():
            m = evaluate_metrics(_vehicle_logs(run, name), transient_s=self.transient_s, duration_s=duration,
                                 force_steps=loop.config.wrench_steps(),
                                 sampling_time_s=loop.config.controller.params.sampling_time_s,
                                 plant_params=loop.params)
            suffix = f"_{name}" if len(run.loops) > 1 else ""
            metrics.update({f"{k}{suffix}": v for k, v in m.items()})
        return metrics

    def figures(self, run: RunData) -> dict:
        runs = {name.upper(): _vehicle_logs(run, name) for name in run.loops}
        if len(runs) == 1:
            (label, logs), = runs.items()
            return {"tracking": tracking_figure(logs, f"{label} tracking (fig 4.3)"),
                    "astc_signals": signals_figure(logs, f"{label}: f_ext, sigma, alpha, feedforward (fig 4.4)"),
                    "inputs": inputs_figure(runs, f"{label} thrust and torques (fig 4.5a)")}
        names = " vs ".join(runs)
        figures = {"inputs_" + "_vs_".join(run.loops): inputs_figure(runs, f"Thrust and torques: {names} (fig 4.5)"),
                   "errors_" + "_vs_".join(run.loops): errors_figure(runs, f"Position error: {names} (fig 4.6)")}
        for name in list(run.loops)[1:]:
            logs = runs[name.upper()]
            figures[f"tracking_{name}"] = tracking_figure(logs, f"{name.upper()} tracking")
            figures[f"{name}_signals"] = signals_figure(logs, f"{name.upper()}: f_ext, sigma, alpha, feedforward")
        return figures
