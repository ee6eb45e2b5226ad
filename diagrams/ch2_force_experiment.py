"""Thesis chapter 2: scenario `ch2_force_experiment` (scenarios/ch2.yaml); writes metrics.json, PNGs and replay.html."""

import argparse

import drake_hri.scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/ch2_force_experiment", help="output folder")
    args = parser.parse_args()
    result = drake_hri.scenarios.run("ch2_force_experiment", args.out)
    for key, value in sorted(result.metrics.items()):
        print(f"{key}: {value:.6g}")


if __name__ == "__main__":
    main()
