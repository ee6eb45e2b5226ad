"""Scenario runner: thesis experiments as YAML-configured Drake diagrams.

A *scenario* is a named entry of a YAML file under ``scenarios/``::

    hover:                      # the scenario's name
      builder: hover            # a builder registered in a chapter module (drake_hri.scenarios.<module>)
      description: ...          # optional
      config:                   # the builder's config dataclass, read with yaml_load_typed
        duration_s: 10.0
        simulator_config: {integration_scheme: runge_kutta3, ...}   # Drake's SimulatorConfig

Several scenarios may share one file. ``run(name_or_path, out_dir=None, **overrides)`` builds, simulates
and returns a :class:`ScenarioResult` (``metrics``: dict of floats, ``logs``: named time series,
``figures``); with ``out_dir`` it also writes ``metrics.json``, one PNG per figure and ``replay.html`` (a
Meshcat recording exported with ``Meshcat.StaticHtml``).

Chapter modules register builders in a module-level ``BUILDERS`` dict of :class:`Builder`; the catalogue
is the union over ``_BUILDER_MODULES``.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import pathlib
import sys
import time
import typing

import numpy as np
from pydrake.common.yaml import yaml_load
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.primitives import LogVectorOutput

from drake_hri.params import load_dataclass

#: Chapter modules that define ``BUILDERS``.
_BUILDER_MODULES = ("hover", "ch2", "ch3", "ch4", "ch5", "ch6")

#: Where scenario YAML files live: $DRAKE_HRI_SCENARIO_PATH (os.pathsep-separated), then the repository's
#: scenarios/ folder.
_REPO_SCENARIOS = pathlib.Path(__file__).resolve().parents[2] / "scenarios"


# --------------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------------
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
        mask = (self.t >= t0) & (self.t <= t1)
        return TimeSeries(self.t[mask], self.values[mask], self.labels, self.unit)


@dataclasses.dataclass
class ScenarioResult:
    """What a scenario run returns."""

    name: str
    metrics: typing.Dict[str, float]
    logs: typing.Dict[str, TimeSeries]
    figures: typing.Dict[str, typing.Any] = dataclasses.field(default_factory=dict)
    meshcat: typing.Any = None


@dataclasses.dataclass(frozen=True)
class Builder:
    """A registered scenario builder: its config schema and the function that runs it.

    ``run(config, meshcat) -> ScenarioResult``; ``meshcat`` is a Meshcat instance to draw and record in, or
    None (no visualisation).
    """

    config_type: type
    run: typing.Callable
    description: str = ""


@dataclasses.dataclass(frozen=True)
class ScenarioEntry:
    name: str
    builder: str
    description: str
    path: typing.Optional[pathlib.Path]
    raw_config: typing.Any


# --------------------------------------------------------------------------------------------------
# Catalogue
# --------------------------------------------------------------------------------------------------
def builders() -> typing.Dict[str, Builder]:
    """All registered builders, by name."""
    result = {}
    for module in _BUILDER_MODULES:
        try:
            mod = importlib.import_module(f"drake_hri.scenarios.{module}")
        except ModuleNotFoundError as e:
            if e.name == f"drake_hri.scenarios.{module}":
                continue  # chapter not (yet) present
            raise
        result.update(getattr(mod, "BUILDERS", {}))
    return result


def scenario_dirs() -> typing.List[pathlib.Path]:
    dirs = [pathlib.Path(p) for p in os.environ.get("DRAKE_HRI_SCENARIO_PATH", "").split(os.pathsep) if p]
    return dirs + [_REPO_SCENARIOS]


def _entries_in(path: pathlib.Path) -> typing.List[ScenarioEntry]:
    data = yaml_load(filename=str(path))
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a scenario file maps scenario names to {{builder, config}}")
    entries = []
    for name, body in data.items():
        if not isinstance(body, dict) or "builder" not in body:
            raise ValueError(f"{path}: scenario '{name}' needs a 'builder' key")
        unknown = set(body) - {"builder", "description", "config"}
        if unknown:
            raise ValueError(f"{path}: scenario '{name}' has unknown keys {sorted(unknown)}; "
                             "allowed: builder, description, config")
        entries.append(ScenarioEntry(name=name, builder=body["builder"],
                                     description=body.get("description", ""), path=path,
                                     raw_config=body.get("config", {}) or {}))
    return entries


def catalog() -> typing.Dict[str, ScenarioEntry]:
    """Every scenario of every YAML file on the scenario path, by name (first found wins)."""
    result = {}
    for d in scenario_dirs():
        for path in sorted(d.glob("*.yaml")):
            for entry in _entries_in(path):
                result.setdefault(entry.name, entry)
    return result


def find(name_or_path: str) -> ScenarioEntry:
    """A scenario by name, by ``file.yaml`` (holding one scenario) or by ``file.yaml:name``."""
    text = str(name_or_path)
    path_part, _, child = text.partition(":") if text.count(":") == 1 and ".yaml:" in text else (text, "", "")
    if path_part.endswith(".yaml"):
        entries = _entries_in(pathlib.Path(path_part))
        if child:
            entries = [e for e in entries if e.name == child]
        if len(entries) != 1:
            names = [e.name for e in _entries_in(pathlib.Path(path_part))]
            raise ValueError(f"{text}: name one scenario of {names} as '{path_part}:NAME'")
        return entries[0]
    entries = catalog()
    if text not in entries:
        raise ValueError(f"unknown scenario '{text}'; known: {sorted(entries)}")
    return entries[text]


def load_config(entry: ScenarioEntry, overrides_yaml: str = "", **overrides):
    """The typed config of a scenario: builder defaults <- YAML ``config`` <- YAML overrides <- kwargs."""
    all_builders = builders()
    if entry.builder not in all_builders:
        raise ValueError(f"scenario '{entry.name}': unknown builder '{entry.builder}'; "
                         f"known: {sorted(all_builders)}")
    schema = all_builders[entry.builder].config_type
    from pydrake.common.yaml import yaml_dump
    config = load_dataclass(schema, data=yaml_dump({"config": entry.raw_config}),
                            child_name="config", defaults=schema())
    if overrides_yaml.strip():
        config = load_dataclass(schema, data=overrides_yaml, defaults=config)
    if overrides:
        names = {f.name for f in dataclasses.fields(schema)}
        unknown = set(overrides) - names
        if unknown:
            raise ValueError(f"scenario '{entry.name}': unknown override(s) {sorted(unknown)}; "
                             f"fields of {schema.__name__}: {sorted(names)}")
        config = dataclasses.replace(config, **overrides)
    return config


def run(name_or_path: str, out_dir=None, *, meshcat=None, overrides_yaml: str = "",
        **overrides) -> ScenarioResult:
    """Build, simulate and evaluate a scenario; with ``out_dir`` write metrics.json, PNGs, replay.html.

    Args:
        name_or_path: a scenario name (see ``drake-hri list``), ``file.yaml`` or ``file.yaml:name``.
        out_dir: folder for the outputs (created), or None to write nothing.
        meshcat: a Meshcat to draw in; with ``out_dir`` and no meshcat, one is started on localhost to
            record the replay.
        overrides_yaml: YAML text merged over the scenario's config (``"duration_s: 2.0"``).
        **overrides: top-level config fields to replace.
    """
    entry = find(name_or_path)
    config = load_config(entry, overrides_yaml, **overrides)
    if meshcat is None and out_dir is not None:
        from drake_hri.viz import StartMeshcat
        meshcat = StartMeshcat()
    result = builders()[entry.builder].run(config, meshcat)
    result.name = entry.name
    result.meshcat = meshcat
    if out_dir is not None:
        write_outputs(result, out_dir, meshcat=meshcat)
    return result


def write_outputs(result: ScenarioResult, out_dir, *, meshcat=None) -> pathlib.Path:
    """Writes metrics.json, <figure>.png and (with a meshcat) replay.html into ``out_dir``."""
    import matplotlib.pyplot as plt
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {k: (float(v) if v is not None else None) for k, v in result.metrics.items()}
    for k, v in metrics.items():
        if v is not None and not math.isfinite(v):
            metrics[k] = None  # JSON has no inf/nan; None marks "not reached" (documented per metric)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    for name, fig in result.figures.items():
        fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
        plt.close(fig)
    if meshcat is not None:
        (out / "replay.html").write_text(meshcat.StaticHtml())
    return out


# --------------------------------------------------------------------------------------------------
# Helpers for builders
# --------------------------------------------------------------------------------------------------
def default_simulator_config(max_step_s: float = 1e-3, accuracy: float = 1e-8) -> SimulatorConfig:
    """RK3 with error control, as fast as the hardware allows (target_realtime_rate 0)."""
    return SimulatorConfig(integration_scheme="runge_kutta3", max_step_size=max_step_s,
                           accuracy=accuracy, use_error_control=True, target_realtime_rate=0.0,
                           publish_every_time_step=False)


@dataclasses.dataclass
class LogSpec:
    """A port to log: its name in the result, column labels and unit."""

    sink: typing.Any
    labels: typing.Tuple[str, ...]
    unit: str


def log_port(builder, port, *, labels, unit: str, period_s: float = 0.01) -> LogSpec:
    """Adds a VectorLogSink on ``port`` sampled every ``period_s``."""
    sink = LogVectorOutput(port, builder, period_s)
    labels = tuple(labels)
    if len(labels) != port.size():
        raise ValueError(f"log_port: {len(labels)} labels for a port of size {port.size()}")
    return LogSpec(sink=sink, labels=labels, unit=unit)


def collect_logs(specs: typing.Dict[str, LogSpec], root_context) -> typing.Dict[str, TimeSeries]:
    logs = {}
    for name, spec in specs.items():
        log = spec.sink.FindLog(root_context)
        logs[name] = TimeSeries(t=log.sample_times().copy(), values=log.data().T.copy(),
                                labels=spec.labels, unit=spec.unit)
    return logs


@dataclasses.dataclass
class SimulationRun:
    simulator: Simulator
    wall_time_s: float
    sim_time_s: float

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / max(self.wall_time_s, 1e-9)


def simulate(diagram, *, duration_s: float, simulator_config: SimulatorConfig = None,
             initialize=None, visualizers=(), progress: typing.Optional[bool] = None,
             label: str = "") -> SimulationRun:
    """Simulates ``diagram`` for ``duration_s`` with Drake's Simulator, recording Meshcat visualizers.

    Args:
        initialize: ``f(root_context)`` to set initial conditions before ``Initialize()``.
        visualizers: MeshcatVisualizers to record; their recordings are published at the end so that
            ``Meshcat.StaticHtml()`` replays the run.
        progress: show a tqdm progress bar (default: when stderr is a terminal or a notebook).
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s = {duration_s}: must be > 0")
    simulator = Simulator(diagram)
    ApplySimulatorConfig(simulator_config or default_simulator_config(), simulator)
    context = simulator.get_mutable_context()
    if initialize is not None:
        initialize(context)
    for vis in visualizers:
        vis.StartRecording(False)
    simulator.Initialize()
    if progress is None:
        progress = sys.stderr.isatty() or "ipykernel" in sys.modules
    t0 = time.perf_counter()
    if progress:
        from tqdm import tqdm
        steps = 100
        with tqdm(total=steps, desc=label or "simulating", unit="%", leave=False) as bar:
            for k in range(1, steps + 1):
                simulator.AdvanceTo(duration_s * k / steps)
                bar.update(1)
    else:
        simulator.AdvanceTo(duration_s)
    wall = time.perf_counter() - t0
    for vis in visualizers:
        vis.StopRecording()
        vis.PublishRecording()
    return SimulationRun(simulator=simulator, wall_time_s=wall, sim_time_s=duration_s)
