"""Sec 4.4.2: ASTC robustness run (initial error, force steps, 10 % model error, noise); figs 4.3-4.5."""

import argparse
import json

from drake_hri import scenarios

NAME = "ch4_astc_robustness"


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=f"out/{NAME}", help="output folder")
    args = parser.parse_args()
    result = scenarios.run(NAME, args.out)
    print(json.dumps(result.metrics, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
