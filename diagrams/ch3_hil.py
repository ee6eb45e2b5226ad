"""Thesis experiment ch3_hil (see scenarios/ch3.yaml): run it, write metrics.json, PNGs and replay.html."""

import argparse

import drake_hri.scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/ch3_hil", help="output folder")
    args = parser.parse_args()
    result = drake_hri.scenarios.run("ch3_hil", args.out)
    for name, value in sorted(result.metrics.items()):
        print(f"{name}: {value:.6g}")


if __name__ == "__main__":
    main()
