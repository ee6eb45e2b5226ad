#!/usr/bin/env python3
"""Chapter 4 (thesis sec 4.4.2): the adaptive super-twisting controller (4.23)-(4.28) flies the table-4.1
quadrotor on a sinusoid in X and Y from a 1 m initial z error, with force steps, its model's m and I_B 10 % off
and Gaussian noise on p, p', p'' and omega_B.

The catalogue scenario ``ch4_astc_robustness`` (scenarios/ch4.yaml) is loaded and built by ``BuildScenario``
into one diagram::

    reference ──► AdaptiveSuperTwistingController ──wrench_cmd──► RotorAllocation ──u──► multirotor ◄── steps
                    ▲ x_meas          ▲ p''                                             │ x, p''
                    └── AdditiveNoise ◄┴── AdditiveNoise (accelerometer) ◄──────────────┘

then simulated by ``Simulate``; the report prints each vehicle's adapted gains alpha at the end of the run.
Writes metrics.json, the figures, scenario.yaml, diagram.dot and diagram.svg into --out.

    diagrams/astc.py [--out DIR] [--duration S]
"""

import numpy as np

from _script import load_scenario, parse_args, report, write_diagram
from drake_hri.station import BuildScenario, Simulate

NAME = "ch4_astc_robustness"


def main():
    args = parse_args(__doc__, "astc")
    scenario = load_scenario(NAME, args)
    diagram, handles = BuildScenario(scenario)
    write_diagram(diagram, args.out)
    sim = Simulate(scenario, diagram, handles, progress=False)
    for name in handles.loops:
        alpha = sim.logs[f"{name}/alpha"]
        print(f"{name}: adapted gains alpha (x, y, z, psi) at {alpha.t[-1]:.2f} s = "
              f"{np.array2string(alpha.values[-1], precision=3)}")
    report(NAME, scenario, handles.loops, sim, args.out)


if __name__ == "__main__":
    main()
