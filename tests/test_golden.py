"""Every catalogue scenario's metrics against the golden files recorded before the station redesign.

``tests/golden/<scenario>.json`` holds the metrics of the code that wrote them (``tests/golden/record.py``).
A metric must equal its golden value to 1e-9 relative (values that are round-off, below ``ROUNDOFF`` in
magnitude, to ``ROUNDOFF`` absolute), on any x86-64 CPU, unless the scenario is listed in ``MOVED`` with the reason (also in
docs/deviations.md, "Golden metrics") and the bound it moved within; the thesis checks of the chapter tests
hold on the new values either way. Timing metrics are not compared. New metrics may be added; none may
disappear.
"""

import json
import math
import pathlib

import pytest

GOLDEN = pathlib.Path(__file__).parent / "golden"
TIMING = ("real_time_factor", "qp_solve_time_us", "optimization_wall_time_s")
#: SI units. Quantities that are 0 in exact arithmetic (the drift of an ideal hover, about 1e-10 m and 1e-12 rad
#: after 10 s) are round-off accumulated over the run, and their last digits depend on the CPU's instruction set.
ROUNDOFF = 1e-9
SHARED_INTEGRATOR = ("the compared vehicles share one diagram and one error-controlled integrator, whose "
                     "steps follow the larger error of the two: metrics move within the accuracy setting")

SLIDING_MODE = ("the fully actuated ASTC switches on sign(sigma) at 1 kHz, so a last-digit change (another CPU's "
                "BLAS and SIMD kernels) moves the chattering and the peaks of the run by up to 0.8 %; the thesis "
                "checks of tests/test_ch6_scenarios.py hold")

#: scenario -> (relative bound, absolute bound, reason).
MOVED = {
    "ch2_hover_constant_wind": (1e-5, ROUNDOFF, SHARED_INTEGRATOR),
    "ch2_hover_varying_wind": (1e-5, ROUNDOFF, SHARED_INTEGRATOR),
    "ch2_track_constant_wind": (1e-4, ROUNDOFF, SHARED_INTEGRATOR),
    "ch2_track_varying_wind": (1e-5, ROUNDOFF, SHARED_INTEGRATOR),
    "ch5_tilt_sweep": (1e-5, ROUNDOFF, "the tilt optimisations (IPOPT, SNOPT) stop within their convergence "
                       "tolerance: a round-off change of the sampled 5.5.1 attitude (compiled references, "
                       "another CPU's BLAS kernels) moves the optima by up to 6e-7 relative"),
    "ch6_fully_vs_underactuated": (1e-2, 1e-7, SLIDING_MODE),
    "ch6_hri_fully_actuated": (1e-2, 1e-7, SLIDING_MODE),
}


def _golden_names():
    return sorted(p.stem for p in GOLDEN.glob("*.json"))


@pytest.mark.parametrize("name", _golden_names())
def test_metrics_equal_golden(name, catalogue_run):
    golden = json.loads((GOLDEN / f"{name}.json").read_text())["metrics"]
    metrics = catalogue_run(name).metrics
    rel, abs_tol, _ = MOVED.get(name, (1e-9, ROUNDOFF, ""))
    missing = [k for k in golden if k not in metrics and not k.startswith(TIMING)]
    assert not missing, f"{name}: metrics no longer reported: {missing}"
    for key, old in golden.items():
        if key.startswith(TIMING):
            continue
        new = metrics[key]
        if old is None:
            assert new is None or not math.isfinite(new), (key, new)
            continue
        assert abs(new - old) <= rel * abs(old) + abs_tol, f"{name}.{key}: {new!r} != golden {old!r}"

