"""Sec 4.4.2: ASTC on a sinusoid in X and Y (about 20 deg of tilt) from a 1 m initial z error, with
force steps fx = 2 N, fy = 3 N, fz = 1 N applied and removed at different times, the controller's m
and I_B 10 % off, and Gaussian noise on p, p', p'' and omega_B.

Scenario `ch4_astc_robustness` of scenarios/ch4.yaml (builder `ch4_astc`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch4_astc_robustness.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch4_astc_robustness", __doc__)
