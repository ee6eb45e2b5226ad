"""Sec 4.4.3: the robustness run with the ASTC and the standard STC; figs 4.5, 4.6."""

import argparse
import json

from drake_hri import scenarios

NAME = "ch4_astc_vs_stc"


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=f"out/{NAME}", help="output folder")
    args = parser.parse_args()
    result = scenarios.run(NAME, args.out)
    print(json.dumps(result.metrics, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
