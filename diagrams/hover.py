"""The table-5.2 hexarotor and the table-2.1 quadrotor each hold a hover at 1 m under u_hover for 10 s.

Scenario `hover` of scenarios/hover.yaml (builder `hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/hover.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("hover", __doc__)
