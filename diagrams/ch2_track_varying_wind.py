"""Sec 2.5.4: the 2.5.3 waypoints under gusts (0..1.5 N per H axis) from t = 38.5 s. Thesis: error >
0.4 m -> < 0.05 m.

Scenario `ch2_track_varying_wind` of scenarios/ch2.yaml (builder `ch2_near_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch2_track_varying_wind.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch2_track_varying_wind", __doc__)
