"""Chapter 5: the tilt-angle design study of sec 5.4.2 (no simulation; ``ch5_tilt_sweep``).

:class:`TiltDesignStudy` runs the optimisations of :mod:`drake_hri.design` on its vehicle:

* table 5.1: every symmetric sign pattern ranked by its least effort (5.26)-(5.29) on the sec 5.5.1
  reorientation: ``feasible_<pattern>`` (1/0) and, for the feasible ones, ``objective_<pattern>``
  (int ||u|| dt [(rad/s)^2 s]), ``alpha_star_rad_<pattern>``, ``beta_star_rad_<pattern>``;
  ``best_pattern_alternating`` (1 if configuration (b) is within 1 % of the best pattern),
  ``best_pattern_rank_alternating``; configuration (b) by SNOPT and by IPOPT: ``snopt_alpha_rad_551``,
  ``snopt_beta_rad_551``, ``ipopt_alpha_rad_551``, ``ipopt_beta_rad_551``; ``optimization_wall_time_s``
  (SNOPT, configuration (b));
* Fig. 5.7: the optimal configuration-(b) tilts for roll = pitch sinusoids of ``num_steps`` amplitudes from
  0 to ``max_amplitude_deg``: ``amplitude_rad_step<k>``, ``alpha_star_rad_step<k>``, ``beta_star_rad_step<k>``;
* Fig. 5.6 / 5.8: det Jbar and the objective over a ``resolution.grid_size`` squared tilt grid for the largest
  amplitude: ``min_abs_det_on_grid``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_hri import design
from drake_hri.analysis.series import RunData
from drake_hri.trajectories import WaypointReference


@dataclasses.dataclass
class _Study:
    """Everything the study computed (what the metrics and figures read)."""

    ranking: list
    ipopt_b: design.TiltOptimizationResult
    amplitudes: np.ndarray
    stars: np.ndarray
    grid: np.ndarray
    det: np.ndarray
    cond: np.ndarray
    objective: np.ndarray
    feasible: np.ndarray


@dataclasses.dataclass
class TiltDesignResolution:
    """How finely :class:`TiltDesignStudy` samples (numerics, not the thesis' set-up).

    Args:
        resolution: the sampling of the objectives and maps (:class:`TiltDesignResolution`).
    """

    sweep_samples: int = 41
    ranking_samples: int = 60
    grid_size: int = 41


@dataclasses.dataclass
class TiltDesignStudy:
    """The sec 5.4.2 design study (module docstring).

    Args:
        base: the vehicle, as ``TiltedHexarotor.base``: ``sec_5_5`` or ``table_5_2`` (the study chooses the
            tilts).
        max_amplitude_deg: largest roll = pitch amplitude of the Fig. 5.7 sweep [deg], in (0, 90).
        num_steps: number of amplitudes from 0 (>= 2).
        sinusoid_period_s: period of the roll/pitch sinusoid [s] (not given by the thesis; > 0).
        resolution: the sampling of the objectives and maps (:class:`TiltDesignResolution`).
    """

    base: str = "sec_5_5"
    max_amplitude_deg: float = 22.5
    num_steps: int = 6
    sinusoid_period_s: float = 5.0
    resolution: TiltDesignResolution = dataclasses.field(default_factory=TiltDesignResolution)

    def validate(self, scenario) -> None:
        """ValueError naming the setting if one is out of range (checked before the scenario is built; the
        study reads nothing of ``scenario``)."""
        from drake_hri.station.parts import TILTED_BASES  # here, not at the top: the station imports the analyses
        if self.base not in TILTED_BASES:
            raise ValueError(f"analysis.base = {self.base!r}: must be one of {list(TILTED_BASES)}")
        if not 0 < self.max_amplitude_deg < 90:
            raise ValueError(f"analysis.max_amplitude_deg = {self.max_amplitude_deg!r}: must lie in (0, 90)")
        if not self.sinusoid_period_s > 0:
            raise ValueError(f"analysis.sinusoid_period_s = {self.sinusoid_period_s!r}: must be > 0")
        if not self.num_steps >= 2:
            raise ValueError(f"analysis.num_steps = {self.num_steps!r}: must be >= 2")
        for name in ("sweep_samples", "ranking_samples", "grid_size"):
            if not getattr(self.resolution, name) >= 5:
                raise ValueError(f"analysis.resolution.{name} = {getattr(self.resolution, name)!r}: must be >= 5")

    def amplitudes_rad(self) -> np.ndarray:
        """Fig. 5.7: amplitudes 0 .. max in ``num_steps`` equal steps [rad]."""
        return np.linspace(0.0, math.radians(self.max_amplitude_deg), self.num_steps)

    def _study(self, run: RunData) -> _Study:
        """The study's optimisations; evaluate() and figures() read the same one, computed once per run."""
        self.validate(run.scenario)
        return run.derived("tilt_design_study", self._compute_study)

    def _compute_study(self) -> _Study:
        from drake_hri.station.config import TiltedHexarotor
        from drake_hri.station.parts import physical_params
        base = physical_params(TiltedHexarotor(base=self.base))
        pattern_b = design.SignPattern.configuration_b()
        reference = WaypointReference.thesis_sec_5_5_1()
        samples = design.required_wrenches(base, reference, np.linspace(0.0, reference.end_time,
                                                                        self.resolution.ranking_samples))
        ranking = design.rank_sign_patterns(base, samples)
        ipopt_b = design.optimize_tilts(base, samples, pattern_b, solver="ipopt")
        amplitudes = self.amplitudes_rad()
        t = np.linspace(0.0, self.sinusoid_period_s, self.resolution.sweep_samples)
        stars = []
        for A in amplitudes:
            ref = design.RollPitchSinusoidReference(float(A), self.sinusoid_period_s)
            r = design.optimize_tilts(base, design.required_wrenches(base, ref, t), pattern_b)
            stars.append((r.alpha_rad, r.beta_rad))
        last = design.required_wrenches(base, design.RollPitchSinusoidReference(float(amplitudes[-1]),
                                                                               self.sinusoid_period_s), t)
        grid = np.linspace(design.TILT_MARGIN_RAD, math.pi / 2 - design.TILT_MARGIN_RAD, self.resolution.grid_size)
        det, cond = design.determinant_map(base, pattern_b, grid, grid)
        objective, feasible = design.objective_landscape(base, last, pattern_b, grid, grid)
        return _Study(ranking=ranking, ipopt_b=ipopt_b, amplitudes=amplitudes, stars=np.array(stars), grid=grid,
                      det=det, cond=cond, objective=objective, feasible=feasible)

    def evaluate(self, run: RunData) -> dict:
        s = self._study(run)
        pattern_b = design.SignPattern.configuration_b()
        metrics = {}
        for r in s.ranking:
            metrics[f"feasible_{r.pattern.name}"] = float(r.feasible)
            if r.feasible:
                metrics[f"objective_{r.pattern.name}"] = r.objective
                metrics[f"alpha_star_rad_{r.pattern.name}"] = r.alpha_rad
                metrics[f"beta_star_rad_{r.pattern.name}"] = r.beta_rad
        best = next(r for r in s.ranking if r.feasible)
        result_b = next(r for r in s.ranking if r.pattern == pattern_b)
        metrics["best_pattern_alternating"] = float(result_b.feasible and result_b.objective <= 1.01 * best.objective)
        metrics["best_pattern_rank_alternating"] = float(s.ranking.index(result_b) + 1)
        metrics["snopt_alpha_rad_551"], metrics["snopt_beta_rad_551"] = result_b.alpha_rad, result_b.beta_rad
        metrics["ipopt_alpha_rad_551"], metrics["ipopt_beta_rad_551"] = s.ipopt_b.alpha_rad, s.ipopt_b.beta_rad
        metrics["optimization_wall_time_s"] = result_b.wall_time_s
        for k, (A, (alpha, beta)) in enumerate(zip(s.amplitudes, s.stars), start=1):
            metrics[f"alpha_star_rad_step{k}"] = float(alpha)
            metrics[f"beta_star_rad_step{k}"] = float(beta)
            metrics[f"amplitude_rad_step{k}"] = float(A)
        metrics["min_abs_det_on_grid"] = float(np.abs(s.det).min())
        return metrics

    def figures(self, run: RunData) -> dict:
        import matplotlib.pyplot as plt
        s = self._study(run)
        figs = {}
        deg = np.rad2deg(s.grid)
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        im = axes[0].contourf(deg, deg, s.det.T, 30, cmap="RdBu_r")
        axes[0].contour(deg, deg, s.det.T, levels=[0.0], colors="k")
        fig.colorbar(im, ax=axes[0], label="det Jbar")
        im = axes[1].contourf(deg, deg, np.log10(np.minimum(s.cond, 1e6)).T, 30)
        fig.colorbar(im, ax=axes[1], label="log10 cond(Jbar)")
        for ax, title in zip(axes, ("det Jbar (Fig. 5.6), configuration (b)", "condition number")):
            ax.set_xlabel("alpha_h [deg]")
            ax.set_ylabel("beta_h [deg]")
            ax.set_title(title)
            ax.plot([], [], "k-", label="det = 0")
            ax.legend(loc="upper right", fontsize="small")
        figs["fig_5_6_determinant"] = fig

        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        t = np.linspace(0, self.sinusoid_period_s, 200)
        for A in s.amplitudes:
            axes[0].plot(t, np.rad2deg(A * np.sin(2 * np.pi * t / self.sinusoid_period_s)),
                         label=f"{np.rad2deg(A):.1f} deg")
        axes[0].set_xlabel("time [s]")
        axes[0].set_ylabel("roll = pitch [deg]")
        axes[0].set_title("Fig. 5.7(a): desired roll and pitch")
        axes[0].legend(fontsize="small")
        axes[1].plot(np.rad2deg(s.amplitudes), s.stars[:, 0], "o-", label="alpha_h*")
        axes[1].plot(np.rad2deg(s.amplitudes), s.stars[:, 1], "s-", label="beta_h*")
        axes[1].set_xlabel("amplitude [deg]")
        axes[1].set_ylabel("optimal tilt [rad]")
        axes[1].set_title("Fig. 5.7(b): optimal tilts")
        axes[1].legend()
        figs["fig_5_7_sweep"] = fig

        fig, ax = plt.subplots(figsize=(6.5, 5))
        masked = np.where(s.feasible, np.log10(s.objective), np.nan)
        im = ax.contourf(deg, deg, masked.T, 40)
        fig.colorbar(im, ax=ax, label="log10 int ||u|| dt [(rad/s)^2 s] (white: some u < 0)")
        ax.plot(np.rad2deg(s.stars[-1, 0]), np.rad2deg(s.stars[-1, 1]), "o", mfc="none", mec="r", ms=12,
                label="optimum")
        ax.set_xlabel("alpha_h [deg]")
        ax.set_ylabel("beta_h [deg]")
        ax.set_title(f"Fig. 5.8: objective, amplitude {self.max_amplitude_deg} deg")
        ax.legend()
        figs["fig_5_8_landscape"] = fig

        fig, ax = plt.subplots(figsize=(9, 4))
        pattern_b = design.SignPattern.configuration_b()
        names = [r.pattern.name for r in s.ranking]
        values = [r.objective if r.feasible else np.nan for r in s.ranking]
        ax.bar(range(len(names)), values, color=["tab:red" if r.pattern == pattern_b else "tab:blue"
                                                 for r in s.ranking], label="feasible")
        for i, r in enumerate(s.ranking):
            if not r.feasible:
                ax.text(i, 0, "infeasible", rotation=90, ha="center", va="bottom", fontsize="small")
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, rotation=60, fontsize="small")
        ax.set_ylabel("min int ||u|| dt [(rad/s)^2 s]")
        ax.set_title("Table 5.1: sign patterns on the 5.5.1 trajectory (red: configuration (b))")
        ax.legend()
        figs["table_5_1_ranking"] = fig
        return figs
