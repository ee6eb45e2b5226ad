#!/usr/bin/env python3
"""Chapter 6 (thesis sec 6.4.1, Figs. 6.5, 6.6): the table-6.1 hexarotor under the fully actuated ASTC
(6.27)-(6.35) moves to a new hover pose and yields to an interaction force, then a torque, then both, through
its position admittance (6.15) and orientation admittance (6.16) driven by the momentum observer (6.8)-(6.13).

The catalogue scenario ``ch6_hri_fully_actuated`` (scenarios/ch6.yaml) is loaded and built by
``BuildScenario``::

    reference ──► Admittance ──► OrientationAdmittance ──► FullyActuatedAstc ──► RotorAllocation ──► hexarotor
                    ▲ F_ext_W          ▲ tau_ext_B            ▲ x_meas                │ produced    │ x
                    └──────────────────┴─ MomentumObserver ◄──┴───────────────────────┴─────────────┘

then simulated by ``Simulate``. Writes metrics.json, the figures, scenario.yaml, diagram.dot and diagram.svg
into --out.

    diagrams/fully_actuated_interaction.py [--out DIR] [--duration S]
"""

from _script import load_scenario, parse_args, report, write_diagram
from drake_hri.station import BuildScenario, Simulate

NAME = "ch6_hri_fully_actuated"


def main():
    args = parse_args(__doc__, "fully_actuated_interaction")
    scenario = load_scenario(NAME, args)
    diagram, handles = BuildScenario(scenario)
    write_diagram(diagram, args.out)
    for name, loop in handles.loops.items():
        print(f"{name}: {', '.join(loop.systems)}")
    sim = Simulate(scenario, diagram, handles, progress=False)
    report(NAME, scenario, handles.loops, sim, args.out)


if __name__ == "__main__":
    main()
