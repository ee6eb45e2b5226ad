"""Sec 5.7.1 (Fig. 5.12) in simulation: table 5.2 vehicle and gains, hover at 1 m, roll 12, pitch -12,
yaw -30 deg and back, noisy state measurement at 100 Hz.

Scenario `ch5_prototype_hover_reorient` of scenarios/ch5.yaml (builder `ch5_tracking`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch5_prototype_hover_reorient.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch5_prototype_hover_reorient", __doc__)
