"""Sec 5.5.1 with the thesis' tilts (13.6, 10.6 deg) and the rotor lower bound lifted: hold p = 0 while
reorienting to roll -12, pitch 12, yaw 15 deg (XYZ); force [4, 2, 1] N (B) during 4-9 s, torque
[0.2, 0.175, 0.15] N m (B) during 12-18 s; controller at 1 kHz.

Scenario `ch5_reorient_hover` of scenarios/ch5.yaml (builder `ch5_tracking`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch5_reorient_hover.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch5_reorient_hover", __doc__)
