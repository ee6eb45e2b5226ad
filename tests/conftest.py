"""Shared test set-up: headless matplotlib, no figure outlives the test that made it, one run of each
catalogue scenario per session (the chapter tests and the golden comparison read the same run), and what
running on several pytest-xdist workers (``-n 2 --dist loadgroup``) needs:

- every test that reads a catalogue run, and every other test of its module, is in the ``xdist_group`` of
  its scenario family (the catalogue file, e.g. ``ch5``), so each scenario is still simulated once per
  session: ``test_golden.py`` by its scenario parameter, ``test_ch5_*.py`` by its module's name;
- the tests of a module with a module-scoped fixture of its own (a browser, a Dask cluster, a wheel, a
  Meshcat server) are one group, so the fixture is made once, not once per worker;
- a test marked ``serial`` (it times itself against the wall clock or needs every core) runs with no other
  test running: every test holds a machine lock shared, a serial test holds it exclusively (below);
- the controller compiles the numba kernels into their on-disk cache before the workers start (below), so
  the workers, and the processes the tests start, read them instead of each compiling the same ones;
- the session first writes the package's bytecode (``__pycache__``, as Python does unless
  ``PYTHONDONTWRITEBYTECODE`` is set): the dozens of Python processes the tests start (the CLI, Dask
  workers, notebook kernels, diagram scripts) then load it instead of each compiling every module again.
  The installed packages' bytecode is ``uv pip install --compile-bytecode``'s (the README's commands);
- OpenBLAS runs on one thread in every process of the session (``OPENBLAS_NUM_THREADS=1`` unless set):
  the tests' matrices are small, and numpy's and scipy's OpenBLAS each start a thread per core that spins
  at import, on the core the other worker is using, in each of those dozens of processes (what Dask's
  nanny sets for its workers, for the same reason).
"""

import compileall
import fcntl
import os
import pathlib
import re
import subprocess
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads OpenBLAS, here and in every child

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

_RUNS = {}
#: The chapter test files whose tests read catalogue runs: module name -> scenario family (catalogue file).
_FAMILY_MODULE = re.compile(r"test_(ch\d|composed)_")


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


# --------------------------------------------------------------------------------------------------
# Kernel warm-up on the xdist controller
# --------------------------------------------------------------------------------------------------
#: Catalogue scenarios that between them call every numba kernel a catalogue loop calls in its first step, in
#: two halves of about equal compile time (the kernels both halves call are compiled in both). Kernels first
#: called later compile at first use: the splitter's QP (at a button press), the pushes' envelopes and the
#: ring's loads (at the first push), the rotated totals of steps and pushes in H or B without a held sample (at
#: the first one), the truth of the steps and gusts (derived from the logs after a run), and the admittances'
#: LeafSystem low-pass (not in the station's loops).
_WARM_UP = (("ch6_fully_vs_underactuated_bounded", "ch6_hri_fully_actuated_bounded", "observer_into_astc"),
            ("ch2_force_experiment", "ch2_track_constant_wind", "ch3_circle_stiffness", "ch3_hil",
             "ch5_6dof_square", "ring_on_hexarotor"))
#: Builds and simulates each scenario named on the command line for one step, with no analysis.
_WARM_UP_CODE = """
import dataclasses, sys
from drake_hri.scenarios import find, load, run_scenario
for name in sys.argv[1:]:  # a renamed scenario fails the warm-up, which says so
    scenario = dataclasses.replace(load(find(name), "{duration_s: 0.01}"), analysis=None)
    run_scenario(scenario, name=name, progress=False)
"""


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    """Writes the bytecode of ``drake_hri`` (a no-op where it is up to date). Then, on the controller of an
    xdist run (``-n``), before xdist's own ``pytest_sessionstart`` (trylast) starts the workers: compiles
    the kernels of :data:`_WARM_UP`, one half per process, into numba's on-disk cache. A failed warm-up is
    reported and the run goes on (the kernels compile at first use)."""
    if not hasattr(session.config, "workerinput"):
        compileall.compile_dir(pathlib.Path(__file__).resolve().parents[1] / "drake_hri", quiet=1)
    if not session.config.pluginmanager.has_plugin("dsession"):
        return
    procs = [subprocess.Popen([sys.executable, "-c", _WARM_UP_CODE, *names], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True) for names in _WARM_UP]
    for proc in procs:
        _, err = proc.communicate()
        if proc.returncode:
            print(f"conftest: the kernel warm-up failed: {err.strip().splitlines()[-1:]}", file=sys.stderr)


# --------------------------------------------------------------------------------------------------
# xdist groups
# --------------------------------------------------------------------------------------------------
def _group(item, families) -> str | None:
    """The ``xdist_group`` of ``item``: its scenario family, else its module when the module has a
    module-scoped fixture the test uses, else none (the test goes to whichever worker is free)."""
    module = item.module.__name__
    scenario = getattr(getattr(item, "callspec", None), "params", {}).get("name")
    if module == "test_golden" and scenario in families:
        return families[scenario]
    match = _FAMILY_MODULE.match(module)
    if match:
        return match.group(1)
    module_file = item.nodeid.split("::")[0]
    for defs in item._fixtureinfo.name2fixturedefs.values():
        if defs and defs[-1].scope != "function" and defs[-1].baseid == module_file:
            return module
    return None


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    if not config.pluginmanager.hasplugin("xdist"):
        return
    from drake_hri import scenarios
    families = {name: entry.path.stem for name, entry in scenarios.catalog().items()}
    for item in items:
        group = _group(item, families)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))


# --------------------------------------------------------------------------------------------------
# The machine lock: serial tests alone, the others side by side
# --------------------------------------------------------------------------------------------------
class _MachineLock:
    """A reader-writer lock across the xdist workers (``flock`` on two files in the run's shared temporary
    folder) with writer preference: a serial test takes the gate exclusively, then the lock; an ordinary
    test passes the gate (shared, briefly), then holds the lock shared. A serial test waiting at the lock
    holds the gate, so no new test starts beside it until it has run. A worker whose next test is serial
    too keeps both (:meth:`release` with ``keep``): released between them, the other worker, waiting at
    the gate, would start a test that the second serial test then waits for."""

    def __init__(self, folder: pathlib.Path):
        self._gate = open(folder / "machine_lock.gate", "a")
        self._lock = open(folder / "machine_lock", "a")
        self._kept = False

    def acquire(self, exclusive: bool) -> None:
        if self._kept:   # held exclusively since the previous (serial) test
            return
        if exclusive:
            fcntl.flock(self._gate, fcntl.LOCK_EX)
            fcntl.flock(self._lock, fcntl.LOCK_EX)
        else:
            fcntl.flock(self._gate, fcntl.LOCK_SH)
            fcntl.flock(self._lock, fcntl.LOCK_SH)
            fcntl.flock(self._gate, fcntl.LOCK_UN)

    def release(self, exclusive: bool, keep: bool) -> None:
        """Releases what :meth:`acquire` took, unless ``keep`` (this serial test's successor is serial)."""
        self._kept = exclusive and keep
        if self._kept:
            return
        fcntl.flock(self._lock, fcntl.LOCK_UN)
        if exclusive:
            fcntl.flock(self._gate, fcntl.LOCK_UN)


def pytest_configure(config):
    # On an xdist worker basetemp is <the controller's basetemp>/<worker id>: the parent is the run's own
    # folder, shared by its workers. Without xdist there is no one to share the machine with.
    if hasattr(config, "workerinput"):
        config._drake_hri_machine_lock = _MachineLock(pathlib.Path(config.option.basetemp).parent)


def _serial(item) -> bool:
    return item is not None and item.get_closest_marker("serial") is not None


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Holds the machine lock over the whole test: setup (module fixtures that simulate included),
    call and teardown."""
    lock = getattr(item.config, "_drake_hri_machine_lock", None)
    if lock is None:
        return (yield)
    exclusive = _serial(item)
    lock.acquire(exclusive)
    try:
        return (yield)
    finally:
        lock.release(exclusive, keep=_serial(nextitem))
