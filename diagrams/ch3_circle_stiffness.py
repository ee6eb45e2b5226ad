"""Sec 3.8.2 (Fig. 3.10): a 3 m diameter circle at 0.3 m/s, pushes at s3 (15-17 s) and s1 (30-32 s),
run for S = 0, 0.1 and 0.5 N/m.

Scenario `ch3_circle_stiffness` of scenarios/ch3.yaml (builder `ch3_circle_stiffness`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch3_circle_stiffness.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch3_circle_stiffness", __doc__)
