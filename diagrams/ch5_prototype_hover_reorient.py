"""Runs scenario ``ch5_prototype_hover_reorient`` (thesis chapter 5) and writes metrics.json, PNGs and replay.html."""

import argparse

from drake_hri import scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/ch5_prototype_hover_reorient", help="output folder")
    args = parser.parse_args()
    result = scenarios.run("ch5_prototype_hover_reorient", args.out)
    for key, value in sorted(result.metrics.items()):
        print(f"{key}: {value:.6g}")


if __name__ == "__main__":
    main()
