"""Logged signals and what an analysis reads: the run's logs and each vehicle loop's handles."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np


@dataclasses.dataclass
class TimeSeries:
    """A logged signal: ``values[k]`` at time ``t[k]`` (N x m), with per-column labels and a unit."""

    t: np.ndarray
    values: np.ndarray
    labels: typing.Tuple[str, ...]
    unit: str

    def at(self, t: float) -> np.ndarray:
        """Linear interpolation of every column at time ``t``; before the first sample or after the last, that
        sample's values (``np.interp`` holds the ends: a run's end time reads its last sample)."""
        return np.array([np.interp(t, self.t, self.values[:, k]) for k in range(self.values.shape[1])])

    def window(self, t0: float, t1: float) -> "TimeSeries":
        """The samples with t0 <= t <= t1."""
        mask = (self.t >= t0) & (self.t <= t1)
        return TimeSeries(self.t[mask], self.values[mask], self.labels, self.unit)


@dataclasses.dataclass
class RunData:
    """What an analysis reads.

    Attributes:
        scenario: the :class:`~drake_hri.station.Scenario` that ran.
        loops: each vehicle's :class:`~drake_hri.station.VehicleLoop` (params, reference, config), by name.
        logs: ``<vehicle>/<signal>`` -> :class:`TimeSeries`.
        real_time_factor: simulated over wall-clock time of the run.
        progress: the run's progress setting (``Simulate``'s), for an analysis that simulates again.
    """

    scenario: typing.Any
    loops: typing.Dict[str, typing.Any]
    logs: typing.Dict[str, TimeSeries]
    real_time_factor: float = float("nan")
    progress: typing.Optional[bool] = None
    _derived: typing.Dict[typing.Any, typing.Any] = dataclasses.field(default_factory=dict, repr=False,
                                                                      compare=False)

    def derived(self, key, compute: typing.Callable[[], typing.Any]):
        """``compute()``, computed once per run and ``key``: what both an analysis' ``evaluate`` and its
        ``figures`` read (an optimisation, a conversion of every sample)."""
        if key not in self._derived:
            self._derived[key] = compute()
        return self._derived[key]

    def vehicle_logs(self, name: str) -> typing.Dict[str, TimeSeries]:
        """The logs of one vehicle, by signal name."""
        prefix = f"{name}/"
        return {k[len(prefix):]: v for k, v in self.logs.items() if k.startswith(prefix)}


#: How the thesis states a value: equal to it, about it (its "~", "approx."), below or above it (a bound).
THESIS_RELATIONS = ("=", "≈", "<", ">")


@dataclasses.dataclass(frozen=True)
class ThesisValue:
    """A metric's value as the thesis prints it: ``relation value`` in the metric's unit, and where.

    An analysis keeps them beside its metrics' definitions, as a class attribute ``THESIS_VALUES``:
    thesis section (a scenario's ``thesis``) -> metric name -> ThesisValue, only for values the thesis
    prints (no estimate read off a plot). :func:`thesis_values` looks them up.

    Args:
        value: the printed value, converted to the metric's unit.
        reference: where it is printed (section, figure or table) and how, e.g. ``"sec 2.5.1, Fig. 2.4(d)"``.
        relation: one of :data:`THESIS_RELATIONS`.
    """

    value: float
    reference: str
    relation: str = "="

    def __post_init__(self):
        if self.relation not in THESIS_RELATIONS:
            raise ValueError(f"ThesisValue.relation = {self.relation!r}: must be one of {THESIS_RELATIONS}")
        if not self.reference:
            raise ValueError("ThesisValue.reference = '': say where the thesis prints the value")

    def __str__(self) -> str:
        return f"{'' if self.relation == '=' else self.relation + ' '}{self.value:.6g} ({self.reference})"


def thesis_values(analysis, section: str) -> typing.Dict[str, ThesisValue]:
    """The values the thesis prints for ``analysis``' metrics in the experiment of thesis ``section``
    (metric name -> :class:`ThesisValue`; empty for an analysis or section without any)."""
    return dict(getattr(type(analysis), "THESIS_VALUES", {}).get(section, {}))


def require(scenario, analysis: str, *, one_vehicle: bool = False, parts: typing.Sequence[str] = (),
            first_only: bool = False, closed_loop: bool = False, controller=None, pushes: bool = False,
            sampled_together: typing.Collection[str] = ()) -> None:
    """ValueError naming the field unless ``scenario`` has what ``analysis`` (its tag) reads, checked before
    anything is simulated: exactly one vehicle (``one_vehicle``); on every vehicle (the first one alone with
    ``first_only``) each of ``parts``, fields of its loop that must be set (``observer``, ``ring``,
    ``splitter``, ``admittance``), a controller that follows a reference (``closed_loop``: not
    !HoverCommand) or of the class ``controller`` (or a subclass), and a !Push (``pushes``); and no
    ``log_periods_s`` entry that moves one of the signals it reads sample by sample with the others
    (``sampled_together``) off their common period."""
    from drake_hri.station import config as cfg
    for signal, period in scenario.log_periods_s.items():
        if signal in sampled_together and period != scenario.log_period_s:
            raise ValueError(f"log_periods_s.{signal}: {period!r}; {analysis} reads {signal} sample by sample "
                             f"with the other signals, at log_period_s = {scenario.log_period_s!r} s (a faster "
                             "copy of a signal is what fast_logs gives, as <signal>_fast)")
    names = list(scenario.vehicles)
    if one_vehicle and len(names) != 1:
        raise ValueError(f"analysis: {analysis} needs exactly one vehicle; the scenario has {len(names)} "
                         f"({', '.join(names) or 'none'})")
    for name in names[:1] if first_only else names:
        loop = scenario.vehicles[name]
        for part in parts:
            if getattr(loop, part) is None:
                raise ValueError(f"vehicles.{name}.{part}: {analysis} reads it; the loop has none")
        if (closed_loop and isinstance(loop.controller, cfg.HoverCommand)) or (
                controller is not None and not isinstance(loop.controller, controller)):
            wanted = "a controller that follows the reference" if controller is None else f"!{controller.__name__}"
            raise ValueError(f"vehicles.{name}.controller: {analysis} reads {wanted}, not "
                             f"!{type(loop.controller).__name__}")
        if pushes and not loop.pushes():
            raise ValueError(f"vehicles.{name}.disturbances: {analysis} reads the run around each !Push; the loop "
                             "has none")
