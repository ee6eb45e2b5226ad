"""Sec 4.4.3: the ch4_astc_robustness run with the ASTC and with the standard STC (adaptation off,
alpha = [20, 20, 20, 2]); metrics suffixed _astc and _stc.

Scenario `ch4_astc_vs_stc` of scenarios/ch4.yaml (builder `ch4_astc_vs_stc`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch4_astc_vs_stc.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch4_astc_vs_stc", __doc__)
