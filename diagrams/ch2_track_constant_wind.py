"""Sec 2.5.3: waypoints [0 0 1], [2 0 2], [2 2 1], [0 2 2], [0 0 1]; F_ext = [1.38, 1.38, -0.42] N in H
from t = 38.5 s. Thesis: error > 0.5 m -> < 0.05 m.

Scenario `ch2_track_constant_wind` of scenarios/ch2.yaml (builder `ch2_near_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch2_track_constant_wind.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch2_track_constant_wind", __doc__)
