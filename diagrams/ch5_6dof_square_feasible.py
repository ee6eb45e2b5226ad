"""Runs scenario ``ch5_6dof_square_feasible`` (thesis chapter 5) and writes metrics.json, PNGs and replay.html."""

import argparse

from drake_hri import scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/ch5_6dof_square_feasible", help="output folder")
    args = parser.parse_args()
    result = scenarios.run("ch5_6dof_square_feasible", args.out)
    for key, value in sorted(result.metrics.items()):
        print(f"{key}: {value:.6g}")


if __name__ == "__main__":
    main()
