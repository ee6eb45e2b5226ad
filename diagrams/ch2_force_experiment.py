"""Sec 2.6.1 in simulation with measurement noise: suspended weights give -Z_H totals of 0.85, 2.17,
4.35 N from 35, 46, 57 s, back to 2.17 N at 69 s (222 g removed); then totals of 0.22, 1.19, 2.53 N
at azimuth -60 deg in the X_H Y_H plane from 97, 107, 119 s, removed in the same order at 131, 141,
151 s (the thesis gives no removal times).

Scenario `ch2_force_experiment` of scenarios/ch2.yaml (builder `ch2_near_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch2_force_experiment.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch2_force_experiment", __doc__)
