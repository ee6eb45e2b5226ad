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
        """Linear interpolation of every column at time ``t``."""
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
    """

    scenario: typing.Any
    loops: typing.Dict[str, typing.Any]
    logs: typing.Dict[str, TimeSeries]
    real_time_factor: float = float("nan")

    def vehicle_logs(self, name: str) -> typing.Dict[str, TimeSeries]:
        """The logs of one vehicle, by signal name."""
        prefix = f"{name}/"
        return {k[len(prefix):]: v for k, v in self.logs.items() if k.startswith(prefix)}
