"""Sec 5.7.2 (Fig. 5.13) in simulation: table 5.2 vehicle and gains, roll, x/y move, then pitch and yaw
while flying (6-DoF), noisy state measurement at 100 Hz.

Scenario `ch5_prototype_6dof` of scenarios/ch5.yaml (builder `ch5_tracking`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch5_prototype_6dof.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch5_prototype_6dof", __doc__)
