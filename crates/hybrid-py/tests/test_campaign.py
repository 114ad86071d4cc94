"""Robustness campaigns from Python: the same rows whatever the threads, the shards or the
executor (local, concurrent.futures processes, a Dask cluster), pickling, the tables with
and without pandas, the statistics against numpy, replay of a run, the errors.

Run with pytest after `pip install ./crates/hybrid-py -r crates/hybrid-py/tests/requirements.txt`.
"""

import _thread
import concurrent.futures
import multiprocessing
import os
import pickle
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import hybrid_attitude as ha

pd = pytest.importorskip("pandas")

REPO = Path(__file__).resolve().parents[3]

# The parameter columns of `quad_sim::campaign::columns`; the metric columns follow, the
# same as run_batch's (Metrics::scalars), in declaration order.
PARAMETER_COLUMNS = [
    "run", "group", "seed", "controller", "kind", "noise_kind", "noise_level", "delta",
    "yaw_error_deg", "rate_norm_rad_s", "initial_q_e_w", "initial_q_e_x", "initial_q_e_y",
    "initial_q_e_z", "initial_error_deg", "initial_rate_x_rad_s", "initial_rate_y_rad_s",
    "initial_rate_z_rad_s", "status", "success",
]

# A campaign with unsettled runs (inf settling times) next to settled ones: the 5 deg band
# under growing noise; the baseline misses it in some runs.
BAND5 = {
    "name": "band5",
    "description": "5 deg band under noise",
    "scenario": "yaw180_noise",
    "seeds": 20,
    "success": {"within_deg": 5},
    "noise": {"kind": "uniform", "level": [0.03, 0.1, 0.2]},  # some unsettled runs, some settled
}


@pytest.fixture(scope="module")
def yaw180():
    """yaw180_seeds with 30 seeds (60 runs) and its single-machine result."""
    c = ha.Campaign("yaw180_seeds", seeds=30)
    return c, c.run()


@pytest.fixture(scope="module")
def delta_sweep():
    """delta_sweep with 6 seeds (14 groups, 84 runs) and its single-machine result."""
    c = ha.Campaign.bundled("delta_sweep", seeds=6)
    return c, c.run()


def assert_same_result(a, b):
    """The same campaign, rows and statistics (NaN equal to NaN)."""
    assert a.campaign == b.campaign
    assert a == b
    pd.testing.assert_frame_equal(a.runs, b.runs, check_exact=True)
    pd.testing.assert_frame_equal(a.summary, b.summary, check_exact=True)
    assert a.failed == b.failed


# ------------------------------------------------------------------ the campaign


def test_campaign_properties(yaw180, delta_sweep):
    c, _ = yaw180
    assert (c.name, c.seeds, c.first_seed, len(c)) == ("yaw180_seeds", 30, 0, 60)
    assert c.source == "bundled:yaw180_seeds" and c.scenario_source == "bundled:yaw180_noise"
    assert c.criterion == {
        "within_deg": 10.0,
        "by_s": 2.5,
        "position_within_m": None,
        "describe": "within 10 deg of the setpoint from 2.5 s to the end",
    }
    assert [g["controller"] for g in c.groups] == ["baseline", "hybrid"]
    assert c.groups[1]["delta"] == 0.11 and c.groups[0]["delta"] is None
    assert c.groups[1]["runs"] == range(30, 60)
    assert c.swept == [] and c.run_key(31) == (1, 1)
    d, _ = delta_sweep
    assert d.swept == ["delta"] and len(d.groups) == 14 and len(d) == 84
    # 13 deltas for the hybrid, one group for the baseline (no delta)
    assert [g["delta"] for g in d.groups if g["kind"] == "hybrid"] == pytest.approx(
        np.linspace(0, 1.2, 13))
    assert sum(g["kind"] == "baseline" for g in d.groups) == 1
    assert d.groups[0]["describe"] == "delta 0"
    assert d.base_scenario.duration_s == 5.0  # the campaign's override
    # every form gives the same campaign; to_toml is self-contained
    same = [
        ha.Campaign("yaw180_seeds", seeds=30),
        ha.Campaign.from_toml(c.to_toml()),
        ha.Campaign(c.to_toml()),
        ha.Campaign("yaw180_seeds").with_seeds(30),
        ha.Campaign(c),
    ]
    for other in same:
        assert other == c and other.to_toml() == c.to_toml()
    assert ha.Campaign(c, seeds=5).seeds == 5 and c.seeds == 30
    names = [n for n, _ in ha.bundled_campaigns()]
    assert names == ["adversarial_band", "delta_sweep", "noise_sweep", "robustness_margins",
                     "uniform_so3", "wind_sweep", "yaw180_seeds"]
    assert "Campaign(\"yaw180_seeds\", 2 groups x 30 seeds = 60 runs" in repr(c)


def test_load_from_a_file_with_a_scenario_beside_it(tmp_path, yaw180):
    c, result = yaw180
    (tmp_path / "my.toml").write_text(ha.Scenario.bundled("yaw180_noise").to_toml())
    path = tmp_path / "camp.toml"
    path.write_text('name = "yaw180_seeds"\nscenario = "my.toml"\nseeds = 1000\n'
                    "[success]\nwithin_deg = 10\nby_s = 2.5\n")
    for loaded in (ha.Campaign.load(path, seeds=30), ha.Campaign(str(path), seeds=30),
                   ha.Campaign(path, seeds=30)):
        assert loaded.scenario_source == str(tmp_path / "my.toml")
        assert loaded.seeds == 30 and len(loaded) == 60
    # the description differs from the bundled file's: the runs do not
    other = ha.Campaign.load(path, seeds=30).run()
    pd.testing.assert_frame_equal(other.runs, result.runs)


def test_runs_table_columns_and_dtypes(yaw180):
    _, result = yaw180
    runs = result.runs
    assert isinstance(runs, pd.DataFrame) and len(runs) == len(result) == 60
    metric_columns = [k for k in ha.run_batch("yaw180_noise", seeds=[0])
                      if k not in ("param_set", "seed", "controller", "kind", "status")]
    assert list(runs.columns[: len(PARAMETER_COLUMNS)]) == PARAMETER_COLUMNS
    assert sorted(runs.columns[len(PARAMETER_COLUMNS):]) == sorted(metric_columns)
    assert list(runs["run"]) == list(range(60))
    assert list(runs["seed"]) == list(range(30)) * 2
    assert list(runs["controller"]) == ["baseline"] * 30 + ["hybrid"] * 30
    for name in ("run", "group", "seed", "jumps", "moment_sign_changes_yaw", "input_faults"):
        assert runs[name].dtype == np.int64, name
    for name in ("noise_level", "delta", "initial_q_e_w", "settle_time_10deg_s", "effort"):
        assert runs[name].dtype == np.float64, name
    assert runs["success"].dtype == bool
    assert pd.api.types.is_string_dtype(runs["controller"].dtype)
    assert runs["delta"].isna()[:30].all() and (runs["delta"][30:] == 0.11).all()
    assert (runs["noise_kind"] == "uniform").all() and (runs["status"] == "completed").all()
    # attitude plant: no position errors
    assert runs["pos_err_rms_m"].isna().all()
    # the yaw-180 setpoint from level: q_e(0) is a half turn about z
    assert np.allclose(runs["initial_error_deg"], 180.0)
    assert "CampaignResult(\"yaw180_seeds\", 60 of 60 runs, 2 groups" in repr(result)


def test_same_rows_whatever_the_threads(yaw180, delta_sweep):
    for c, result in (yaw180, delta_sweep):
        one = c.run(threads=1)
        two = c.run(threads=2)
        pd.testing.assert_frame_equal(one.runs, two.runs, check_exact=True)
        assert_same_result(one, result)
        assert_same_result(two, result)


def test_summary_statistics_against_numpy():
    c = ha.Campaign.from_dict(BAND5)
    result = c.run()
    runs, summary = result.runs, result.summary
    assert len(summary) == len(c.groups) == 6
    assert summary["settle_median_s"].notna().all()
    assert np.isinf(summary["settle_p95_s"]).any() and np.isfinite(summary["settle_p95_s"]).any()
    duration = c.base_scenario.duration_s
    for g, row in summary.iterrows():
        mine = runs[runs["group"] == g]
        assert row["runs"] == len(mine) == 20
        assert row["successes"] == mine["success"].sum()
        assert row["success_rate"] == mine["success"].mean()
        # settling into the criterion's band; inf for runs that never settle
        settle = mine["settle_time_5deg_s"].to_numpy()
        settle = np.where(np.isnan(settle), np.inf, settle)
        # numpy's linear quantile; numpy turns inf - inf into NaN, so the unsettled runs
        # go in as a huge finite time, and any quantile past the duration means "inf"
        finite = np.where(np.isinf(settle), 1e12, settle)
        for q, name in ((0.5, "settle_median_s"), (0.95, "settle_p95_s"), (1.0, "settle_max_s")):
            expected = np.quantile(finite, q)
            expected = np.inf if expected > duration else expected
            assert row[name] == pytest.approx(expected, rel=1e-12, abs=0), (g, name)
        assert row["final_err_max_deg"] == mine["final_att_err_deg"].max()
        worst = mine.loc[mine["final_att_err_deg"].idxmax()]
        assert (row["worst_run"], row["worst_seed"]) == (worst["run"], worst["seed"])
        assert row["jumps_mean"] == pytest.approx(mine["jumps"].mean(), rel=1e-12)
        assert row["jumps_median"] == np.median(mine["jumps"])
        assert row["jumps_max"] == mine["jumps"].max()
        assert row["jumped_share"] == (mine["jumps"] > 0).mean()
        signs = mine[[f"moment_sign_changes_{a}" for a in ("roll", "pitch", "yaw")]].sum(axis=1)
        assert row["sign_changes_median"] == np.median(signs)
        for metric, prefix in (("unwinding_deg", "unwinding"), ("error_rise_deg", "error_rise")):
            v = mine[metric].to_numpy()
            assert row[f"{prefix}_median_deg"] == pytest.approx(np.quantile(v, 0.5), rel=1e-12)
            assert row[f"{prefix}_p95_deg"] == pytest.approx(np.quantile(v, 0.95), rel=1e-12)
        assert row["long_way_share"] == (mine["error_rise_deg"] > 10.0).mean()
        failed = mine[~mine["success"]]
        assert row["failed"] == list(zip(failed["run"], failed["seed"]))
        assert row["failed_runs"] == len(failed) == row["runs"] - row["successes"]
        assert row["noise_level"] == mine["noise_level"].iloc[0]
    assert result.failed == list(zip(runs["run"][~runs["success"]], runs["seed"][~runs["success"]]))
    assert result.failed  # some runs fail: the statistics above saw inf


def test_replay_a_run_with_run(delta_sweep):
    c, result = delta_sweep
    runs = result.runs
    for i in (0, 7, 40, 83):
        scenario = c.scenario(i)
        assert scenario.seed == runs["seed"][i]
        assert scenario.controllers == [runs["controller"][i]]
        replay = ha.run(scenario)
        assert len(replay) == 1
        metrics = replay[0].metrics
        for key, value in metrics.items():
            if key == "jump_times_s":
                assert len(value) == runs["jumps"][i]
            elif isinstance(value, list):
                for axis, v in zip(("roll", "pitch", "yaw"), value):
                    assert runs[f"{key}_{axis}"][i] == v, (i, key, axis)
            elif value is None:
                assert np.isnan(runs[key][i]), (i, key)
            else:
                assert runs[key][i] == value, (i, key)
        # its initial attitude is the row's: q(0) = q_d(0) (x) q_e(0)
        q_e0 = replay[0].q_e[0]
        row_q_e0 = runs.loc[i, ["initial_q_e_w", "initial_q_e_x", "initial_q_e_y",
                                "initial_q_e_z"]].to_numpy(dtype=float)
        assert np.allclose(q_e0, row_q_e0, atol=1e-9) or np.allclose(q_e0, -row_q_e0, atol=1e-9)


# ------------------------------------------------------------------ shards, executors


@pytest.mark.parametrize("n", [1, 3, 7])
def test_shards_run_locally_and_merged_equal_the_whole(n, yaw180, delta_sweep):
    for c, whole in (yaw180, delta_sweep):
        shards = c.shards(n)
        assert len(shards) == n
        assert [s.index for s in shards] == list(range(n)) and {s.count for s in shards} == {n}
        assert shards[0].start == 0 and shards[-1].stop == len(c)
        assert all(a.stop == b.start for a, b in zip(shards, shards[1:]))
        assert sum(len(s) for s in shards) == len(c)
        parts = [ha.run_shard(s, threads=1) for s in shards]
        assert [len(p) for p in parts] == [len(s) for s in shards]
        assert all(p.is_complete == (n == 1) for p in parts)
        random.Random(n).shuffle(parts)  # any order
        merged = ha.merge(parts)
        assert merged.is_complete and len(merged) == len(c)
        assert_same_result(merged, whole)
    # more shards than runs: one run each
    tiny = ha.Campaign("yaw180_seeds", seeds=2)
    assert [len(s) for s in tiny.shards(10)] == [1, 1, 1, 1]


def test_pickling_round_trip(delta_sweep):
    c, result = delta_sweep
    shard = c.shards(3)[1]
    back = pickle.loads(pickle.dumps(shard))
    assert back == shard and hash(back) == hash(shard)
    assert (back.start, back.stop, back.index, back.count) == (shard.start, shard.stop, 1, 3)
    assert back.campaign_toml == c.to_toml() and back.campaign == c and back.name == "delta_sweep"
    assert "Shard(\"delta_sweep\", runs 28..56 of 84, 2/3)" == repr(shard)
    assert pickle.loads(pickle.dumps(c)) == c
    assert pickle.loads(pickle.dumps(c)).source == c.source
    for protocol in (2, pickle.HIGHEST_PROTOCOL):
        again = pickle.loads(pickle.dumps(result, protocol=protocol))
        assert_same_result(again, result)
        assert again.campaign.source == c.source
    part = ha.run_shard(shard)
    assert pickle.loads(pickle.dumps(part)) == part
    # the functions travel by reference
    assert pickle.loads(pickle.dumps(ha.run_shard)) is ha.run_shard
    assert pickle.loads(pickle.dumps(ha.merge)) is ha.merge
    # a shard is its TOML and its range
    assert ha.Shard(c.to_toml(), 28, 56, 1, 3) == shard


def test_concurrent_futures_process_pool(delta_sweep):
    c, whole = delta_sweep
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as ex:
        futures = [ex.submit(ha.run_shard, s, threads=1) for s in c.shards(5)]
        merged = ha.merge(f.result() for f in futures)
    assert_same_result(merged, whole)


def test_dask_local_cluster(delta_sweep):
    distributed = pytest.importorskip("distributed")
    c, whole = delta_sweep
    started = time.perf_counter()
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster, distributed.Client(cluster) as client:
        executor = client.get_executor()  # the concurrent.futures interface
        futures = [executor.submit(ha.run_shard, s, threads=1) for s in c.shards(6)]
        parts = [f.result() for f in futures]
        # the work was spread over the worker processes
        assert len(client.scheduler_info()["workers"]) == 2
    merged = ha.merge(parts)
    assert_same_result(merged, whole)
    print(f"dask: {time.perf_counter() - started:.1f} s with the cluster's start-up")


# ------------------------------------------------------------------ tables without pandas


def test_tables_without_pandas(monkeypatch, yaw180):
    _, result = yaw180
    frame, summary_frame = result.runs, result.summary
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    runs = result.runs
    assert isinstance(runs, dict) and list(runs) == list(frame.columns)
    for name, values in runs.items():
        assert isinstance(values, np.ndarray) and values.shape == (60,), name
        np.testing.assert_array_equal(values, frame[name].to_numpy(), err_msg=name)
    assert runs["seed"].dtype == np.int64 and runs["jumps"].dtype == np.int64
    assert runs["settle_time_5deg_s"].dtype == np.float64 and runs["success"].dtype == bool
    assert runs["controller"].dtype.kind == "U"
    summary = result.summary
    assert isinstance(summary, dict) and list(summary) == list(summary_frame.columns)
    for name, values in summary.items():
        if name == "failed":
            assert values.dtype == object and list(values) == list(summary_frame[name])
        else:
            np.testing.assert_array_equal(values, summary_frame[name].to_numpy(), err_msg=name)
    monkeypatch.undo()
    assert isinstance(result.runs_dict(), dict) and isinstance(result.summary_dict(), dict)


def test_empty_shard_tables():
    c = ha.Campaign("yaw180_seeds", seeds=2)
    empty = ha.run_shard(ha.Shard(c.to_toml(), 2, 2))
    assert len(empty) == 0 and not empty.is_complete
    runs = empty.runs
    assert list(runs.columns[: len(PARAMETER_COLUMNS)]) == PARAMETER_COLUMNS and len(runs) == 0
    assert list(empty.summary["runs"]) == [0, 0]


# ------------------------------------------------------------------ running


def test_progress_line_and_ctrl_c(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "tqdm", None)  # the plain line, tqdm or not
    ha.Campaign("yaw180_seeds", seeds=10).run(progress=True)
    err = capsys.readouterr().err
    assert "yaw180_seeds: 20/20 runs (100 %)" in err and err.endswith("\n")
    # Ctrl-C stops a long campaign within a run or so. Python's own SIGINT handler first: a
    # process started in the background by a non-interactive shell inherits SIGINT ignored,
    # and then interrupt_main() does nothing.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    c = ha.Campaign("uniform_so3", seeds=20000)  # 60000 runs of 5 s: a minute on 2 cores
    timer = threading.Timer(0.3, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            c.run(threads=2)
    finally:
        timer.cancel()  # never interrupt pytest itself
        signal.signal(signal.SIGINT, previous)
    assert time.perf_counter() - started < 2.0


def test_releases_the_gil():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    started = time.perf_counter()
    ha.run_campaign("yaw180_seeds", seeds=100)
    ended = time.perf_counter()
    stop.set()
    t.join()
    assert len([x for x in ticks if started < x < ended]) >= 5


# ------------------------------------------------------------------ errors


def test_bad_campaigns_raise_scenario_errors(tmp_path):
    with pytest.raises(ha.ScenarioError) as e:
        ha.Campaign("nope_not_here")
    assert str(e.value) == (
        "nope_not_here: no such file, and no bundled campaign of that name "
        "(`hybrid list` shows them)")
    assert isinstance(e.value, ValueError)
    with pytest.raises(ha.ScenarioError, match=r"nope: no bundled campaign .*have: .*yaw180_seeds"):
        ha.Campaign.bundled("nope")
    good = 'name = "x"\nscenario = "yaw180_noise"\nseeds = 3\n'
    path = tmp_path / "bad.toml"
    cases = {
        good.replace("seeds", "seedz"): r"unknown field `seedz`",
        good + "[success]\nwithin_deg = 7\n":
            r"bad\.toml: success\.within_deg: must be 5 or 10 \(the bands the metrics keep; got 7\)",
        good + "delta = -1\n": r"bad\.toml: delta\[0\]: must be >= 0 \(got -1\)",
        good.replace("yaw180_noise", "nope"):
            r"bad\.toml: scenario: `nope`: no such file in .* and no bundled scenario",
        good + "[initial_attitude]\nkind = \"error_band\"\nmin_error_deg = 10\n":
            r"bad\.toml: initial_attitude\.max_error_deg: missing",
        good + "[overrides]\nduration_s = -1\n": r"bad\.toml: overrides\.duration_s",
        good.replace("seeds = 3", "seeds = 3 =="): r"bad\.toml: TOML syntax error at line 3",
    }
    for text, message in cases.items():
        path.write_text(text)
        with pytest.raises(ha.ScenarioError, match=message):
            ha.Campaign.load(path)
    with pytest.raises(ha.ScenarioError, match=r"<string>: success\.by_s: must be in \[0, duration_s = 3\]"):
        ha.Campaign.from_toml(good + "[success]\nby_s = 9\n")
    with pytest.raises(ha.ScenarioError, match=r"<dict>: controllers"):
        ha.Campaign.from_dict({"name": "x", "scenario": "yaw180_noise", "seeds": 3,
                               "controllers": ["hybird"]})
    with pytest.raises(ha.ScenarioError, match=r"<dict>: missing field `seeds`"):
        ha.Campaign({"name": "x", "scenario": "yaw180_noise"})


def campaign_cli():
    """The `hybrid` binary (HYBRID_BIN, default target/debug/hybrid) if it has `campaign`."""
    path = Path(os.environ.get("HYBRID_BIN", REPO / "target" / "debug" / "hybrid"))
    if not path.is_file():
        pytest.skip(f"the hybrid binary is not built at {path} (set HYBRID_BIN)")
    if subprocess.run([str(path), "campaign", "--help"], capture_output=True).returncode != 0:
        pytest.skip(f"{path} has no `campaign` command")
    return str(path)


def test_the_cli_gives_the_same_errors_and_tables(tmp_path):
    hybrid = campaign_cli()
    good = 'name = "x"\nscenario = "yaw180_noise"\nseeds = 3\n'
    bad = tmp_path / "bad.toml"
    for text in (good.replace("seeds", "seedz"), good + "[success]\nwithin_deg = 7\n",
                 good + "delta = -1\n", good.replace("yaw180_noise", "nope")):
        bad.write_text(text)
        out = subprocess.run([hybrid, "campaign", str(bad), "-o", str(tmp_path / "o"), "-q"],
                             capture_output=True, text=True)
        assert out.returncode == 2
        with pytest.raises(ha.ScenarioError) as e:
            ha.Campaign(str(bad))
        assert str(e.value) == out.stderr.splitlines()[0].removeprefix("error: ")
    out = subprocess.run([hybrid, "campaign", "nope_not_here"], capture_output=True, text=True)
    with pytest.raises(ha.ScenarioError) as e:
        ha.Campaign("nope_not_here")
    assert str(e.value) == out.stderr.strip().removeprefix("error: ")
    # the CLI's runs.csv and summary.csv hold the same numbers as the tables here
    out_dir = tmp_path / "band5"
    (tmp_path / "band5.toml").write_text(ha.Campaign.from_dict(BAND5).to_toml())
    out = subprocess.run([hybrid, "campaign", str(tmp_path / "band5.toml"), "-o", str(out_dir),
                          "--no-plots", "-q"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    result = ha.Campaign.from_dict(BAND5).run()
    for name, mine in (("runs", result.runs), ("summary", result.summary)):
        theirs = pd.read_csv(out_dir / f"{name}.csv", keep_default_na=False,
                             na_values={c: [""] for c in mine.columns if c not in
                                        ("describe", "noise_kind", "controller", "kind",
                                         "failed_seeds")})
        common = [c for c in mine.columns if c != "failed"]
        assert list(theirs.columns[: len(common)]) == common, name
        for c in common:
            a, b = mine[c].to_numpy(), theirs[c].to_numpy()
            if a.dtype.kind == "f":
                np.testing.assert_array_equal(a, b.astype(float), err_msg=f"{name}.{c}")
            else:
                assert [str(x).lower() for x in a] == [str(x).lower() for x in b], f"{name}.{c}"


def test_the_cli_parquet_reads_in_pandas_as_the_runs_table(tmp_path):
    """An independent Parquet reader (pyarrow, through pandas) sees the CLI's runs.parquet
    as the same table: names, values, NaN as null, integer and boolean types."""
    pytest.importorskip("pyarrow")
    hybrid = campaign_cli()
    (tmp_path / "band5.toml").write_text(ha.Campaign.from_dict(BAND5).to_toml())
    out = subprocess.run([hybrid, "campaign", str(tmp_path / "band5.toml"), "-o",
                          str(tmp_path / "out"), "--format", "parquet", "--no-plots", "-q"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    theirs = pd.read_parquet(tmp_path / "out" / "runs.parquet")
    mine = ha.Campaign.from_dict(BAND5).run().runs
    assert list(theirs.columns) == list(mine.columns)
    assert len(theirs) == len(mine) == 3 * 2 * 20
    for c in mine.columns:
        a, b = mine[c].to_numpy(), theirs[c].to_numpy()
        if a.dtype.kind == "f":
            np.testing.assert_array_equal(a, b.astype(float), err_msg=c)  # null -> NaN
        else:
            # integers (Parquet: unsigned 64-bit; Python: int64), booleans, text
            kinds = {a.dtype.kind, b.dtype.kind}
            assert kinds <= set("iu") or kinds == {"b"} or kinds <= set("OUT"), (c, kinds)
            assert [str(x) for x in a] == [str(x) for x in b], c


def test_bad_arguments_name_the_argument(yaw180):
    c, _ = yaw180
    for bad, kind, message in (
        (0, ValueError, r"seeds: must be >= 1 \(got 0\)"),
        (-3, ValueError, r"seeds: must be >= 1 \(got -3\)"),
        ("30", TypeError, r"seeds: expected an int, got str"),
        (2.5, TypeError, r"seeds: expected an int, got float"),
        (True, TypeError, r"seeds: expected an int, got bool"),
    ):
        with pytest.raises(kind, match=message):
            ha.Campaign("yaw180_seeds", seeds=bad)
        with pytest.raises(kind, match=message):
            ha.run_campaign("yaw180_seeds", seeds=bad)
    assert ha.Campaign("yaw180_seeds", seeds=np.int64(4)).seeds == 4
    with pytest.raises(ValueError, match=r"threads: must be >= 1 \(got 0\)"):
        c.run(threads=0)
    with pytest.raises(ValueError, match=r"n: must be >= 1"):
        c.shards(0)
    with pytest.raises(ValueError, match=r"run: no run 60 \(the campaign has 60 runs, 0 to 59\)"):
        c.scenario(60)
    with pytest.raises(ValueError, match=r"run: must be >= 0"):
        c.scenario(-1)
    with pytest.raises(TypeError, match=r"campaign: expected a path, a bundled campaign name"):
        ha.Campaign(42)
    with pytest.raises(TypeError, match=r"shard: expected a Shard, got Campaign"):
        ha.run_shard(c)
    with pytest.raises(ValueError, match=r"start, stop: runs 50\.\.70 are not within the campaign's 0\.\.60"):
        ha.Shard(c.to_toml(), 50, 70)
    with pytest.raises(ValueError, match=r"index: must be < count = 2 \(got 2\)"):
        ha.Shard(c.to_toml(), 0, 1, 2, 2)


def test_merge_errors(yaw180):
    c, _ = yaw180
    parts = [ha.run_shard(s) for s in c.shards(4)]
    with pytest.raises(ValueError, match=r"do not make up campaign yaw180_seeds \(60 runs, got 45\): run 15 is missing"):
        ha.merge([parts[0], parts[2], parts[3]])
    with pytest.raises(ValueError, match=r"\(60 runs, got 75\): run 30 is there twice"):
        ha.merge(parts + [parts[2]])
    other = ha.run_shard(ha.Campaign("delta_sweep", seeds=1).shards(1)[0])
    with pytest.raises(ValueError, match=r"results\[4\]: from campaign \"delta_sweep\", not \"yaw180_seeds\""):
        ha.merge(parts + [other])
    more_seeds = ha.run_shard(ha.Campaign("yaw180_seeds", seeds=31).shards(1)[0])
    with pytest.raises(ValueError, match=r"results\[1\]: from another version of campaign \"yaw180_seeds\""):
        ha.merge([parts[0], more_seeds])
    with pytest.raises(ValueError, match=r"results: must not be empty"):
        ha.merge([])
    with pytest.raises(TypeError, match=r"results\[1\]: expected a CampaignResult, got int"):
        ha.merge([parts[0], 3])
    with pytest.raises(TypeError, match=r"results: expected an iterable of CampaignResult, got int"):
        ha.merge(3)
