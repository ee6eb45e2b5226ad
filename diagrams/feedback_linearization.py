#!/usr/bin/env python3
"""Chapter 5 (thesis sec 5.5.1): exact feedback linearisation (5.17)-(5.23) of the tilted-propeller hexarotor
(alpha = 13.6, beta = 10.6 deg, rotor bounds lifted): it holds p = 0 while reorienting to roll -12, pitch 12,
yaw 15 deg, against a body force during 4-9 s and a body torque during 12-18 s.

The catalogue scenario ``ch5_reorient_hover`` (scenarios/ch5.yaml) is loaded and built by ``BuildScenario``::

    reference ──► FeedbackLinearizationController ──wrench_cmd──► RotorAllocation ──u──► hexarotor ◄── steps
                    ▲ x (true state)                                                  │ x
                    └─────────────────────────────────────────────────────────────────┘

The report prints the allocation's rank (6: fully actuated, sec 5.4.1) and condition number, then simulates
(``Simulate``) and writes metrics.json, the figures, scenario.yaml, diagram.dot and diagram.svg into --out.

    diagrams/feedback_linearization.py [--out DIR] [--duration S]
"""

from _script import load_scenario, parse_args, report, write_diagram
from drake_hri.geometry import allocation_properties
from drake_hri.station import BuildScenario, Simulate

NAME = "ch5_reorient_hover"


def main():
    args = parse_args(__doc__, "feedback_linearization")
    scenario = load_scenario(NAME, args)
    diagram, handles = BuildScenario(scenario)
    write_diagram(diagram, args.out)
    for name, loop in handles.loops.items():
        props = allocation_properties(loop.params)
        print(f"{name}: Jbar rank {props.rank}, condition number {props.condition_number:.3g}")
    sim = Simulate(scenario, diagram, handles, progress=False)
    report(NAME, scenario, handles.loops, sim, args.out)


if __name__ == "__main__":
    main()
