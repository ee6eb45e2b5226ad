"""Campaign engine: spec checks, variant draws, rows, Dask runs on 1 / 2 local workers and on a real
``dask scheduler`` + ``dask worker`` pair, a killed worker, Ctrl-C and resume, the summary.

Engine runs use ``ch2_hover_constant_wind`` cut to 1.5 s (a fraction of a second of wall time per run);
every wait has a timeout.
"""

import io
import json
import os
import pathlib
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from drake_hri import scenarios
from drake_hri.campaign import (ResultStore, add_derived, load_campaign, run_campaign, run_variant, statistics,
                                variants, write_summary)
from drake_hri.campaign import engine
from drake_hri.campaign.spec import deep_merge, field_value, nested_overrides

PYTHON = sys.executable
DASK = str(pathlib.Path(sys.executable).parent / "dask")
WAIT_S = 120.0
#: Columns measured on the wall clock (the rest of a row is a function of the campaign alone).
WALL_CLOCK = ("wall_time_s", "worker")

BASE_SET = """
set:
  duration_s: 1.5
  vehicles:
    compensated:
      disturbances: [!WrenchStep {t_start_s: 0.5, force_N: [1.0, 0.0, 0.0], frame: H}]
      measurement: {noise: {position_m: 0.001, velocity_mps: 0.005}}
    uncompensated:
      disturbances: [!WrenchStep {t_start_s: 0.5, force_N: [1.0, 0.0, 0.0], frame: H}]
  analysis: {disturbance_start_s: 0.5, steady_after_s: 0.3}
"""
C = "vehicles.compensated."


def write_campaign(tmp_path, body: str, name: str = "engine_check") -> pathlib.Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"campaign: {name}\nscenario: ch2_hover_constant_wind\n" + BASE_SET + body)
    return path


TWENTY = f"""
seed: 11
samples: 10
grid:
  {C}observer.gains_per_s: [[5, 5, 5, 5, 5, 5], [10, 10, 10, 10, 10, 10]]
random:
  {C}measurement.noise.attitude_rad: {{uniform: [0.0, 0.002]}}
  {C}reference.position_m.2: {{uniform: [0.8, 1.2]}}
"""
GAINS, NOISE, ALTITUDE = (C + "observer.gains_per_s", C + "measurement.noise.attitude_rad",
                          C + "reference.position_m.2")


def deterministic(df: pd.DataFrame) -> pd.DataFrame:
    cols = [c for c in df.columns if c not in WALL_CLOCK and not c.startswith("real_time_factor")]
    return df[cols].sort_values(["grid_index", "sample"]).reset_index(drop=True)


# --------------------------------------------------------------------------------------------------
# Campaign files, paths and draws (no runs)
# --------------------------------------------------------------------------------------------------
def test_unknown_paths_are_refused_naming_them(tmp_path):
    for body, named in ((f"grid: {{{C}observer.gainz_per_s: [1]}}", C + "observer.gainz_per_s"),
                        (f"random: {{{C}measurement.noize.seed: {{uniform: [0, 1]}}}}", "noize"),
                        ("random: {vehicles.compensatd.observer.period_s: {uniform: [0, 1]}}", "compensatd"),
                        ("seed_path: noise.seed", "noise.seed"),
                        (f"grid: {{{C}disturbances.1.force_N: [[1, 0, 0]]}}", "no entry 1"),
                        (f"grid: {{{C}reference.position_m.3: [1.0]}}", C + "reference.position_m.3")):
        path = write_campaign(tmp_path, body + "\n")
        with pytest.raises(ValueError, match=named.replace(".", r"\.")):
            run_campaign(path, tmp_path / "out", workers=1)
        assert not (tmp_path / "out").exists(), "refused before anything ran or was written"


def test_malformed_campaigns_are_refused(tmp_path):
    for body, message in (("samples: 0", "samples"),
                          ("random: {duration_s: {uniform: [1]}}", "two entries"),
                          ("random: {duration_s: {gauss: [0, 1]}}", "one of"),
                          ("random: {duration_s: {uniform: [2, 1]}}", "low <= high"),
                          ("grid: {duration_s: []}", "non-empty"),
                          ("sweeps: 3", "unknown campaign key"),
                          # the seed path gridded: it ran, the campaign's own seed overwrote the value, and the
                          # results table then failed on two random_seed columns, losing the rows
                          ("grid: {random_seed: [1, 2]}", "campaign path 'random_seed': the campaign sets it itself"),
                          ("seed_path: null\ngrid: {status: {values: [1, 2], paths: [random_seed]}}",
                           r"campaign parameters \['status'\]: the results table has columns of those names")):
        with pytest.raises(ValueError, match=message):
            load_campaign(write_campaign(tmp_path, body + "\n"))


def test_field_paths_and_overrides_follow_the_typed_config():
    config = scenarios.load("ch2_hover_constant_wind")
    loop = config.vehicles["compensated"]
    assert field_value(config, GAINS) == loop.observer.gains_per_s
    assert field_value(config, ALTITUDE) == loop.reference.position_m[2]
    assert field_value(config, C + "splitter.period_s") is None  # an Optional record that is None has fields
    over = nested_overrides({ALTITUDE: 1.5, C + "observer.period_s": 0.01, "random_seed": 3}, config)
    assert over == {"vehicles": {"compensated": {"reference": {"position_m": loop.reference.position_m[:2] + [1.5]},
                                                 "observer": {"period_s": 0.01}}}, "random_seed": 3}
    merged = scenarios.load("ch2_hover_constant_wind", overrides_yaml=json.dumps(over))
    assert merged.vehicles["compensated"].observer.period_s == 0.01 and merged.random_seed == 3
    assert merged.vehicles["compensated"].observer.gains_per_s == loop.observer.gains_per_s
    assert deep_merge({"a": {"b": 1, "c": 2}, "d": 1}, {"a": {"b": 3}}) == {"a": {"b": 3, "c": 2}, "d": 1}


def test_variants_are_paired_stable_and_inside_their_distributions(tmp_path):
    path = write_campaign(tmp_path, TWENTY)
    campaign = load_campaign(path)
    config = scenarios.load("ch2_hover_constant_wind")
    vs = variants(campaign, config)
    assert len(vs) == 20 and [v.key for v in vs] == [(g, s) for g in range(2) for s in range(10)]
    by_key = {v.key: v for v in vs}
    for s in range(10):  # the same sample draws the same values and seed at every grid point
        a, b = by_key[(0, s)], by_key[(1, s)]
        assert a.random_seed == b.random_seed
        assert a.params[NOISE] == b.params[NOISE]
        assert a.params[GAINS] == [5] * 6 and b.params[GAINS] == [10] * 6
    assert len({v.random_seed for v in vs}) == 10
    for v in vs:
        assert 0.0 <= v.params[NOISE] <= 0.002 and 0.8 <= v.params[ALTITUDE] <= 1.2
        over = json.loads(v.overrides_yaml)
        assert over["random_seed"] == v.random_seed
        assert over["vehicles"]["compensated"]["measurement"] == {
            "noise": {"position_m": 0.001, "velocity_mps": 0.005, "attitude_rad": v.params[NOISE]}}
    more = variants(load_campaign(path, samples=30), config)
    assert [m for m in more if m.key in by_key] == vs, "more samples leave the existing variants unchanged"
    draws = np.array([m.params[ALTITUDE] for m in more])
    assert len(set(draws)) == 30


def test_one_parameter_can_set_several_fields(tmp_path):
    path = write_campaign(tmp_path, """
random:
  gain:
    uniform: [5.0, 10.0]
    paths: [vehicles.compensated.observer.gains_per_s.0, vehicles.uncompensated.observer.gains_per_s.0]
""")
    campaign = load_campaign(path, samples=3)
    for v in variants(campaign, scenarios.load("ch2_hover_constant_wind", overrides_yaml=json.dumps(campaign.set))):
        loops = json.loads(v.overrides_yaml)["vehicles"]
        assert loops["compensated"]["observer"]["gains_per_s"] == [v.params["gain"]] + [10.0] * 5
        assert loops["uncompensated"]["observer"]["gains_per_s"] == [v.params["gain"]] + [10.0] * 5
    assert load_campaign(path).resolved()["random"]["gain"]["paths"][1].startswith("vehicles.uncompensated")
    with pytest.raises(ValueError, match="more than one parameter"):
        load_campaign(write_campaign(tmp_path, f"""
grid:
  {GAINS}: [[5, 5, 5, 5, 5, 5]]
  both: {{values: [[6, 6, 6, 6, 6, 6]], paths: [{GAINS}]}}
"""))


# --------------------------------------------------------------------------------------------------
# One row
# --------------------------------------------------------------------------------------------------
def task(overrides: dict, timeout_s=None, scenario="ch2_hover_constant_wind"):
    return {"scenario": scenario, "overrides_yaml": json.dumps(overrides), "timeout_s": timeout_s}


def test_a_bad_value_is_an_error_row_naming_the_field():
    row = run_variant(task({"vehicles": {"compensated": {"observer": {"gains_per_s": [-5.0] * 6}}}}))
    assert row["status"] == "error" and GAINS in row["error"]
    assert row["metrics"] == {}


def test_a_nan_metric_is_an_error_row(monkeypatch):
    monkeypatch.setattr(engine, "scenario_api", lambda *a, **k: {"a": 1.0, "b": float("nan"), "c": None})
    row = run_variant(task({}))
    assert row["status"] == "error" and "['b']" in row["error"] and row["metrics"]["a"] == 1.0


def test_a_run_that_stopped_early_is_an_error_row(monkeypatch):
    class Partial:  # what scenarios.run returns when a system raised mid-run (the logs up to then kept)
        metrics, figures, partial, simulated_s = {"a": 1.0}, {}, True, 0.25
        error = "ValueError: NearHoverController: non-finite state"
    monkeypatch.setattr(scenarios, "run", lambda *a, **k: Partial())
    row = run_variant(task({}))
    assert row["status"] == "error" and "t = 0.25 s" in row["error"] and "non-finite state" in row["error"]


def test_a_run_past_its_timeout_is_a_timeout_row():
    t0 = time.perf_counter()
    row = run_variant(task({"duration_s": 1000.0}, timeout_s=1.0))
    assert row["status"] == "timeout" and "timeout_s = 1.0" in row["error"]
    assert 1.0 <= row["wall_time_s"] < 10.0 and time.perf_counter() - t0 < 10.0


def test_a_row_equals_a_direct_run():
    overrides = {"duration_s": 1.5, "random_seed": 5, "analysis": {"disturbance_start_s": 0.5},
                 "vehicles": {"compensated": {"measurement": {"noise": {"position_m": 0.001}}}}}
    row = run_variant(task(overrides))
    direct = scenarios.run("ch2_hover_constant_wind", overrides_yaml=json.dumps(overrides)).metrics
    assert row["status"] == "ok" and set(row["metrics"]) == set(direct)
    for k, v in direct.items():
        if not k.startswith("real_time_factor"):
            assert row["metrics"][k] == v, k


# --------------------------------------------------------------------------------------------------
# Dask: local clusters and a real scheduler + workers
# --------------------------------------------------------------------------------------------------
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ExternalCluster:
    """``dask scheduler`` and ``dask worker --no-nanny --nthreads 1`` processes on 127.0.0.1, each worker
    having run a short variant (so a campaign's timeout times its runs, not a worker's first imports)."""

    def __init__(self, num_workers: int, log_dir: pathlib.Path):
        from distributed import Client
        self.address = f"tcp://127.0.0.1:{free_port()}"
        port = self.address.rsplit(":", 1)[1]
        self.logs = []
        self.scheduler = self._start([DASK, "scheduler", "--host", "127.0.0.1", "--port", port,
                                      "--no-dashboard"], log_dir / "scheduler.log")
        self.workers = [self._start([DASK, "worker", self.address, "--nthreads", "1", "--no-nanny",
                                     "--host", "127.0.0.1", "--no-dashboard", "--memory-limit", "0"],
                                    log_dir / f"worker{i}.log") for i in range(num_workers)]
        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(num_workers, timeout=60)
            client.run(run_variant, task({"duration_s": 0.1}))  # every worker has imported and loaded the kernels

    def _start(self, cmd, log_path):
        log = open(log_path, "w")
        self.logs.append(log)
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)

    def stop(self):
        """The workers first, while the scheduler still answers their goodbye (terminated together, a worker
        waits 15 s for the gone scheduler before it exits), then the scheduler."""
        for group in (self.workers, [self.scheduler]):
            for p in group:
                if p.poll() is None:
                    p.terminate()
            for p in group:
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=15)
        for log in self.logs:
            log.close()


@pytest.fixture(scope="module")
def external_pair(tmp_path_factory):
    cluster = ExternalCluster(2, tmp_path_factory.mktemp("dask_logs"))
    yield cluster
    cluster.stop()


def test_twenty_variants_give_the_same_rows_on_1_and_2_workers_and_a_real_cluster(tmp_path, external_pair):
    path = write_campaign(tmp_path, TWENTY)
    runs = {
        "1 worker": run_campaign(path, tmp_path / "w1", workers=1, dashboard_address=":0",
                                 wait_timeout_s=WAIT_S),
        "2 workers": run_campaign(path, tmp_path / "w2", workers=2, dashboard_address=":0",
                                  wait_timeout_s=WAIT_S),
        "scheduler + workers": run_campaign(path, tmp_path / "ext", scheduler=external_pair.address,
                                            wait_timeout_s=WAIT_S),
    }
    ref = deterministic(runs["1 worker"].results)
    assert len(ref) == 20 and set(ref["status"]) == {"ok"}
    for name, run in runs.items():
        assert run.ran == 20 and run.skipped == 0
        on_disk = pd.read_parquet(run.out_dir / "results.parquet")
        pd.testing.assert_frame_equal(deterministic(on_disk), ref, check_exact=True, obj=name)
    assert len(set(runs["2 workers"].results["worker"])) == 2
    assert len(set(runs["scheduler + workers"].results["worker"])) == 2
    # A row is the direct run of its variant: the overrides rebuilt by hand from the row's columns.
    row = ref.iloc[13]
    overrides = deep_merge(load_campaign(path).set, {"random_seed": int(row["random_seed"]), "vehicles": {
        "compensated": {"observer": {"gains_per_s": json.loads(row[GAINS])},
                        "measurement": {"noise": {"attitude_rad": row[NOISE]}},
                        "reference": {"position_m": [0.0, 0.0, row[ALTITUDE]]}}}})
    direct = scenarios.run("ch2_hover_constant_wind", overrides_yaml=json.dumps(overrides)).metrics
    for k, v in direct.items():
        if not k.startswith("real_time_factor"):
            assert row[k] == v, k
    # The parquet columns: one per parameter and per metric, named as they are.
    assert {"campaign", "random_seed", "status", GAINS, NOISE, ALTITUDE} | set(direct) <= \
        set(ref.columns) | {"real_time_factor", "real_time_factor_cpu"}


def test_bad_values_and_timeouts_are_rows_and_the_others_finish(tmp_path, external_pair):
    path = write_campaign(tmp_path, f"""
samples: 2
timeout_s: 5.0
grid:
  {GAINS}: [[5, 5, 5, 5, 5, 5], [-5, 5, 5, 5, 5, 5]]
  duration_s: [1.5, 5000.0]
""")
    run = run_campaign(path, tmp_path / "out", scheduler=external_pair.address, wait_timeout_s=WAIT_S)
    df = run.results.set_index(["grid_index", "sample"])
    assert len(df) == 8
    assert (df.loc[0, "status"] == "ok").all()
    assert (df.loc[1, "status"] == "timeout").all() and (df.loc[1, "wall_time_s"] < 60.0).all()
    for g in (2, 3):
        assert (df.loc[g, "status"] == "error").all()
        assert df.loc[g, "error"].str.contains(GAINS, regex=False).all()


def test_ctrl_c_keeps_the_finished_rows_and_the_rerun_runs_only_the_missing_ones(tmp_path, external_pair):
    path = write_campaign(tmp_path, "samples: 12\n")
    out = tmp_path / "out"
    cmd = [PYTHON, "-m", "drake_hri.campaign", "sweep", str(path), "--out", str(out), "--scheduler",
           external_pair.address, "--no-progress"]
    # The sweep gets Ctrl-C as a user's terminal would deliver it: under a shell that started the tests in the
    # background, SIGINT is ignored and a child would inherit that (Python then installs no KeyboardInterrupt).
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline and proc.poll() is None:
        # One read of the file's bytes: the sweep replaces it (os.replace) after every row, and pyarrow opening the
        # path twice could read the footer of one version and the pages of the next.
        if (out / "results.parquet").exists() and \
                len(pd.read_parquet(io.BytesIO((out / "results.parquet").read_bytes()))) >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    before = pd.read_parquet(out / "results.parquet")
    assert proc.returncode == 130, stderr
    assert 3 <= len(before) < 12 and set(before["status"]) == {"ok"}
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=WAIT_S)
    assert rerun.returncode == 0, rerun.stderr
    assert f"ran {12 - len(before)}, skipped {len(before)} finished" in rerun.stdout
    after = pd.read_parquet(out / "results.parquet")
    assert len(after) == 12 and set(after["status"]) == {"ok"}
    kept = after.merge(before, on=["grid_index", "sample"], suffixes=("", "_before"))
    assert len(kept) == len(before) and (kept["wall_time_s"] == kept["wall_time_s_before"]).all()
    assert (out / "summary.html").exists()


def test_drake_hri_sweep_runs_and_refuses(tmp_path, external_pair, capsys):
    from drake_hri.cli import main
    good = write_campaign(tmp_path, "samples: 2\n")
    assert main(["sweep", str(good), "--out", str(tmp_path / "out"), "--scheduler", external_pair.address,
                 "--no-progress", "--set", "{duration_s: 1.6}"]) == 0
    df = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert len(df) == 2 and set(df["status"]) == {"ok"} and (tmp_path / "out" / "summary.html").exists()
    assert json.loads(df["random_seed"].to_json(orient="values")) == [v.random_seed for v in variants(
        load_campaign(good), scenarios.load("ch2_hover_constant_wind"))]
    bad = write_campaign(tmp_path, f"grid: {{{C}observer.gainz: [1]}}\n", name="bad")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "bad"), "--workers", "1"]) == 2
    assert "gainz" in capsys.readouterr().err and not (tmp_path / "bad").exists()


def test_sweep_refuses_a_bad_file_folder_set_or_scheduler_naming_it(tmp_path, capsys):
    """Exit 2 and one line naming the input, before any cluster starts; none of these gave that before."""
    from drake_hri.cli import main
    good = write_campaign(tmp_path, "samples: 1\n")
    (tmp_path / "binary.yaml").write_bytes(bytes(range(256)))
    (tmp_path / "syntax.yaml").write_text("campaign: c\nscenario: [\n")
    (tmp_path / "a_file").write_text("not a folder\n")
    for argv, fragment in (([str(tmp_path / "binary.yaml")], "binary.yaml: cannot be read as UTF-8 text"),
                           ([str(tmp_path / "syntax.yaml")], "syntax.yaml:3:1: not valid YAML"),
                           ([str(good), "--set", "{{{"], "--set:1:4: not valid YAML"),
                           ([str(good), "--set", "duration_s: 1.0", "--set", "{{{"], "--set #2:1:4: not valid YAML"),
                           ([str(good), "--out", str(tmp_path / "a_file")], "a_file: exists and is not a folder")):
        assert main(["sweep", *argv]) == 2
        err = capsys.readouterr().err
        assert fragment in err and "Traceback" not in err, err
    limit = engine.MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
    for workers in (0, limit + 1):  # 1000 local processes, each with its own Drake, would exhaust the memory
        assert main(["sweep", str(good), "--out", str(tmp_path / "w"), "--workers", str(workers)]) == 2
        assert f"workers = {workers}: must be in [1, {limit}]" in capsys.readouterr().err
        assert not (tmp_path / "w").exists()
    # A port nobody listens on refuses the connection: said at once, not after Dask's connect timeout (60 s
    # here); an address Dask cannot reach in its timeout is refused once the timeout is over.
    start = time.monotonic()
    with pytest.raises(ValueError, match=r"scheduler tcp://127\.0\.0\.1:1: cannot connect \(connection refused"
                                         r".* leave --scheduler out"):
        with engine.dask_client(scheduler="tcp://127.0.0.1:1", connect_timeout_s=60.0):
            pass
    assert time.monotonic() - start < 30.0
    assert main(["sweep", str(good), "--out", str(tmp_path / "s"), "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "connection refused" in capsys.readouterr().err and not (tmp_path / "s").exists()
    with pytest.raises(ValueError, match=r"scheduler tcp://192\.0\.2\.1:8786: cannot connect .* leave --scheduler out"):
        with engine.dask_client(scheduler="tcp://192.0.2.1:8786", connect_timeout_s=1.0):  # TEST-NET-1: no route
            pass


def test_a_scheduler_that_does_not_answer_or_an_unknown_host_is_said_before_dask_waits(tmp_path, capsys,
                                                                                    monkeypatch):
    """A listener whose backlog is full drops the handshake (as a firewall that drops packets does): no answer
    within the probe's time, said before Dask's own 30 s connect timeout and before an output folder; an
    unknown host is said at once."""
    from drake_hri.campaign.command import main
    monkeypatch.setattr(engine, "SCHEDULER_PROBE_S", 0.5)
    good = write_campaign(tmp_path, TWENTY)
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(0)
        port = server.getsockname()[1]
        waiting = [socket.socket() for _ in range(3)]   # never accepted: they fill the backlog
        for s in waiting:
            s.setblocking(False)
            s.connect_ex(("127.0.0.1", port))
        time.sleep(0.2)
        start = time.monotonic()
        assert main(["sweep", str(good), "--out", str(tmp_path / "s"), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
        assert time.monotonic() - start < 5.0
        for s in waiting:
            s.close()
    err = capsys.readouterr().err
    assert f"scheduler tcp://127.0.0.1:{port}: cannot connect (no answer within 0.5 s)" in err, err
    assert "Traceback" not in err and not (tmp_path / "s").exists()
    with pytest.raises(ValueError, match=r"cannot connect \(unknown host 'no-such-host\.invalid'"):
        engine.check_scheduler("tcp://no-such-host.invalid:8786")


def test_a_killed_worker_loses_only_its_run_in_flight(tmp_path):
    cluster = ExternalCluster(2, tmp_path)
    try:
        path = write_campaign(tmp_path, "samples: 12\n")
        out = tmp_path / "out"
        seen = {}

        def kill_second_worker_after_two_rows(row):
            if len(pd.read_parquet(out / "results.parquet")) == 2 and not seen:
                seen["rows"] = pd.read_parquet(out / "results.parquet")
                os.kill(cluster.workers[1].pid, signal.SIGKILL)
                cluster.workers[1].wait(timeout=15)

        run = run_campaign(path, out, scheduler=cluster.address, wait_timeout_s=WAIT_S,
                           on_row=kill_second_worker_after_two_rows)
        assert cluster.workers[1].poll() is not None and cluster.workers[0].poll() is None
        df = run.results
        assert len(df) == 12 and set(df["status"]) == {"ok"} and run.ran == 12
        kept = df.merge(seen["rows"], on=["grid_index", "sample"], suffixes=("", "_before"))
        assert len(kept) == 2 and (kept["wall_time_s"] == kept["wall_time_s_before"]).all()
        assert run_campaign(path, out, scheduler=cluster.address, wait_timeout_s=WAIT_S).ran == 0
    finally:
        cluster.stop()


def test_set_given_several_times_is_merged_in_order_over_the_campaigns_set(tmp_path):
    path = write_campaign(tmp_path, "")
    texts = ["duration_s: 2.0", "{vehicles: {compensated: {measurement: {noise: {position_m: 0.002}}}}}",
             "duration_s: 2.5"]
    overlay = load_campaign(path, set_yaml=texts).set
    assert overlay["duration_s"] == 2.5
    assert overlay["vehicles"]["compensated"]["measurement"]["noise"] == {"position_m": 0.002, "velocity_mps": 0.005}
    assert overlay["vehicles"]["compensated"]["disturbances"][0]["force_N"] == [1.0, 0.0, 0.0]  # the file's, kept


def test_a_changed_campaign_is_not_mixed_into_old_rows(tmp_path):
    path = write_campaign(tmp_path, "")
    campaign = load_campaign(path)
    ResultStore(tmp_path / "out", campaign)
    ResultStore(tmp_path / "out", load_campaign(path, samples=5))  # more samples: the same campaign
    with pytest.raises(ValueError, match="different campaign"):
        ResultStore(tmp_path / "out", load_campaign(path, set_yaml="duration_s: 2.0"))


# --------------------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------------------
def test_summary_statistics_derived_columns_and_files(tmp_path):
    path = write_campaign(tmp_path, TWENTY + """
derived:
  fast_estimate: estimate_time_constant_s < 0.15
  error_per_gain: max_position_error_compensated_m / `vehicles.compensated.measurement.noise.attitude_rad`
  missing: no_such_metric * 2
""")
    campaign = load_campaign(path)
    rng = np.random.default_rng(0)
    rows = []
    for v in variants(campaign, scenarios.load("ch2_hover_constant_wind")):
        rows.append({"campaign": campaign.campaign, "grid_index": v.grid_index, "sample": v.sample,
                     "random_seed": v.random_seed, GAINS: json.dumps(v.params[GAINS]),
                     NOISE: v.params[NOISE], ALTITUDE: v.params[ALTITUDE],
                     "status": "error" if v.sample == 9 else "ok", "error": "", "wall_time_s": 0.1,
                     "worker": "w", "estimate_time_constant_s": rng.uniform(0.1, 0.2),
                     "max_position_error_compensated_m": rng.uniform(0.01, 0.05)})
    df = pd.DataFrame(rows)
    derived, notes = add_derived(campaign, df)
    assert len(notes) == 1 and "missing" in notes[0]
    stats = statistics(campaign, derived).set_index(["group", "metric"])
    for g, gains in enumerate(([5] * 6, [10] * 6)):
        ok = df[(df["grid_index"] == g) & (df["status"] == "ok")]
        label = f"{GAINS}={json.dumps(gains)}"
        tau = ok["estimate_time_constant_s"].to_numpy()
        s = stats.loc[(label, "estimate_time_constant_s")]
        assert s["n"] == 9 and s["mean"] == pytest.approx(tau.mean()) and s["min"] == tau.min()
        assert s["std"] == pytest.approx(tau.std(ddof=1)) and s["max"] == tau.max()
        assert stats.loc[(label, "fast_estimate"), "mean"] == pytest.approx(np.mean(tau < 0.15))
        ratio = ok["max_position_error_compensated_m"] / ok[NOISE]
        assert stats.loc[(label, "error_per_gain"), "max"] == pytest.approx(ratio.max())
    html = write_summary(campaign, df, tmp_path / "summary").read_text()
    assert "estimate_time_constant_s" in html and "Failures" in html and "missing" in html
    assert (tmp_path / "summary" / "plots" / "estimate_time_constant_s.png").stat().st_size > 1000
    assert (tmp_path / "summary" / "summary.csv").exists()
