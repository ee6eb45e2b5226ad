"""Metrics and figures as functions of a run's logs, one module per experiment family.

A scenario names its analysis by YAML tag (``analysis: !HoverDrift {}``); each analysis is a dataclass of
settings with ``evaluate(run) -> {metric: float}`` and ``figures(run) -> {name: matplotlib Figure}``, where
``run`` is a :class:`~drake_hri.analysis.series.RunData` (the scenario, its loops and logs). They work on any
run that logs the signals they read. An analysis states the values the thesis prints for its metrics in a class
attribute ``THESIS_VALUES`` (thesis section -> metric -> :class:`~drake_hri.analysis.series.ThesisValue`),
which ``report.html`` shows beside the computed ones.
"""

import typing

from drake_hri.analysis.astc import AstcAnalysis
from drake_hri.analysis.feedback_linearization import TrackingAnalysis
from drake_hri.analysis.hover import HoverDrift
from drake_hri.analysis.interaction import AstcVsStcAnalysis, ComparisonAnalysis, InteractionAnalysis
from drake_hri.analysis.near_hover import NearHoverAnalysis
from drake_hri.analysis.observer import ObserverAnalysis
from drake_hri.analysis.sensor_ring import CircleStiffnessAnalysis, HilAnalysis, PushAnalysis
from drake_hri.analysis.series import RunData, TimeSeries  # noqa: F401 (re-exported)
from drake_hri.analysis.tilt_design import TiltDesignStudy

#: Every analysis a scenario can name by tag (one line per module).
AnalysisSpec = typing.Union[
    HoverDrift,
    NearHoverAnalysis,
    ObserverAnalysis,
    HilAnalysis, PushAnalysis, CircleStiffnessAnalysis,
    AstcAnalysis,
    TrackingAnalysis,
    TiltDesignStudy,
    InteractionAnalysis, ComparisonAnalysis, AstcVsStcAnalysis,
]
