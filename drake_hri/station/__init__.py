"""The station: one composable vehicle loop (:func:`AddVehicleLoop`) and scenarios as data (:class:`Scenario`).

    from drake_hri.station import BuildScenario, Simulate
    from drake_hri import scenarios
    scenario = scenarios.load("ch3_hil")             # a catalogue entry, typed and checked
    diagram, handles = BuildScenario(scenario)       # a Drake Diagram; handles.loops[name].systems[...]
    result = Simulate(scenario, diagram, handles)    # logs, simulated time, partial/error

``AddVehicleLoop(builder, VehicleLoopConfig(...), name=...)`` adds one vehicle's loop to a diagram of your own.
"""

from drake_hri.station.config import VehicleLoopConfig
from drake_hri.station.loop import AddVehicleLoop, VehicleLoop
from drake_hri.station.scenario import BuildScenario, Scenario, ScenarioHandles, Simulate, SimulationResult

__all__ = ["AddVehicleLoop", "BuildScenario", "Scenario", "ScenarioHandles", "Simulate", "SimulationResult",
           "VehicleLoop", "VehicleLoopConfig"]
