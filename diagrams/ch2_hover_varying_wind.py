"""Sec 2.5.2: hover at 1 m; gusts with each H-axis force between 0 and 1.5 N from t = 2 s.

Scenario `ch2_hover_varying_wind` of scenarios/ch2.yaml (builder `ch2_near_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch2_hover_varying_wind.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch2_hover_varying_wind", __doc__)
