"""Chapter 6: human-UAV physical interaction with the fully actuated hexarotor (sec 6.4), analysed from the logs.

The scenarios (``scenarios/ch6.yaml``) fly one or two vehicle loops of the station
(:func:`~drake_hri.station.AddVehicleLoop`):

* sec 6.4.1 (Figs. 6.5, 6.6, :class:`InteractionAnalysis`): the table-6.1 hexarotor under the fully actuated
  ASTC (``!FullyActuatedAstc``, (6.27)-(6.35)) tracks a reference shaped by the position admittance (6.15) and
  the orientation admittance (6.16), both driven by the momentum observer's interaction wrench estimate
  (6.10)-(6.14); the interaction wrenches are scheduled steps (``!WrenchStep``).
* sec 6.4.2 (Fig. 6.7, :class:`ComparisonAnalysis`): the same loop and a quadrotor with the same mass, inertia,
  k_f, k_m and arm length (``!SameDynamicsQuadrotor``) under the chapter-4 ASTC with the same position
  admittance and observer, in one diagram, pushed by the same force.
* sec 6.4.1's chattering (as sec 4.4.3 for chapter 4, :class:`AstcVsStcAnalysis`): the sec 6.4.1 run with the
  ASTC, then the same loop with adaptation off and the gains fixed to that run's peak alpha.

Beyond the thesis, the loop's ``admittance_limit`` / ``orientation_tilt_limit`` limit the admittances to the
rotors' wrench set (:mod:`drake_hri.wrench_set`) and ``allocation: torque_priority`` picks the hexarotor's
saturation; the ``*_bounded`` scenarios fly the thesis timelines with the rotor bounds enforced.

Each loop (station signals in brackets)::

    reference -> admittance (p) [position_reference] ---------------> controller -> allocation -> plant
              -> orientation admittance (Theta) [attitude_reference] ->    ^             | produced_wrench_B
    plant x -> observer sample (T_e) -> MomentumObserver <--------------------------------+
                                   | F_ext_W -> admittance F_a [force_input], tau_ext_B -> tau_a [torque_input]

The controllers read the plant state at their samples (``!TrueState``: no noise, no delay); the observer reads
a zero-order-held sample at its own period (``x_measured_delay_steps = 1``). The analyses read the signals
``x``, ``position_reference``, ``position_deviation``, ``attitude_reference``, ``desired_attitude``,
``wrench_ext_B`` (the estimate), ``disturbance_true`` (the applied wrench), ``saturation``, ``rotor_command``,
``wrench_cmd``, ``force_input``, ``torque_input`` and the scenario's ``fast_logs`` ``wrench_cmd`` (and ``alpha``
for :class:`AstcVsStcAnalysis`) at the controller period.

Metrics (times in s, angles in rad, forces in N, torques in N m):

* per interaction window ``w`` (``force``, ``torque``, ``both``: the configured windows in order of
  start): ``<w>_estimate_t95_s`` -- first time after the onset at which every applied component is
  estimated to >= 95 %; ``<w>_estimate_rel_error_after_1s`` -- max over the window's remaining time after
  onset + 1 s of |estimate - applied| / |applied| (wrench norm of the applied components);
* ``<w>_delta_p_ref_m`` / ``<w>_delta_theta_ref_rad``: norm of the change of the admittance deviation
  (p_a - p_d, Theta_a - Theta_d) over the window; ``<w>_max_position_error_m``,
  ``<w>_max_orientation_error_rad``: tracking errors (|p - p_a|, angle of R_a^T R) in the window;
* ``<w>_max_position_error_after_1s_m``, ``<w>_max_orientation_error_after_1s_rad``: the same from onset
  + 1 s (the observer's convergence); ``<w>_window_max_force_input_N``, ``<w>_window_max_torque_input_Nm``:
  max norm of the force / torque that drives the position / orientation admittance (the estimate, or its
  limited version) from onset + 1 s to the end of the window (so ``force_window_max_torque_input_Nm`` and
  ``torque_window_max_force_input_N`` measure the decoupling); ``<w>_displacement_along_force_m`` and
  ``<w>_displacement_force_cosine``: the vehicle's displacement over the window projected on the window's
  mean applied force (W) and the cosine of their angle; ``<w>_outside_bounds_s``: time in the window
  with a requested rotor command outside the real rotors' bounds, ``<w>_outside_bounds_last_s``: the last
  such time after the onset (0 if none);
* ``max_position_error_m``, ``max_orientation_error_rad``, ``rms_...`` over the whole run after the
  first second, ``saturated_fraction`` (samples where the allocation saturated); ``rotor_command_min``,
  ``rotor_command_max_over_u_max`` and ``outside_physical_bounds_fraction`` (fraction of samples with some
  u < 0 or u > u_max of the real rotors, whatever bounds are flown: see ``Preset.lift_rotor_bounds``)
  of the rotor commands the controller *requests* (``A^+ w_cmd``, before the allocation saturates them);
  ``flown_rotor_command_min``, ``flown_rotor_command_max_over_u_max``: the same for the commands sent to the
  rotors; ``max_position_error_within_bounds_m``, ``max_orientation_error_within_bounds_rad``: the
  tracking errors over the samples after the first second with no request outside the bounds in the
  previous 0.5 s; ``chattering_index`` [1/s]: total variation per second of the commanded wrench (every
  T_e, after the first second), each component divided by its range over the real rotors' box
  (:func:`chattering_index`);
* :class:`ComparisonAnalysis`: every metric above prefixed with the vehicle's name (``hexarotor_`` /
  ``quadrotor_``; the quadrotor's orientation error is against its reference roll = pitch = 0, i.e. its
  tilt), and ``<vehicle>_max_roll_change_rad``,
  ``<vehicle>_max_pitch_change_rad``, ``<vehicle>_max_tilt_change_rad`` -- max over the interaction
  windows and the 5 s after them of |roll - roll(t_on)|, |pitch - pitch(t_on)| and the larger of the two;
* :class:`AstcVsStcAnalysis`: the loop metrics of the ASTC run and of the STC run suffixed ``_astc`` / ``_stc``,
  and ``stc_alpha_<k>`` (k = 0..5: x, y, z, then the body axes), the STC's fixed gains;
* ``real_time_factor`` (``_astc`` / ``_stc`` for :class:`AstcVsStcAnalysis`).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hri.analysis.feedback_linearization import orientation_errors
from drake_hri.analysis.series import RunData, require
from drake_hri.control.allocation import RotorAllocation
from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY
from drake_hri.viz import figure, plot_series

#: A window's checks that wait for the observer's convergence start this long after its onset [s].
CONVERGENCE_S = 1.0

# --------------------------------------------------------------------------------------------------
# Metrics of one vehicle
# --------------------------------------------------------------------------------------------------
def applied_wrench_B(logs) -> np.ndarray:
    """(N, 6) applied interaction wrench [f_B; tau_B] from the logged [f_W; tau_B] and the attitude."""
    x = logs["x"].values
    w = logs["disturbance_true"].values
    out = w.copy()
    for k in range(len(x)):
        out[k, :3] = RollPitchYaw(x[k, RPY]).ToRotationMatrix().inverse().multiply(w[k, :3])
    return out


def window_names(steps) -> typing.List[str]:
    """``force`` / ``torque`` / ``both`` per step (by which parts are non-zero), suffixed when repeated."""
    names = []
    for s in steps:
        f, tau = np.any(np.asarray(s.force_N) != 0), np.any(np.asarray(s.torque_Nm) != 0)
        base = "both" if f and tau else ("force" if f else "torque")
        n = sum(1 for m in names if m.split("_")[0] == base)
        names.append(base if n == 0 else f"{base}_{n + 1}")
    return names


def tracking_errors(logs):
    """(|p - p_a| (N,), angle of R_a^T R (N,)) from one vehicle's logs."""
    x = logs["x"].values
    p_a = logs["position_reference"].values[:, :3]
    rpy_a = logs["attitude_reference"].values[:, :3]
    return np.linalg.norm(x[:, P_W] - p_a, axis=1), orientation_errors(x[:, RPY], rpy_a)


def requested_rotor_commands(wrench_cmd, params: MultirotorParams) -> np.ndarray:
    """(N, n) rotor commands the controller asks for, ``A^+ w`` before the allocation clips them."""
    allocation = RotorAllocation(params)
    return np.array([allocation.unclipped_command(w) for w in np.asarray(wrench_cmd, dtype=float)])


def wrench_ranges(params: MultirotorParams, rows: slice) -> np.ndarray:
    """Range (max - min) of each body-wrench component over the rotor box ``Jbar [u_min, u_max]^n``:
    ``sum_i |Jbar_ci| (u_max_i - u_min_i)`` (each component is linear in u, extreme at a corner)."""
    return np.abs(allocation_matrix(params)[rows]) @ (params.u_max - params.u_min)


def chattering_index(t, wrench_cmd, ranges, t0: float, t1: float) -> float:
    """Total variation per second over [t0, t1] of the commanded wrench, each component divided by its
    range over the real rotors' box (:func:`wrench_ranges`) and summed [1/s] (chapter 4's index, with
    the six wrench components of a fully actuated vehicle)."""
    inside = (t >= t0) & (t <= t1)
    w, tw = np.asarray(wrench_cmd)[inside], np.asarray(t)[inside]
    tv = np.sum(np.abs(np.diff(w, axis=0)), axis=0)
    return float(np.sum(tv / ranges) / (tw[-1] - tw[0]))


def settled_mask(t, outside, hold_s: float) -> np.ndarray:
    """True at the samples with no request outside the bounds in the last ``hold_s`` seconds (inclusive)."""
    t_out = np.asarray(t)[outside]
    if len(t_out) == 0:
        return np.ones(len(t), dtype=bool)
    k = np.searchsorted(t_out, t, side="right") - 1     # last outside sample at or before each t
    last = np.where(k >= 0, t_out[np.maximum(k, 0)], -np.inf)
    return np.asarray(t) - last > hold_s


def window_input_peaks(t, force_input, torque_input, t_on: float, t_off: float) -> typing.Tuple[float, float]:
    """(max |force input| [N], max |torque input| [N m]) of the admittances over [t_on + 1 s, t_off), after
    the observer's 1 s convergence (nan if the window is shorter; torque nan without orientation)."""
    late = (t >= t_on + CONVERGENCE_S) & (t < t_off)
    if not np.any(late):
        return math.nan, math.nan
    force = float(np.linalg.norm(force_input[late], axis=1).max())
    torque = math.nan if torque_input is None else float(np.linalg.norm(torque_input[late], axis=1).max())
    return force, torque


def displacement_along_force(t, p_W, force_W, t_on: float, t_off: float) -> typing.Tuple[float, float]:
    """(displacement p(t_off) - p(t_on) projected on the window's mean applied force direction [m], cosine
    of the angle between the two) (nan if no force is applied)."""
    inside = (t >= t_on) & (t < t_off)
    direction = np.mean(force_W[inside], axis=0)
    if not np.any(inside) or np.linalg.norm(direction) == 0.0:
        return math.nan, math.nan
    k_on = int(np.argmax(t >= t_on))
    k_off = int(np.argmax(t >= t_off)) if t[-1] >= t_off else len(t) - 1
    d = p_W[k_off] - p_W[k_on]
    unit = direction / np.linalg.norm(direction)
    along = float(d @ unit)
    return along, along / float(np.linalg.norm(d))



def loop_metrics(logs, steps, params: MultirotorParams, physical: MultirotorParams) -> dict:
    """The metrics of one vehicle (module docstring) from its logs (by signal name), its interaction steps,
    the vehicle flown (``params``, rotor bounds as flown) and the real one (``physical``). A controller that
    commands six wrench components is fully actuated (its torque input and estimated torque are checked);
    the chapter-4 ASTC commands [thrust, tau_B]."""
    fully_actuated = logs["wrench_cmd"].values.shape[1] == 6
    t = logs["x"].t
    m = {}
    est = logs["wrench_ext_B"].values
    applied = applied_wrench_B(logs)
    e_p, e_R = tracking_errors(logs)
    dev_p = logs["position_deviation"].values[:, :3]
    dev_theta = logs["attitude_reference"].values[:, :3] - logs["desired_attitude"].values[:, :3]
    after = t >= CONVERGENCE_S
    m["max_position_error_m"] = float(e_p[after].max())
    m["max_orientation_error_rad"] = float(e_R[after].max())
    m["rms_position_error_m"] = float(np.sqrt(np.mean(e_p[after] ** 2)))
    m["rms_orientation_error_rad"] = float(np.sqrt(np.mean(e_R[after] ** 2)))
    m["saturated_fraction"] = float(np.mean(np.any(logs["saturation"].values != 0, axis=1)))
    u = requested_rotor_commands(logs["wrench_cmd"].values, params)
    u_phys = float(np.min(physical.u_max))
    m["rotor_command_min"] = float(u.min())
    m["rotor_command_max_over_u_max"] = float(u.max() / u_phys)
    outside = np.any((u < 0) | (u > u_phys), axis=1)
    m["outside_physical_bounds_fraction"] = float(np.mean(outside))
    settled = after & settled_mask(t, outside, 0.5)
    m["max_position_error_within_bounds_m"] = float(e_p[settled].max()) if np.any(settled) else math.nan
    m["max_orientation_error_within_bounds_rad"] = float(e_R[settled].max()) if np.any(settled) else math.nan
    flown_u = logs["rotor_command"].values
    m["flown_rotor_command_min"] = float(flown_u.min())
    m["flown_rotor_command_max_over_u_max"] = float(flown_u.max() / u_phys)
    fast = logs["wrench_cmd_fast"]
    m["chattering_index"] = chattering_index(
        fast.t, fast.values, wrench_ranges(physical, slice(0, 6) if fully_actuated else slice(2, 6)),
        CONVERGENCE_S, t[-1])
    force_input = logs["force_input"].values
    # no orientation admittance (nothing reads tau_ext_B): its input metrics are NaN, as for a quadrotor
    torque_input = logs["torque_input"].values if fully_actuated and "torque_input" in logs else None
    p_W = logs["x"].values[:, P_W]
    applied_W = logs["disturbance_true"].values
    for wname, s in zip(window_names(steps), steps):
        t_on, t_off = s.t_start_s, min(s.t_end_s, t[-1])
        inside = (t >= t_on) & (t < t_off)
        if not np.any(inside):
            continue
        k_on = int(np.argmax(t >= t_on))
        k_off = int(np.argmax(t >= t_off)) if t[-1] >= t_off else len(t) - 1
        m[f"{wname}_delta_p_ref_m"] = float(np.linalg.norm(dev_p[k_off] - dev_p[k_on]))
        m[f"{wname}_delta_theta_ref_rad"] = float(np.linalg.norm(dev_theta[k_off] - dev_theta[k_on]))
        m[f"{wname}_max_position_error_m"] = float(e_p[inside].max())
        m[f"{wname}_max_orientation_error_rad"] = float(e_R[inside].max())
        late = inside & (t >= t_on + CONVERGENCE_S)
        if np.any(late):
            m[f"{wname}_max_position_error_after_1s_m"] = float(e_p[late].max())
            m[f"{wname}_max_orientation_error_after_1s_rad"] = float(e_R[late].max())
        dt = float(np.median(np.diff(t)))
        m[f"{wname}_outside_bounds_s"] = float(np.count_nonzero(outside & inside) * dt)
        m[f"{wname}_outside_bounds_last_s"] = (float(t[outside & inside][-1] - t_on)
                                               if np.any(outside & inside) else 0.0)
        f_peak, tau_peak = window_input_peaks(t, force_input, torque_input, t_on, t_off)
        if math.isfinite(f_peak):
            m[f"{wname}_window_max_force_input_N"] = f_peak
        if math.isfinite(tau_peak):
            m[f"{wname}_window_max_torque_input_Nm"] = tau_peak
        along, cosine = displacement_along_force(t, p_W, applied_W[:, :3], t_on, t_off)
        if math.isfinite(along):
            m[f"{wname}_displacement_along_force_m"] = along
            m[f"{wname}_displacement_force_cosine"] = cosine
        # Estimate vs applied: components the step applies (in B; its B-frame steps are constant in B).
        ref = applied[inside]
        cols = [c for c in range(6) if np.max(np.abs(ref[:, c])) > 0]
        if not fully_actuated:
            cols = [c for c in cols if c < 3]
        if not cols:
            continue
        ratio = est[inside][:, cols] / ref[:, cols]
        reached = np.all(ratio >= 0.95, axis=1)
        m[f"{wname}_estimate_t95_s"] = float(t[inside][np.argmax(reached)] - t_on) if reached.any() else math.inf
        late = t[inside] >= t_on + CONVERGENCE_S
        if not np.any(late):
            continue
        norm = np.linalg.norm(ref[late][:, cols], axis=1)
        err = np.linalg.norm(est[inside][late][:, cols] - ref[late][:, cols], axis=1)
        m[f"{wname}_estimate_rel_error_after_1s"] = float(np.max(err / norm))
    return m


# --------------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------------
def reference_figure(logs, title: str):
    """Fig. 6.5: admittance reference position, orientation and their first two derivatives."""
    t = logs["x"].t
    p = logs["position_reference"].values
    a = logs["attitude_reference"].values
    fig, axes = figure(3, 2, title=title, width=12)
    for row, (k, unit) in enumerate(((0, "m"), (3, "m/s"), (6, "m/s^2"))):
        plot_series(axes[row, 0], t, p[:, k:k + 3], labels=["x_a", "y_a", "z_a"],
                    ylabel=["p_a", "p_a'", "p_a''"][row] + f" [{unit}]")
    for row, (k, unit) in enumerate(((0, "rad"), (3, "rad/s"), (6, "rad/s^2"))):
        plot_series(axes[row, 1], t, a[:, k:k + 3], labels=["phi_a", "theta_a", "psi_a"],
                    ylabel=["Theta_a", "Theta_a'", "Theta_a''"][row] + f" [{unit}]")
    return fig


def response_figure(logs, title: str):
    """Fig. 6.6: position, orientation, tracking errors, applied (dashed) and estimated wrench (B)."""
    t = logs["x"].t
    x = logs["x"].values
    p_a = logs["position_reference"].values[:, :3]
    rpy_a = logs["attitude_reference"].values[:, :3]
    est = logs["wrench_ext_B"].values
    applied = applied_wrench_B(logs)
    fig, axes = figure(3, 2, title=title, width=12)
    plot_series(axes[0, 0], t, x[:, P_W], labels=["x", "y", "z"], ylabel="p [m]")
    plot_series(axes[0, 1], t, x[:, RPY], labels=["roll", "pitch", "yaw"], ylabel="Theta [rad]")
    plot_series(axes[1, 0], t, x[:, P_W] - p_a, labels=["e_x", "e_y", "e_z"], ylabel="e_p [m]")
    plot_series(axes[1, 1], t, x[:, RPY] - rpy_a, labels=["e_phi", "e_theta", "e_psi"], ylabel="e_Theta [rad]")
    plot_series(axes[2, 0], t, est[:, :3], labels=["f_x est", "f_y est", "f_z est"], ylabel="F_int (B) [N]")
    plot_series(axes[2, 0], t, applied[:, :3], labels=["f_x", "f_y", "f_z"], ylabel="F_int (B) [N]",
                styles=["--"] * 3)
    plot_series(axes[2, 1], t, est[:, 3:], labels=["tau_x est", "tau_y est", "tau_z est"],
                ylabel="tau_int (B) [N m]")
    plot_series(axes[2, 1], t, applied[:, 3:], labels=["tau_x", "tau_y", "tau_z"], ylabel="tau_int (B) [N m]",
                styles=["--"] * 3)
    return fig


def comparison_figure(runs: dict, title: str):
    """Fig. 6.7: position and orientation of each vehicle (``runs``: name -> its logs) under the same force."""
    fig, axes = figure(len(runs), 2, title=title, width=12)
    for row, (name, logs) in enumerate(runs.items()):
        t = logs["x"].t
        x = logs["x"].values
        plot_series(axes[row, 0], t, x[:, P_W], labels=["x", "y", "z"], ylabel=f"{name} p [m]")
        plot_series(axes[row, 1], t, x[:, RPY], labels=["roll", "pitch", "yaw"], ylabel=f"{name} Theta [rad]")
    # One attitude scale for all vehicles, so that a still attitude looks still (as in Fig. 6.7).
    low = min(ax.get_ylim()[0] for ax in axes[:, 1])
    high = max(ax.get_ylim()[1] for ax in axes[:, 1])
    for ax in axes[:, 1]:
        ax.set_ylim(low, high)
    return fig



def tilt_changes(logs, t_on: float, t_until: float) -> typing.Tuple[float, float]:
    """(max |roll - roll(t_on)|, max |pitch - pitch(t_on)|) over [t_on, t_until] [rad]."""
    t = logs["x"].t
    rpy = logs["x"].values[:, RPY]
    k_on = int(np.argmax(t >= t_on))
    win = (t >= t_on) & (t <= t_until)
    if not np.any(win):
        return math.nan, math.nan
    d = np.abs(rpy[win] - rpy[k_on])
    return float(d[:, 0].max()), float(d[:, 1].max())



# --------------------------------------------------------------------------------------------------
# The analyses
# --------------------------------------------------------------------------------------------------
#: What :func:`loop_metrics` reads sample by sample (``require``'s ``sampled_together``).
_SAMPLED_TOGETHER = ("x", "position_reference", "attitude_reference", "desired_attitude", "disturbance_true",
                     "wrench_cmd", "wrench_ext_B")


def _check_loops(analysis: str, scenario, count: str, sampled_together=_SAMPLED_TOGETHER) -> None:
    """ValueError unless the scenario has ``count`` (``one`` / ``several``) vehicles, each with an observer,
    a position admittance and interaction steps, logs ``wrench_cmd`` at the controller period, keeps
    ``sampled_together`` at the log period and lasts longer than the observer's convergence
    (``CONVERGENCE_S``)."""
    require(scenario, f"!{analysis}", sampled_together=sampled_together)
    if not scenario.duration_s > CONVERGENCE_S:
        raise ValueError(f"duration_s: {scenario.duration_s!r}; !{analysis} reads the run after the observer's "
                         f"convergence, {CONVERGENCE_S} s, so duration_s must be > {CONVERGENCE_S}")
    n = len(scenario.vehicles)
    if (count == "one" and n != 1) or (count == "several" and n < 2):
        needed = "exactly one vehicle" if count == "one" else "two or more vehicles"
        raise ValueError(f"analysis: !{analysis} needs {needed}; the scenario has {n} "
                         f"({', '.join(scenario.vehicles) or 'none'})")
    for name, loop in scenario.vehicles.items():
        for part in ("observer", "admittance"):
            if getattr(loop, part) is None:
                raise ValueError(f"vehicles.{name}.{part}: !{analysis} needs one (it compares the admittance "
                                 "reference with the observer's estimate)")
        if not loop.wrench_steps():
            raise ValueError(f"vehicles.{name}.disturbances: !{analysis} needs at least one !WrenchStep "
                             "(its interaction windows)")
    if "wrench_cmd" not in scenario.fast_logs:
        raise ValueError(f"fast_logs = {scenario.fast_logs!r}: !{analysis} needs wrench_cmd in it (the chattering "
                         "index reads the commands at every controller sample)")


def _vehicle_metrics(run: RunData, name: str) -> dict:
    loop = run.loops[name]
    return loop_metrics(run.vehicle_logs(name), loop.config.wrench_steps(), loop.params, loop.physical_params)


@dataclasses.dataclass
class InteractionAnalysis:
    """Sec 6.4.1 on one vehicle: the loop metrics of the module docstring, unprefixed; Figs. 6.5, 6.6."""

    def validate(self, scenario) -> None:
        _check_loops("InteractionAnalysis", scenario, "one")

    def evaluate(self, run: RunData) -> dict:
        (name,) = run.loops
        return _vehicle_metrics(run, name)

    def figures(self, run: RunData) -> dict:
        (name,) = run.loops
        logs = run.vehicle_logs(name)
        return {
            "fig_6_5_admittance_reference": reference_figure(logs, "Fig. 6.5: admittance reference (6.15), (6.16)"),
            "fig_6_6_response": response_figure(
                logs, "Fig. 6.6: pose, tracking errors, applied (dashed) / estimated wrench"),
        }


@dataclasses.dataclass
class ComparisonAnalysis:
    """Sec 6.4.2: the loop metrics of every vehicle prefixed ``<vehicle>_``, and each vehicle's roll, pitch and
    tilt changes over the interaction windows and ``after_s`` after them (module docstring); Fig. 6.7.

    Args:
        after_s: how long after the last window the attitude changes are still counted [s].
    """

    after_s: float = 5.0

    def validate(self, scenario) -> None:
        _check_loops("ComparisonAnalysis", scenario, "several",
                     _SAMPLED_TOGETHER + ("attitude_deviation", "torque_input", "u_ff"))
        if not (math.isfinite(self.after_s) and self.after_s >= 0):
            raise ValueError(f"analysis.after_s: {self.after_s!r}; must be a finite number >= 0")

    def evaluate(self, run: RunData) -> dict:
        metrics = {}
        for name, loop in run.loops.items():
            steps = loop.config.wrench_steps()
            t_on = min(s.t_start_s for s in steps)
            t_until = min(max(s.t_end_s for s in steps) + self.after_s, run.scenario.duration_s)
            metrics.update({f"{name}_{k}": v for k, v in _vehicle_metrics(run, name).items()})
            roll, pitch = tilt_changes(run.vehicle_logs(name), t_on, t_until)
            metrics[f"{name}_max_roll_change_rad"] = roll
            metrics[f"{name}_max_pitch_change_rad"] = pitch
            metrics[f"{name}_max_tilt_change_rad"] = max(roll, pitch)
        return metrics

    def figures(self, run: RunData) -> dict:
        runs = {name: run.vehicle_logs(name) for name in run.loops}
        names = " vs ".join(runs)
        return {"fig_6_7_comparison": comparison_figure(runs, f"Fig. 6.7: {names}, same interaction force")}


@dataclasses.dataclass
class AstcVsStcAnalysis:
    """Sec 6.4.1's chattering: the run's loop metrics suffixed ``_astc``, then those of a second run suffixed
    ``_stc``, and ``stc_alpha_<k>`` (k = 0..5), the STC's fixed gains.

    The STC's gains are the ASTC run's peak alpha per channel (max over every controller sample, read from the
    ``alpha_fast`` log), so the two cannot share one diagram: ``evaluate`` builds the STC variant of the
    scenario (the same loop with ``!FullyActuatedStc {params, alpha}``: the same surfaces with adaptation off)
    and simulates it with :func:`drake_hri.scenarios.run_scenario` before it returns. The result's logs and
    figures are the ASTC run's.
    """

    def validate(self, scenario) -> None:
        from drake_hri.station import config as cfg
        _check_loops("AstcVsStcAnalysis", scenario, "one")
        (name, loop), = scenario.vehicles.items()
        if type(loop.controller) is not cfg.FullyActuatedAstc:
            raise ValueError(f"vehicles.{name}.controller: !AstcVsStcAnalysis needs !FullyActuatedAstc, not "
                             f"!{type(loop.controller).__name__}")
        if "alpha" not in scenario.fast_logs:
            raise ValueError(f"fast_logs = {scenario.fast_logs!r}: !AstcVsStcAnalysis needs alpha in it (the "
                             "STC's gains are the ASTC's peak alpha over every controller sample)")

    def stc_scenario(self, run: RunData):
        """The scenario of the STC run: the ASTC run's with the fixed gains of its peak alpha."""
        from drake_hri.station import config as cfg
        (name, loop), = run.loops.items()
        peak = run.logs[f"{name}/alpha_fast"].values.max(axis=0)
        stc = cfg.FullyActuatedStc(params=loop.config.controller.params, alpha=[float(a) for a in peak])
        return dataclasses.replace(run.scenario, vehicles={name: dataclasses.replace(loop.config, controller=stc)},
                                   analysis=InteractionAnalysis())

    def evaluate(self, run: RunData) -> dict:
        from drake_hri.scenarios import run_scenario
        (name,) = run.loops
        stc_scenario = self.stc_scenario(run)
        stc = run_scenario(stc_scenario, name=f"{name} stc", progress=run.progress, figures=False)
        if stc.error:
            raise RuntimeError(f"the STC run of !AstcVsStcAnalysis failed: {stc.error}")
        astc = dict(_vehicle_metrics(run, name), real_time_factor=run.real_time_factor)
        metrics = {f"{k}_astc": v for k, v in astc.items()}
        metrics.update({f"{k}_stc": v for k, v in stc.metrics.items()})
        alpha = stc_scenario.vehicles[name].controller.alpha
        metrics.update({f"stc_alpha_{k}": a for k, a in enumerate(alpha)})
        return metrics

    def figures(self, run: RunData) -> dict:
        return InteractionAnalysis().figures(run)
