"""Sec 6.4.2 (Fig. 6.7): the hexarotor and a quadrotor with the same mass, inertia, k_f, k_m and arm length
(chapter-4 ASTC, same position admittance and observer) hover at [0, 0, 1] m and are pushed by the same
interaction force [3, 4, 5] N (W) during 10-15 s, no torque.

Scenario `ch6_fully_vs_underactuated` of scenarios/ch6.yaml (builder `ch6_fully_vs_underactuated`); writes metrics.json,
one PNG per figure and replay.html (a Meshcat recording) into --out.

    python diagrams/ch6_fully_vs_underactuated.py [--out DIR] [--set "YAML overrides"]
"""

from drake_hri.cli import run_scenario_script

if __name__ == "__main__":
    run_scenario_script("ch6_fully_vs_underactuated", __doc__)
