"""Sec 6.4.1 (Figs. 6.5, 6.6): table-6.1 hexarotor under the fully actuated ASTC, hovering at z = 1 m; at t
= 2 s a new hover pose p = [4, 3, 1] m, Theta = [0.1, 0.2, 0.3] rad; interaction force [3, 4, 5] N (B)
during 10-15 s, torque [0.1, 0.15, 0.2] N m (B) during 20-23 s, both during 30-33 s; admittance M = D =
1, S = 0 for force and torque; observer K = 5; T_e = 1 ms.

Scenario `ch6_hri_fully_actuated` of scenarios/ch6.yaml (builder `ch6_hri`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch6_hri_fully_actuated.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch6_hri_fully_actuated", __doc__)
