"""Running a campaign on Dask: one task per variant, rows on disk as they finish, resumable.

The client submits :func:`run_variant` once per unfinished variant to a ``dask.distributed`` cluster (a
``LocalCluster`` of single-threaded worker processes, or any scheduler by address). A worker runs the
scenario in-process: one Drake diagram per task, built, simulated and dropped inside the call. Every
outcome is a row -- a raise, a NaN metric or an exceeded ``timeout_s`` included -- so only a dead worker or
Ctrl-C stops a task without one; Dask re-runs a dead worker's tasks on the others.

Rows go to ``DIR/results.parquet`` after each completion (written to a temporary file, then renamed, so
the file on disk is always a whole table; to watch it during a sweep, read its bytes once,
``pd.read_parquet(io.BytesIO(path.read_bytes()))``: pyarrow given the path opens it more than once and can
meet two versions). A rerun with the same ``DIR`` reads it and submits only the variants without a row
(``retry_failed``: also those whose status is not ``ok``).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import json
import math
import os
import pathlib
import sys
import threading
import time
import typing

import pandas as pd
from pydrake.common.yaml import yaml_dump, yaml_load

from drake_hri.campaign.adapter import prepare_out_dir, scenario_api
from drake_hri.campaign.spec import ID_COLUMNS, STATUS_COLUMNS, Campaign, Variant, load_campaign, variants
STATUSES = ("ok", "error", "timeout")


class RunTimeout(BaseException):
    """Raised inside a run that exceeded its campaign's ``timeout_s`` (a BaseException, like
    KeyboardInterrupt, so that the library's own ``except Exception`` around a simulation lets it through)."""


@contextlib.contextmanager
def deadline(timeout_s: typing.Optional[float]):
    """Raises :class:`RunTimeout` in the calling thread once ``timeout_s`` of wall time have passed.

    The exception is delivered with ``PyThreadState_SetAsyncExc`` at the thread's next Python bytecode;
    a Drake simulation reaches one at every Python system callback (every controller step), so a run
    stops within one step of the limit. Leaving the block in time cancels it (a pending one included).
    """
    if timeout_s is None:
        yield
        return
    tid = ctypes.c_ulong(threading.get_ident())
    lock = threading.Lock()
    state = {"done": False}

    def fire():
        with lock:
            if not state["done"]:
                ctypes.pythonapi.PyThreadState_SetAsyncExc(tid, ctypes.py_object(RunTimeout))

    timer = threading.Timer(timeout_s, fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        with lock:
            state["done"] = True
            ctypes.pythonapi.PyThreadState_SetAsyncExc(tid, None)  # drop one not yet raised
        timer.cancel()


def run_variant(task: dict) -> dict:
    """Runs one variant in the calling process (a Dask worker) and returns its outcome.

    Args:
        task: ``scenario`` (name or file), ``overrides_yaml`` (the variant's YAML over the scenario's
            config) and ``timeout_s`` (None: no limit).

    Returns:
        ``metrics`` ({name: float or None}), ``status`` (ok / error / timeout), ``error`` (the message, ""
        when ok), ``wall_time_s`` of the call and ``worker`` (the Dask worker's address).
    """
    t0 = time.perf_counter()
    metrics, status, error = {}, "ok", ""
    try:
        with deadline(task["timeout_s"]):
            metrics = scenario_api(task["scenario"], task["overrides_yaml"], run=True)
        nan = sorted(k for k, v in metrics.items() if v is not None and math.isnan(v))
        if nan:
            status, error = "error", f"NaN metric(s) {nan}"
    except RunTimeout:
        status, error = "timeout", f"run exceeded timeout_s = {task['timeout_s']}"
    except Exception as e:  # noqa: BLE001 -- every failure of a run is a row, the campaign goes on
        status, error = "error", f"{type(e).__name__}: {e}"
    try:
        from distributed import get_worker
        worker = get_worker().address
    except ValueError:
        worker = "local"
    return {"metrics": metrics, "status": status, "error": error,
            "wall_time_s": time.perf_counter() - t0, "worker": worker}


def parameter_cell(value):
    """A parameter as a table cell: numbers, strings and booleans as they are, anything else as JSON."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return json.dumps(value)


class ResultStore:
    """``DIR/results.parquet`` and ``DIR/campaign.yaml`` of one campaign."""

    def __init__(self, out_dir, campaign: Campaign):
        self.dir = prepare_out_dir(out_dir)
        self.path = self.dir / "results.parquet"
        self.campaign = campaign
        resolved = campaign.resolved()
        spec_path = self.dir / "campaign.yaml"
        if spec_path.exists():
            old = yaml_load(filename=str(spec_path))
            same = {k: v for k, v in old.items() if k != "samples"} == \
                {k: v for k, v in resolved.items() if k != "samples"}
            if not same:
                raise ValueError(f"{spec_path} holds a different campaign (only 'samples' may change on a "
                                 "rerun); use another --out")
        spec_path.write_text(yaml_dump(resolved))
        self.rows: typing.Dict[typing.Tuple[int, int], dict] = {}
        if self.path.exists():
            for row in pd.read_parquet(self.path).to_dict("records"):
                self.rows[(int(row["grid_index"]), int(row["sample"]))] = row

    def finished(self, retry_failed: bool) -> set:
        return {k for k, r in self.rows.items() if not retry_failed or r["status"] == "ok"}

    def add(self, variant: Variant, result: dict):
        row = {"campaign": self.campaign.campaign, "grid_index": variant.grid_index, "sample": variant.sample,
               "random_seed": variant.random_seed}
        row.update({p: parameter_cell(v) for p, v in variant.params.items()})
        row.update({c: result[c] for c in STATUS_COLUMNS})
        clash = sorted(set(result["metrics"]) & set(row))
        if clash:
            raise ValueError(f"metric name(s) {clash} clash with parameter or row columns")
        row.update(result["metrics"])
        self.rows[variant.key] = row
        self.write()

    def frame(self) -> pd.DataFrame:
        rows = [self.rows[k] for k in sorted(self.rows)]
        df = pd.DataFrame(rows)
        if df.empty:
            return df
        first = list(ID_COLUMNS) + self.campaign.parameters() + list(STATUS_COLUMNS)
        first = [c for c in first if c in df.columns]
        return df[first + [c for c in df.columns if c not in first]]

    def write(self):
        tmp = self.path.with_suffix(".parquet.tmp")
        self.frame().to_parquet(tmp, engine="pyarrow", index=False)
        os.replace(tmp, self.path)


@dataclasses.dataclass
class CampaignRun:
    """What :func:`run_campaign` returns."""

    campaign: Campaign
    results: pd.DataFrame
    out_dir: pathlib.Path
    ran: int
    skipped: int
    dashboard_link: typing.Optional[str]


#: Most local worker processes per core: each holds its own Drake (a few hundred MB), and beyond the cores
#: they share them without running faster.
MAX_WORKERS_PER_CORE = 4


def check_workers(workers: typing.Optional[int]) -> None:
    """ValueError unless ``workers`` (local worker processes) is None or in [1, 4 per core of this machine]."""
    if workers is None:
        return
    limit = MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
    if not (isinstance(workers, int) and 1 <= workers <= limit):
        raise ValueError(f"workers = {workers!r}: must be in [1, {limit}] ({MAX_WORKERS_PER_CORE} per core of this "
                         "machine: each worker is a process with its own Drake); for more, start a Dask cluster "
                         "and give its scheduler")


#: How long the scheduler check waits for a TCP connection [s] (a handshake takes milliseconds, even far away).
SCHEDULER_PROBE_S = 5.0


def check_scheduler(address: typing.Optional[str]) -> None:
    """ValueError when a ``tcp://HOST:PORT`` scheduler address takes no TCP connection within
    :data:`SCHEDULER_PROBE_S` (nothing listens there, the host is unknown or unreachable, or nothing answers),
    so that neither Dask's connect timeout nor an output folder waits for it; any other address (another
    scheme, a malformed one) is left to Dask's connect."""
    reason = _unreachable(address) if address else None
    if reason:
        raise ValueError(f"scheduler {address}: cannot connect ({reason}); start one (`dask scheduler`) or "
                         "leave --scheduler out for a local cluster")


def _unreachable(address: str) -> typing.Optional[str]:
    """Why ``tcp://HOST:PORT`` takes no TCP connection, or None (it does, or the address is not of that form)."""
    import socket
    import urllib.parse
    parts = urllib.parse.urlsplit(address)
    try:
        host, port = parts.hostname, parts.port
    except ValueError:  # a port that is no number: Dask's parser says so
        return None
    if parts.scheme != "tcp" or not host or port is None:
        return None
    try:
        socket.create_connection((host, port), timeout=SCHEDULER_PROBE_S).close()
    except ConnectionRefusedError:
        return "connection refused: nothing listens there"
    except socket.gaierror as e:
        return f"unknown host {host!r}: {e.strerror}"
    except TimeoutError:   # socket.timeout is TimeoutError
        return f"no answer within {SCHEDULER_PROBE_S:g} s"
    except OSError as e:
        return e.strerror or str(e)
    return None


@contextlib.contextmanager
def dask_client(*, scheduler: typing.Optional[str] = None, workers: typing.Optional[int] = None,
                dashboard_address: typing.Optional[str] = ":8787", connect_timeout_s: float = 30.0):
    """A Dask client: of the scheduler at ``scheduler`` (tcp://HOST:PORT), else of a new LocalCluster with
    ``workers`` single-threaded worker processes (default: one per core), closed on exit."""
    from distributed import Client, LocalCluster
    if scheduler:
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=connect_timeout_s)
        except OSError as e:  # refused, unreachable or timed out
            raise ValueError(f"scheduler {scheduler}: cannot connect ({e}); start one (`dask scheduler`) or "
                             "leave --scheduler out for a local cluster") from None
        try:
            yield client
        finally:
            client.close()
        return
    check_workers(workers)
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=dashboard_address,
                      memory_limit=0) as cluster, Client(cluster, timeout=connect_timeout_s) as client:
        yield client


def plan(campaign: Campaign) -> typing.List[Variant]:
    """Every variant of ``campaign`` (its base scenario's config supplies list entries not varied)."""
    return variants(campaign, scenario_api(campaign.scenario, json.dumps(campaign.set), run=False))


def run_campaign(name_or_path, out_dir, *, client=None, scheduler: typing.Optional[str] = None,
                 workers: typing.Optional[int] = None, set_yaml: typing.Union[str, typing.Sequence[str]] = "",
                 samples: typing.Optional[int] = None, retry_failed: bool = False,
                 progress: typing.Optional[bool] = None,
                 wait_timeout_s: typing.Optional[float] = None, dashboard_address: typing.Optional[str] = ":8787",
                 on_row: typing.Optional[typing.Callable[[dict], None]] = None) -> CampaignRun:
    """Runs the unfinished variants of a campaign and returns every row of ``out_dir``.

    Args:
        name_or_path: a campaign file or shipped name (checked before anything runs).
        out_dir: DIR of results.parquet and campaign.yaml (a rerun resumes).
        client: a ``distributed.Client`` to use (else ``scheduler`` or a new LocalCluster of ``workers``).
        workers: the new LocalCluster's worker processes, in [1, 4 per core] (default: one per core).
        set_yaml: YAML merged over the base scenario of every variant (``--set``; a list is merged in order).
        samples: overrides the campaign's ``samples``.
        retry_failed: also rerun rows whose status is not ``ok``.
        progress: tqdm bar of done / failed / running and time left (default: on a terminal or notebook).
        wait_timeout_s: raise TimeoutError when no run finishes for this long (None: wait).
        on_row: called with each new row after it is on disk.
    """
    check_workers(workers)
    if client is None:
        check_scheduler(scheduler)
    campaign = load_campaign(name_or_path, set_yaml=set_yaml, samples=samples)
    every = plan(campaign)
    store = ResultStore(out_dir, campaign)
    done = store.finished(retry_failed)
    pending = [v for v in every if v.key not in done]
    link = None
    if pending:
        with contextlib.ExitStack() as stack:
            if client is None:
                client = stack.enter_context(dask_client(scheduler=scheduler, workers=workers,
                                                         dashboard_address=dashboard_address))
            link = client.dashboard_link
            _execute(client, campaign, pending, store, progress, wait_timeout_s, on_row)
    return CampaignRun(campaign=campaign, results=store.frame(), out_dir=store.dir, ran=len(pending),
                       skipped=len(every) - len(pending), dashboard_link=link)


def _execute(client, campaign, pending, store, progress, wait_timeout_s, on_row):
    from tqdm.auto import tqdm
    by_key = {}
    for v in pending:
        task = {"scenario": campaign.scenario, "overrides_yaml": v.overrides_yaml, "timeout_s": campaign.timeout_s}
        key = f"run_variant-{campaign.campaign}-g{v.grid_index}-s{v.sample}-{time.time_ns()}"
        by_key[key] = (client.submit(run_variant, task, key=key, pure=False), v)
    if progress is None:
        progress = sys.stderr.isatty() or "ipykernel" in sys.modules
    failed = 0
    bar = tqdm(total=len(pending), desc=campaign.campaign, unit="run", disable=not progress)
    try:
        for future in _completed([f for f, _ in by_key.values()], wait_timeout_s):
            variant = by_key[future.key][1]
            try:
                result = future.result()
            except Exception as e:  # noqa: BLE001 -- e.g. KilledWorker: the task took its workers down
                result = {"metrics": {}, "status": "error", "error": f"{type(e).__name__}: {e}",
                          "wall_time_s": math.nan, "worker": ""}
            store.add(variant, result)
            failed += result["status"] != "ok"
            bar.update(1)
            bar.set_postfix(failed=failed, running=min(sum(client.nthreads().values()), len(pending) - bar.n))
            if on_row is not None:
                on_row(store.rows[variant.key])
    finally:
        bar.close()
        for f, _ in by_key.values():
            if not f.done():
                f.cancel()


def _completed(futures, wait_timeout_s):
    """The futures as they finish; TimeoutError when none finishes for ``wait_timeout_s``."""
    from distributed import as_completed
    queue = as_completed(futures)
    last = time.monotonic()
    while not queue.is_empty():
        ready = queue.next_batch(block=False)
        if ready:
            last = time.monotonic()
            yield from ready
        elif wait_timeout_s is not None and time.monotonic() - last > wait_timeout_s:
            raise TimeoutError(f"no run finished within {wait_timeout_s} s")
        else:
            time.sleep(0.05)
