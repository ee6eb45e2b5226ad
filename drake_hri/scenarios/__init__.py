"""Scenario runner: the thesis experiments (and yours) as YAML data run on the station.

``run(name_or_path, out_dir=None, **overrides)`` loads a catalogue scenario (:func:`load`), builds its
diagram (:func:`drake_hri.station.BuildScenario`), simulates it, evaluates its analysis and returns a
:class:`ScenarioResult` (``metrics``: dict of floats, ``logs``: named time series, ``figures``); with
``out_dir`` it also writes ``metrics.json``, ``scenario.yaml`` (the resolved scenario, enough to rerun it),
one PNG per figure and ``replay.html`` (a Meshcat recording). See ``drake_hri.scenarios.loading`` for the
catalogue.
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

from drake_hri.analysis.series import RunData, TimeSeries
from drake_hri.params import load_dataclass
from drake_hri.scenarios.loading import ScenarioEntry, catalog, find, load, scenario_dirs
from drake_hri.scenarios.outputs import write_outputs

#: Chapter modules that define ``BUILDERS``.
_BUILDER_MODULES = ()


# --------------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class ScenarioResult:
    """What a scenario run returns."""

    name: str
    metrics: typing.Dict[str, float]
    logs: typing.Dict[str, TimeSeries]
    figures: typing.Dict[str, typing.Any] = dataclasses.field(default_factory=dict)
    meshcat: typing.Any = None
    scenario: typing.Any = None
    partial: bool = False
    interrupted: bool = False
    simulated_s: float = float("nan")
    error: str = ""


@dataclasses.dataclass(frozen=True)
class Builder:
    """A registered scenario builder: its config schema and the function that runs it.

    ``run(config, meshcat) -> ScenarioResult``; ``meshcat`` is a Meshcat instance to draw and record in, or
    None (no visualisation).
    """

    config_type: type
    run: typing.Callable
    description: str = ""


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


def load_config(entry: ScenarioEntry, overrides_yaml: str = "", **overrides):
    """The typed config of a scenario: builder defaults <- YAML ``config`` <- YAML overrides <- kwargs."""
    all_builders = builders()
    if entry.raw["builder"] not in all_builders:
        raise ValueError(f"scenario '{entry.name}': unknown builder '{entry.raw['builder']}'; "
                         f"known: {sorted(all_builders)}")
    schema = all_builders[entry.raw['builder']].config_type
    from pydrake.common.yaml import yaml_dump
    config = load_dataclass(schema, data=yaml_dump({"config": entry.raw.get("config", {}) or {}}),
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
        progress: typing.Optional[bool] = None, **overrides) -> ScenarioResult:
    """Load, build, simulate and evaluate a scenario; with ``out_dir`` write its outputs.

    Args:
        name_or_path: a scenario name (see ``drake-hri list``), ``file.yaml`` or ``file.yaml:name``.
        out_dir: folder for the outputs (created), or None to write nothing.
        meshcat: a Meshcat to draw in; with ``out_dir`` and no meshcat, one is started on localhost to
            record the replay.
        overrides_yaml: YAML text merged over the scenario (``"{duration_s: 2.0, random_seed: 7}"``).
        progress: show the progress bar (default: in a terminal or notebook, else a line per 10 %).
        **overrides: top-level scenario keys to replace (``duration_s=2.0``).
    """
    entry = find(name_or_path)
    if entry.legacy:
        config = load_config(entry, overrides_yaml, **overrides)
        if meshcat is None and out_dir is not None:
            from drake_hri.viz import StartMeshcat
            meshcat = StartMeshcat()
        result = builders()[entry.raw["builder"]].run(config, meshcat)
        result.name = entry.name
        result.meshcat = meshcat
        if out_dir is not None:
            write_outputs(result, out_dir, meshcat=meshcat)
        return result
    scenario = load(entry, overrides_yaml, **overrides)
    if out_dir is not None:
        from drake_hri.scenarios.outputs import prepare_out_dir
        prepare_out_dir(out_dir)
        if meshcat is None and scenario.vehicles:
            from drake_hri.viz import StartMeshcat
            meshcat = StartMeshcat()
    result = run_scenario(scenario, name=entry.name, meshcat=meshcat, progress=progress)
    if out_dir is not None:
        write_outputs(result, out_dir, meshcat=meshcat)
    return result


def run_scenario(scenario, *, name: str = "scenario", meshcat=None,
                 progress: typing.Optional[bool] = None) -> ScenarioResult:
    """Build, simulate and evaluate a :class:`~drake_hri.station.Scenario` object."""
    from drake_hri.station import BuildScenario, Simulate
    if hasattr(scenario.analysis, "validate"):  # settings that depend on the scenario, checked before building
        scenario.analysis.validate(scenario)
    diagram, handles = BuildScenario(scenario, meshcat=meshcat)
    sim = None
    logs, rtf = {}, math.nan
    if handles.loops:
        sim = Simulate(scenario, diagram, handles, progress=progress, label=name)
        logs, rtf = sim.logs, sim.real_time_factor
    analysed = scenario
    if sim is not None and sim.partial:  # the analysis sees the run that was simulated, as a shorter scenario
        analysed = dataclasses.replace(scenario, duration_s=sim.simulated_s)
    data = RunData(scenario=analysed, loops=handles.loops, logs=logs, real_time_factor=rtf)
    metrics, figures = {}, {}
    error = sim.error if sim else ""
    if scenario.analysis is not None:
        try:
            metrics = scenario.analysis.evaluate(data)
            figures = scenario.analysis.figures(data)
        except Exception as e:  # a partial run keeps its logs even where the analysis cannot read them
            if sim is None or not sim.partial:
                raise
            error += f"; the analysis failed on the partial logs: {type(e).__name__}: {e}"
    if sim is not None:
        metrics["real_time_factor"] = rtf
    return ScenarioResult(name=name, metrics=metrics, logs=logs, figures=figures, meshcat=meshcat,
                          scenario=scenario, partial=bool(sim and sim.partial),
                          interrupted=bool(sim and sim.interrupted),
                          simulated_s=sim.simulated_s if sim else math.nan, error=error)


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
