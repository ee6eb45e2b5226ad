"""Shared test set-up: headless matplotlib, no figure outlives the test that made it, and one run of each
catalogue scenario per session (the chapter tests and the golden comparison read the same run)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

_RUNS = {}


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="session")
def catalogue_run():
    """``catalogue_run(name)``: the result of ``scenarios.run(name)``, simulated once per session."""
    from drake_hri import scenarios

    def get(name):
        if name not in _RUNS:
            _RUNS[name] = scenarios.run(name, progress=False)
        return _RUNS[name]
    return get
