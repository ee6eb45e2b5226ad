"""The ASTC with an exact model, no noise, no force and no initial error: the feedforward carries the
sinusoid (position error < 1 mm once the 4 s ramp-in is over).

Scenario `ch4_astc_nominal` of scenarios/ch4.yaml (builder `ch4_astc`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch4_astc_nominal.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch4_astc_nominal", __doc__)
