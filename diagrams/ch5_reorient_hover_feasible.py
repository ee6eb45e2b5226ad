"""Sec 5.5.1 flown with the least-effort configuration-(b) tilts for this trajectory and its
disturbances, rotor bounds enforced (u >= 10 % of the hover share).

Scenario `ch5_reorient_hover_feasible` of scenarios/ch5.yaml (builder `ch5_tracking`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch5_reorient_hover_feasible.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch5_reorient_hover_feasible", __doc__)
