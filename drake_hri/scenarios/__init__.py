"""Scenario runner: the thesis experiments (and yours) as YAML data run on the station.

``run(name_or_path, out_dir=None, **overrides)`` loads a catalogue scenario (:func:`load`), builds its
diagram (:func:`drake_hri.station.BuildScenario`), simulates it, evaluates its analysis and returns a
:class:`ScenarioResult` (``metrics``: dict of floats, ``logs``: named time series, ``figures``); with
``out_dir`` it also writes ``metrics.json``, ``scenario.yaml`` (the resolved scenario, enough to rerun it),
one PNG per figure and ``replay.html`` (a Meshcat recording). See ``drake_hri.scenarios.loading`` for the
catalogue.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import typing

from drake_hri.analysis.series import RunData, TimeSeries
from drake_hri.scenarios.loading import ScenarioEntry, catalog, find, load, scenario_dirs  # noqa: F401
from drake_hri.scenarios.outputs import write_outputs
from drake_hri.systems_util import CompileNotice


@dataclasses.dataclass
class ScenarioResult:
    """What a scenario run returns: its metrics, logs (``<vehicle>/<signal>``) and figures, the scenario that
    ran, and whether it stopped early (``partial``, ``interrupted``, ``simulated_s``, ``error``)."""

    name: str
    metrics: typing.Dict[str, float]
    logs: typing.Dict[str, TimeSeries]
    figures: typing.Dict[str, typing.Any] = dataclasses.field(default_factory=dict)
    meshcat: typing.Any = None
    scenario: typing.Any = None
    diagram: typing.Any = None
    partial: bool = False
    interrupted: bool = False
    simulated_s: float = float("nan")
    error: str = ""


def run(name_or_path: str, out_dir=None, *, meshcat=None, overrides_yaml: str = "",
        progress: typing.Optional[bool] = None, figures: bool = True, **overrides) -> ScenarioResult:
    """Load, build, simulate and evaluate a scenario; with ``out_dir`` write its outputs.

    Args:
        name_or_path: a scenario name (see ``drake-hri list``), ``file.yaml`` or ``file.yaml:name``.
        out_dir: folder for the outputs (created), or None to write nothing.
        meshcat: a Meshcat to draw in; with ``out_dir`` and no meshcat, one is started on localhost to
            record the replay.
        overrides_yaml: YAML text merged over the scenario (``"{duration_s: 2.0, random_seed: 7}"``), or a
            list of such texts merged in order.
        progress: show the progress bar (default: in a terminal or notebook, else a line per 10 %).
        figures: draw the analysis' figures (False: metrics and logs only, e.g. in a sweep; no PNGs).
        **overrides: top-level scenario keys to replace (``duration_s=2.0``).
    """
    entry = find(name_or_path)
    scenario = load(entry, overrides_yaml, **overrides)
    if out_dir is not None:
        from drake_hri.scenarios.outputs import prepare_out_dir
        prepare_out_dir(out_dir)
        if meshcat is None and scenario.vehicles:
            from drake_hri.viz import StartMeshcat
            meshcat = StartMeshcat()
    try:
        result = run_scenario(scenario, name=entry.name, meshcat=meshcat, progress=progress, figures=figures)
    except AnalysisError as e:
        if out_dir is not None:  # what was simulated, written before the bug is reported
            write_outputs(e.result, out_dir, meshcat=meshcat)
        raise
    if out_dir is not None:
        write_outputs(result, out_dir, meshcat=meshcat)
    return result


class AnalysisError(RuntimeError):
    """The analysis raised on a complete run (a bug; the exception it raised is the cause): ``result`` is the
    run with its logs and real-time factors, no other metrics and no figures, for :func:`run` and
    ``drake-hri run`` to write before they report it."""

    def __init__(self, result: ScenarioResult):
        super().__init__(f"scenario '{result.name}': {result.error}")
        self.result = result


def check(scenario) -> None:
    """Raises ValueError when the analysis settings do not fit the scenario (e.g. a transient longer than the
    run); :func:`run_scenario` calls it before building."""
    if hasattr(scenario.analysis, "validate"):
        scenario.analysis.validate(scenario)


def load_checked(name_or_path: str, overrides_yaml: str = "", **overrides):
    """:func:`load` and :func:`check`: the scenario, or one ValueError naming what does not fit."""
    scenario = load(name_or_path, overrides_yaml, **overrides)
    check(scenario)
    return scenario


def run_scenario(scenario, *, name: str = "scenario", meshcat=None,
                 progress: typing.Optional[bool] = None, figures: bool = True) -> ScenarioResult:
    """Build, simulate and evaluate a :class:`~drake_hri.station.Scenario` object (``figures``: as in
    :func:`run`)."""
    from drake_hri.station import BuildScenario, Simulate
    check(scenario)
    sim = None
    logs, rtf = {}, math.nan
    with CompileNotice(name).watching() if progress is not False else contextlib.nullcontext():
        diagram, handles = BuildScenario(scenario, meshcat=meshcat)
        if handles.loops:
            sim = Simulate(scenario, diagram, handles, progress=progress, label=name)
            logs, rtf = sim.logs, sim.real_time_factor
    analysed = scenario
    if sim is not None and sim.partial:  # the analysis sees the run that was simulated, as a shorter scenario
        analysed = dataclasses.replace(scenario, duration_s=sim.simulated_s)
    data = RunData(scenario=analysed, loops=handles.loops, logs=logs, real_time_factor=rtf, progress=progress)
    def result(metrics, drawn, error):
        if sim is not None:
            metrics["real_time_factor"] = rtf
            metrics["real_time_factor_cpu"] = sim.real_time_factor_cpu
        return ScenarioResult(name=name, metrics=metrics, logs=logs, figures=drawn, meshcat=meshcat,
                              scenario=scenario, diagram=diagram, partial=bool(sim and sim.partial),
                              interrupted=bool(sim and sim.interrupted),
                              simulated_s=sim.simulated_s if sim else math.nan, error=error)

    metrics, drawn = {}, {}
    error = sim.error if sim else ""
    if scenario.analysis is not None:
        try:
            metrics = scenario.analysis.evaluate(data)
            if figures:
                drawn = scenario.analysis.figures(data)
        except Exception as e:  # the logs are kept either way
            if sim is None:
                raise
            failure = f"{type(e).__name__}: {e}"
            if not sim.partial:
                raise AnalysisError(result({}, {}, f"the analysis failed on the complete run: {failure}")) from e
            error += f"; the analysis failed on the partial logs: {failure}"
    return result(metrics, drawn, error)
