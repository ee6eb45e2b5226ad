"""What the benchmark scripts share on their command lines: argparse types that refuse a bad number before
anything runs, and the catalogue scenarios loaded and checked up front (no traceback for a typo)."""

from __future__ import annotations

import argparse
import math


def positive_int(text: str) -> int:
    """An argparse ``type``: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; need an integer >= 1") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value}: need an integer >= 1")
    return value


def positive_float(text: str) -> float:
    """An argparse ``type``: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; need a finite number > 0") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{value}: need a finite number > 0")
    return value


def check_scenarios(parser: argparse.ArgumentParser, names, duration_s=None) -> None:
    """Loads each catalogue scenario of ``names`` with ``duration_s`` merged over it (None: its own) and
    checks its analysis settings; ``parser.error`` (exit 2) with the message of the first that is refused."""
    from drake_hri import scenarios
    for name in names:
        try:
            scenarios.load_checked(name, "" if duration_s is None else f"{{duration_s: {duration_s!r}}}")
        except ValueError as e:
            parser.error(str(e))
