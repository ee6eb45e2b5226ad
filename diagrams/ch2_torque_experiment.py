"""Sec 2.6.2 in simulation with measurement noise: 27 g hung 0.375 m out along -Y_B (tau_x = 0.099 N m,
with its 0.265 N weight) over 10-30 s, then pulled along +X_H at the same point (tau_z = 0.099 N m,
0.265 N along X_H) over 40-60 s.

Scenario `ch2_torque_experiment` of scenarios/ch2.yaml (builder `ch2_near_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch2_torque_experiment.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch2_torque_experiment", __doc__)
