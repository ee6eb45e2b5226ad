"""Sec 5.5.2 with the thesis' tilts (26.5, 19 deg), rotor lower bound lifted: V1..V7 rest-to-rest at
0.3 m/s, 0.2 m/s^2, 15 deg/s, 5 deg/s^2.

Scenario `ch5_6dof_square` of scenarios/ch5.yaml (builder `ch5_tracking`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch5_6dof_square.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch5_6dof_square", __doc__)
