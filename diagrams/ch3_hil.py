"""Sec 3.7 hardware-in-the-loop test (Fig. 3.6): hover; from 8.5 s a constant [2, -2, 0] N in H;
buttons pressed independently of the force: s3 25-30 s, s4 33-38 s, s5 43-48 s, s4+s5 52-57 s, 0.2 s
impacts on s3 every 3 s from 60 s to 72 s, s7 78-83 s.

Scenario `ch3_hil` of scenarios/ch3.yaml (builder `ch3_hil`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch3_hil.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch3_hil", __doc__)
