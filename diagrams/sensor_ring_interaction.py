"""Sec 3.8.1 (Fig. 3.8): hover with S = 0 while a person pushes the ring: continuous pushes at s2, s6,
s4, sudden impacts at s5 and s3, and a two-point push at s4 and s6; buttons from the ring model.

Scenario `ch3_push_hover` of scenarios/ch3.yaml (builder `ch3_push_hover`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch3_push_hover.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch3_push_hover", __doc__)
