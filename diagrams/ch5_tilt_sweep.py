"""Sec 5.4.2: det Jbar map (Fig. 5.6), sign patterns ranked on the 5.5.1 trajectory (table 5.1), roll =
pitch sinusoid sweep up to 22.5 deg (Fig. 5.7) and its objective landscape (Fig. 5.8).

Scenario `ch5_tilt_sweep` of scenarios/ch5.yaml (builder `ch5_tilt_sweep`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch5_tilt_sweep.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch5_tilt_sweep", __doc__)
