"""Soak (``-m slow``): an hour of simulated hover under measurement noise for the table-3.1 quadrotor with the
chapter-3 ring, split and admittance, and for the table-5.2 hexarotor under feedback linearisation: no NaN,
the position error within six standard deviations of the loop's linear response to the noise, the resident
memory growing by less than 50 MB, the splitter's solve-time record at its bound. The runs are
``benchmarks/bench_soak.py``'s (its numbers are in benchmarks/README.md)."""

import importlib.util
import pathlib
import sys

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "bench_soak", pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "bench_soak.py")
bench_soak = importlib.util.module_from_spec(_spec)
sys.modules["bench_soak"] = bench_soak  # its dataclasses look their module up
_spec.loader.exec_module(bench_soak)

HOUR_S = 3600.0


@pytest.mark.slow
@pytest.mark.parametrize("loop", sorted(bench_soak.LOOPS))
def test_an_hour_of_noisy_hover(loop):
    result = bench_soak.soak(loop, HOUR_S)
    assert result.simulated_s == pytest.approx(HOUR_S)
    assert result.finite
    assert np.all(result.max_abs_error_m < result.bound_m), (result.max_abs_error_m, result.bound_m)
    assert result.rss_growth_mb < 50.0, result
    if loop == "quadrotor_ring":
        # one split per 8 ms tick (both buttons held), far more than the record keeps
        assert result.splitter_solves == pytest.approx(HOUR_S / 0.008, abs=2)
        assert result.splitter_record == result.splitter_capacity < result.splitter_solves


def test_noise_bound_is_the_lyapunov_variance_of_a_pd_loop():
    """The bound's core against the closed form of a PD loop driven by white acceleration noise of intensity
    q: e'' + k_d e' + k_p e = w gives var(e) = q / (2 k_p k_d) (no integral gain)."""
    k_d, k_p, sigma, period = 3.0, 5.0, 0.7, 0.01
    B = np.array([[0.0], [0.0], [1.0]])
    # k_i -> 0 (at 0 the integral state is marginal and the Lyapunov equation singular; e's variance is not)
    std = bench_soak._pid_error_std(k_d, k_p, 1e-7, [sigma], B, period)
    assert std == pytest.approx(np.sqrt(sigma ** 2 * period / (2 * k_p * k_d)), rel=1e-5)
