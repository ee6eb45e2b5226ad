"""Foundation check: both thesis vehicles hover open-loop under u_hover (writes metrics, plots, replay).

    python diagrams/hover.py --out out/hover
"""

import argparse
import json

from drake_hri import scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/hover", help="output folder")
    args = parser.parse_args()
    result = scenarios.run("hover", args.out)
    print(json.dumps(result.metrics, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
