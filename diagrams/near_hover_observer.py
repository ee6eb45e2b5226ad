"""Sec 2.5.1: hover at 1 m; F_ext = [1.38, 1.38, -0.42] N in H from t = 2 s. Thesis: max error 0.35 m
-> 0.05 m, settling > 4 s -> < 1 s.

Scenario `ch2_hover_constant_wind` of scenarios/ch2.yaml (builder `ch2_near_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch2_hover_constant_wind.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch2_hover_constant_wind", __doc__)
