"""Chapter 5: tracking of the fully actuated tilted-propeller hexarotor (sec 5.5, 5.7).

The scenarios (``scenarios/ch5.yaml``) fly one :class:`~drake_hri.station.config.TiltedHexarotor` (vehicle
``hexarotor``) under :class:`~drake_hri.control.feedback_linearization.FeedbackLinearizationController`
(5.17)-(5.23) and :class:`~drake_hri.control.allocation.RotorAllocation`, with scheduled external wrenches
and, for the sec 5.7 prototype runs, a noisy sampled state::

    reference ──► FeedbackLinearizationController ──wrench_cmd──► RotorAllocation ──u──► plant ──► x
                      ▲ x (or its noisy sample)                                           ▲ wrench steps
                      └────────────────────────────────────────────────────────────────────┘

Metrics of :class:`TrackingAnalysis` (errors of the logged plant state against the loop's reference,
evaluated at the log times):

* ``max_position_error_m``, ``max_orientation_error_rad`` (rotation angle of R_d^T R), their ``_free``
  versions before the first wrench step starts (the whole run without steps), ``rms_...``;
  ``final_position_error_m`` / ``final_orientation_error_rad`` (max over the last second);
* ``rotor_command_min``, ``rotor_command_max``: u = omega^2 as commanded [(rad/s)^2];
  ``saturated_fraction``: fraction of samples where the allocation clipped some rotor;
  ``rotor_command_max_over_u_max`` and ``above_u_max_duration_s`` against the real vehicle's u_max;
* ``negative_command_min``, ``negative_command_rotor`` (1-based), ``negative_command_t_min_s``,
  ``negative_command_t_first_s``, ``negative_command_t_last_s``, ``negative_command_duration_s`` and
  ``negative_command_min_rotor<i>`` -- present only when some command was negative;
* ``alpha_rad``, ``beta_rad`` flown, ``thesis_alpha_rad``, ``thesis_beta_rad`` (the configured tilts);
  ``optimization_wall_time_s`` when the tilts were optimised.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hri.analysis.series import RunData, ThesisValue
from drake_hri.plant import P_W, RPY
from drake_hri.viz import figure, plot_series


# --------------------------------------------------------------------------------------------------
# Error measures
# --------------------------------------------------------------------------------------------------
def reference_samples(reference, t):
    """(p_d (N, 3), rpy_d ZYX (N, 3), defining Euler angles (N, 3)) of a reference at times t."""
    p = np.array([reference.position(tk)[0] for tk in t])
    att = np.array([reference.attitude(tk)[0] for tk in t])
    euler = np.array([reference.euler_angles(tk)[0] for tk in t])
    return p, att, euler


def orientation_errors(rpy, rpy_d) -> np.ndarray:
    """Rotation angle [rad] of R_d^T R per row, accurate for tiny angles (from |vee(skew)| and the trace)."""
    out = np.empty(len(rpy))
    for k, (a, b) in enumerate(zip(rpy, rpy_d)):
        M = RollPitchYaw(b).ToRotationMatrix().matrix().T @ RollPitchYaw(a).ToRotationMatrix().matrix()
        s = 0.5 * np.linalg.norm([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
        out[k] = math.atan2(s, 0.5 * (np.trace(M) - 1.0))
    return out


def euler_angles_in_order(rpy, order: str) -> np.ndarray:
    """Rows of ZYX rpy -> the angles of the same rotation in ``order`` ("ZYX" or "XYZ").

    ``R = Rx(a) Ry(b) Rz(c)`` iff ``R^T = Rz(-c) Ry(-b) Rx(-a)``, so XYZ angles are minus the RollPitchYaw
    of R^T.
    """
    if order == "ZYX":
        return np.asarray(rpy)
    if order != "XYZ":
        raise ValueError(f"order = {order!r}: 'ZYX' or 'XYZ'")
    return np.array([-RollPitchYaw(RollPitchYaw(r).ToRotationMatrix().inverse()).vector() for r in rpy])


@dataclasses.dataclass
class TrackingErrors:
    """Tracking errors of one run at the log times ``t``: ``position`` p - p_d (N, 3) [m], ``orientation``
    angle of R_d^T R (N,) [rad], ``reference_euler`` the reference's defining Euler angles (N, 3) [rad]."""

    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    reference_euler: np.ndarray


def tracking_errors(x, reference) -> TrackingErrors:
    """The errors of the logged state ``x`` (a :class:`~drake_hri.analysis.TimeSeries`) against
    ``reference``."""
    p_d, rpy_d, euler_d = reference_samples(reference, x.t)
    return TrackingErrors(t=x.t, position=x.values[:, P_W] - p_d,
                          orientation=orientation_errors(x.values[:, RPY], rpy_d), reference_euler=euler_d)


# --------------------------------------------------------------------------------------------------
# The analysis
# --------------------------------------------------------------------------------------------------
def _tilts(alpha_rad: float, beta_rad: float, reference: str) -> dict:
    """Thesis values of the flown and the configured tilts."""
    return {f"{prefix}{angle}_rad": ThesisValue(value, reference) for prefix in ("", "thesis_")
            for angle, value in (("alpha", alpha_rad), ("beta", beta_rad))}


@dataclasses.dataclass
class TrackingAnalysis:
    """Tracking errors, rotor commands and tilts of one feedback-linearised vehicle (module docstring).

    Args:
        vehicle: the loop to analyse.
        final_window_s: length of the window at the end of the run of the ``final_`` metrics [s] (> 0).
    """

    vehicle: str = "hexarotor"
    final_window_s: float = 1.0

    #: The tilts sec 5.5 / 5.7 fly (the flown ``alpha_rad`` and the configured ``thesis_alpha_rad`` alike)
    #: and the tracking errors the sec 5.7 experiments print.
    THESIS_VALUES: typing.ClassVar[dict] = {
        "5.5.1": _tilts(math.radians(13.6), math.radians(10.6), "sec 5.5.1: alpha'_h = 13.6 deg, beta'_h = 10.6 deg"),
        "5.5.2": _tilts(math.radians(26.5), math.radians(19.0), "sec 5.5.2: alpha'_h = 26.5 deg, beta'_h = 19 deg"),
        "5.7.1": {**_tilts(0.436332, 0.261799, "sec 5.7, table 5.2"),
                  "max_position_error_m": ThesisValue(
                      0.05, "sec 5.7.1, Fig. 5.12(e): less than 5 cm with roll and pitch at 12 deg", "<"),
                  "max_orientation_error_rad": ThesisValue(0.1, "sec 5.7.1, Fig. 5.12(f): jumps up to 0.1 rad", "≈")},
        "5.7.2": {**_tilts(0.436332, 0.261799, "sec 5.7, table 5.2"),
                  "max_position_error_m": ThesisValue(
                      0.15, "sec 5.7.2, Fig. 5.13(e): around 15 cm at t = 31 s after a 2 m waypoint", "≈"),
                  "max_orientation_error_rad": ThesisValue(0.1, "sec 5.7.2, Fig. 5.13(f): starts at 0.1 rad", "≈")},
    }

    def validate(self, scenario) -> None:
        """ValueError naming the setting if ``scenario`` cannot be analysed (checked before it is built)."""
        if self.vehicle not in scenario.vehicles:
            raise ValueError(f"analysis.vehicle = {self.vehicle!r}: no such vehicle; vehicles: "
                             f"{sorted(scenario.vehicles)}")
        if not self.final_window_s > 0:
            raise ValueError(f"analysis.final_window_s = {self.final_window_s!r}: must be > 0")

    def _loop(self, run: RunData):
        self.validate(run.scenario)
        return run.loops[self.vehicle]

    def evaluate(self, run: RunData) -> dict:
        loop = self._loop(run)
        spec = loop.config.vehicle
        m = {}
        if loop.tilt_optimization is not None:
            m["optimization_wall_time_s"] = loop.tilt_optimization.wall_time_s
        m["alpha_rad"] = abs(loop.params.rotors[0].alpha_rad)
        m["beta_rad"] = abs(loop.params.rotors[0].beta_rad)
        if hasattr(spec, "alpha_deg"):
            m["thesis_alpha_rad"] = math.radians(spec.alpha_deg)
            m["thesis_beta_rad"] = math.radians(spec.beta_deg)

        x = run.logs[f"{self.vehicle}/x"]
        t = x.t
        errors = tracking_errors(x, loop.reference)
        e_p = np.linalg.norm(errors.position, axis=1)
        e_R = errors.orientation
        free = t < min([s.t_start_s for s in loop.config.wrench_steps()], default=math.inf)
        last = t >= t[-1] - self.final_window_s
        m.update({
            "max_position_error_m": float(e_p.max()),
            "max_orientation_error_rad": float(e_R.max()),
            "max_position_error_m_free": float(e_p[free].max()),
            "max_orientation_error_rad_free": float(e_R[free].max()),
            "rms_position_error_m": float(np.sqrt(np.mean(e_p ** 2))),
            "rms_orientation_error_rad": float(np.sqrt(np.mean(e_R ** 2))),
            "final_position_error_m": float(e_p[last].max()),
            "final_orientation_error_rad": float(e_R[last].max()),
        })
        u = run.logs[f"{self.vehicle}/rotor_command"].values
        period = run.scenario.log_periods_s.get("rotor_command", run.scenario.log_period_s)
        m["rotor_command_min"] = float(u.min())
        m["rotor_command_max"] = float(u.max())
        m["saturated_fraction"] = float(np.mean(np.any(run.logs[f"{self.vehicle}/saturation"].values != 0,
                                                       axis=1)))
        u_max = float(np.min(loop.physical_params.u_max))
        m["rotor_command_max_over_u_max"] = float(u.max() / u_max)
        m["above_u_max_duration_s"] = float(np.sum(np.any(u > u_max, axis=1)) * period)
        negative = u < 0
        if np.any(negative):
            k, i = np.unravel_index(np.argmin(u), u.shape)
            times = t[np.any(negative, axis=1)]
            m["negative_command_min"] = float(u[k, i])
            m["negative_command_rotor"] = float(i + 1)
            m["negative_command_t_min_s"] = float(t[k])
            m["negative_command_t_first_s"] = float(times[0])
            m["negative_command_t_last_s"] = float(times[-1])
            m["negative_command_duration_s"] = float(np.sum(np.any(negative, axis=1)) * period)
            for r in np.flatnonzero(negative.any(axis=0)):
                m[f"negative_command_min_rotor{r + 1}"] = float(u[:, r].min())
        return m

    def figures(self, run: RunData) -> dict:
        loop = self._loop(run)
        logs = run.vehicle_logs(self.vehicle)
        x = logs["x"]
        t = x.t
        errors = tracking_errors(x, loop.reference)
        order = loop.reference.euler_order
        euler = euler_angles_in_order(x.values[:, RPY], order)
        fig, axes = figure(4, 1, title=f"{self.vehicle}: tracking (cf. Fig. 5.9 / 5.10 / 5.12 / 5.13)")
        plot_series(axes[0, 0], t, x.values[:, P_W], labels=["x", "y", "z"], ylabel="p [m]")
        plot_series(axes[0, 0], t, x.values[:, P_W] - errors.position, labels=["x_d", "y_d", "z_d"],
                    ylabel="p [m]", styles=["--"] * 3)
        plot_series(axes[1, 0], t, np.rad2deg(euler), labels=[f"roll ({order})", "pitch", "yaw"],
                    ylabel="angles [deg]")
        plot_series(axes[1, 0], t, np.rad2deg(errors.reference_euler), labels=["roll_d", "pitch_d", "yaw_d"],
                    ylabel="angles [deg]", styles=["--"] * 3)
        plot_series(axes[2, 0], t, errors.position, labels=["e_x", "e_y", "e_z"], ylabel="e_p [m]")
        plot_series(axes[3, 0], t, errors.orientation, labels=["angle(R_d^T R)"], ylabel="e_R [rad]")
        fig2, axes2 = figure(3, 1, title=f"{self.vehicle}: rotor commands and disturbance (cf. Fig. 5.14)")
        u = logs["rotor_command"]
        plot_series(axes2[0, 0], u.t, u.values, labels=list(u.labels), ylabel="u = omega^2 [(rad/s)^2]")
        axes2[0, 0].axhline(0.0, color="k", lw=0.8)
        w = logs["disturbance_true"]
        plot_series(axes2[1, 0], w.t, w.values[:, :3], labels=["f_x", "f_y", "f_z"], ylabel="f_ext (W) [N]")
        plot_series(axes2[2, 0], w.t, w.values[:, 3:], labels=["tau_x", "tau_y", "tau_z"],
                    ylabel="tau_ext (B) [N m]")
        return {f"{self.vehicle}_tracking": fig, f"{self.vehicle}_rotors": fig2}
