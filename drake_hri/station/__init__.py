"""The station: one composable vehicle loop (:func:`AddVehicleLoop`) and scenarios as data (:class:`Scenario`).

    from drake_hri.station import BuildScenario, Simulate
    from drake_hri import scenarios
    scenario = scenarios.load("ch3_hil")             # a catalogue entry, typed and checked
    diagram, handles = BuildScenario(scenario)       # a Drake Diagram; handles.loops[name].systems[...]
    result = Simulate(scenario, diagram, handles)    # logs, simulated time, partial/error

``AddVehicleLoop(builder, VehicleLoopConfig(...), name=...)`` adds one vehicle's loop to a diagram of your own.
The names below are imported on first use, so that the analyses can import the station's parts.
"""

import importlib

_EXPORTS = {
    "VehicleLoopConfig": "drake_hri.station.config",
    "AddVehicleLoop": "drake_hri.station.loop",
    "VehicleLoop": "drake_hri.station.loop",
    "BuildScenario": "drake_hri.station.scenario",
    "Scenario": "drake_hri.station.scenario",
    "ScenarioHandles": "drake_hri.station.scenario",
    "Simulate": "drake_hri.station.scenario",
    "apply_simulator_config": "drake_hri.station.scenario",
    "SimulationResult": "drake_hri.station.scenario",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'drake_hri.station' has no attribute {name!r}")
