#!/usr/bin/env python3
"""Chapter 2 (thesis sec 2.5.1): the table-2.1 quadrotor hovers at 1 m when a constant wind
F_ext = [1.38, 1.38, -0.42] N (H) starts at 2 s; one vehicle's near-hovering controller (2.26)-(2.32) uses the
momentum observer's estimate (2.17)-(2.22) for the compensation (2.34)-(2.44), the other flies the same PD
without it. Both loops sit in one diagram.

The loops come from the catalogue scenario ``ch2_hover_constant_wind`` (scenarios/ch2.yaml), each wired by
``AddVehicleLoop`` from its ``VehicleLoopConfig``::

    reference ──► NearHoverController ──wrench_cmd──► RotorAllocation ──u──► multirotor ◄── wind step
                    ▲ x_meas   ▲ wrench_ext_H              │ produced wrench     │ x
                    │          └── MomentumObserver ◄──────┘                     │
                    │                     ▲ x_meas                               │
                    └─────────────────────┴──── StateMeasurement (8 ms) ◄────────┘

then simulated by ``Simulate`` and analysed by the scenario's ``NearHoverAnalysis``. Writes metrics.json
(tracking error and settling time per vehicle, the observer's time constant), the figures, scenario.yaml,
diagram.dot and diagram.svg into --out.

    diagrams/near_hover_observer.py [--out DIR] [--duration S]
"""

from pydrake.systems.framework import DiagramBuilder

from _script import load_scenario, parse_args, report, write_diagram
from drake_hri.station import AddVehicleLoop, ScenarioHandles, Simulate

NAME = "ch2_hover_constant_wind"


def main():
    args = parse_args(__doc__, "near_hover_observer")
    scenario = load_scenario(NAME, args)

    builder = DiagramBuilder()
    loops = {}
    for name, config in scenario.vehicles.items():   # "compensated", "uncompensated"
        loops[name] = AddVehicleLoop(builder, config, name=name, log_period_s=scenario.log_period_s,
                                     log_periods_s=scenario.log_periods_s,
                                     random_seed=scenario.random_seed, duration_s=scenario.duration_s)
    diagram = builder.Build()
    diagram.set_name(NAME)
    write_diagram(diagram, args.out)
    print("compensated loop:", ", ".join(loops["compensated"].systems))

    sim = Simulate(scenario, diagram, ScenarioHandles(loops=loops), progress=False)
    report(NAME, scenario, loops, sim, args.out)


if __name__ == "__main__":
    main()
