"""The simulator from Python: the same engine as the `hybrid` command.

Run with pytest after `pip install ./crates/hybrid-py`; `HYBRID_BIN` names the `hybrid`
binary used for the comparisons with the CLI (default: target/debug/hybrid).
"""

import json
import math
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import hybrid_attitude as ha

REPO = Path(__file__).resolve().parents[3]
SHORT = """
name = "short"
duration_s = 1.5
[plant]
kind = "antx_attitude"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 90]
[[controllers]]
kind = "baseline"
[[controllers]]
kind = "hybrid"
delta = 0.11
"""


def hybrid_bin():
    path = Path(os.environ.get("HYBRID_BIN", REPO / "target" / "debug" / "hybrid"))
    if not path.is_file():
        pytest.skip(f"the hybrid binary is not built at {path} (set HYBRID_BIN)")
    return str(path)


def cli(*args):
    return subprocess.run([hybrid_bin(), *args], capture_output=True, text=True)


def test_every_signal_has_its_shape_and_dtype():
    runs = ha.run("yaw180_noise")
    assert runs.labels == ["baseline", "hybrid"]
    assert len(runs) == 2
    n = 3000  # 3 s at 1 kHz
    for r in runs:
        assert r.t.shape == (n,) and r.t.dtype == np.float64
        assert r.t[1] - r.t[0] == pytest.approx(1e-3)
        for name in ("q", "q_meas", "q_d", "q_e", "q_e_meas"):
            q = getattr(r, name)
            assert q.shape == (n, 4) and q.dtype == np.float64
            np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
        for name in ("euler", "euler_d", "omega", "omega_meas", "omega_d", "rate_sp", "command"):
            assert getattr(r, name).shape == (n, 3), name
        assert r.h.dtype == np.int8 and set(np.unique(r.h)) <= {-1, 1}
        assert r.att_err.shape == (n,)
        # attitude plant: no position columns
        assert r.position.shape == (0, 3) and r.motor_thrust.shape == (0, 4)
        assert set(r.signals) == set(ha.SIGNALS)
        # [w, x, y, z]: the setpoint is yaw 180 deg from level, q_d = +-(0, 0, 0, 1)
        np.testing.assert_allclose(np.abs(r.q_d[0]), [0, 0, 0, 1], atol=1e-12)
        assert r.jump_times.shape == (r.metrics["jumps"],)
        np.testing.assert_array_equal(r.jump_counts, np.arange(1, r.metrics["jumps"] + 1))
        assert list(r.jump_times) == r.metrics["jump_times_s"]
        assert r.command_kind == "moments"
    # the thesis' claim in this scenario: the baseline's sign chatters, the hybrid's does not
    # (6 switches in the first 56 ms on the identified ANT-X plant; 71 on the stand-in)
    assert runs["baseline"].metrics["jumps"] > 3
    assert runs["hybrid"].metrics["jumps"] == 0


def test_quadrotor_runs_have_position_columns():
    text = (REPO / "scenarios" / "antx_yaw_step.toml").read_text()
    runs = ha.run(text.replace("duration_s = ", "duration_s = 1.0 #"), controllers=["hybrid"])
    r = runs[0]
    assert r.position.shape == (1000, 3)
    assert r.motor_thrust.shape == (1000, 4)
    # hover at -1.5 m NED (1.5 m up), each motor near m g / 4
    assert r.position[0, 2] == pytest.approx(-1.5)
    assert r.motor_thrust[0].mean() == pytest.approx(0.5886, rel=1e-3)


def test_metrics_equal_the_cli_json():
    for name in ("yaw180_noise", "su_tracking"):
        out = cli("run", name, "--json", "--no-log", "--quiet")
        assert out.returncode == 0, out.stderr
        assert ha.run(name).report() == json.loads(out.stdout), name
    # with a seed and a controller subset too
    out = cli("run", "adversarial_noise", "--json", "--no-log", "--seed", "5", "-c", "hybrid")
    assert out.returncode == 0, out.stderr
    py = ha.run("adversarial_noise", seed=5, controllers=["hybrid"]).report()
    assert py == json.loads(out.stdout)


def test_same_seed_same_arrays_other_seed_other_noise():
    a = ha.run("yaw180_noise", seed=11)
    b = ha.run("yaw180_noise", seed=11)
    c = ha.run("yaw180_noise", seed=12)
    np.testing.assert_array_equal(a["hybrid"].q_meas, b["hybrid"].q_meas)
    assert a.report() == b.report()
    assert not np.array_equal(a["hybrid"].q_meas, c["hybrid"].q_meas)
    # both controllers of a run see the same noise realization
    assert a.scenario.seed == 11 and a["baseline"].seed == 11


def test_scenario_forms_agree():
    path = REPO / "scenarios" / "yaw180_noise.toml"
    by_name = ha.run("yaw180_noise").report()
    by_path = ha.run(path).report()
    by_text = ha.run(path.read_text()).report()
    by_dict = ha.run(ha.Scenario.load(path).to_dict()).report()
    for other in (by_path, by_text, by_dict):
        assert other["runs"] == by_name["runs"]
    assert by_path["source"] == str(path)
    assert by_text["source"] == "<string>"
    assert by_dict["source"] == "<dict>"
    s = ha.Scenario.from_toml(SHORT)
    assert (s.name, s.seed, s.duration_s, s.plant_hz, s.controllers) == (
        "short", 0, 1.5, 1000, ["baseline", "hybrid"])
    assert s.with_seed(4).seed == 4
    assert ha.Scenario.from_toml(s.to_toml()).to_dict() == s.to_dict()
    names = [n for n, _ in ha.bundled_scenarios()]
    assert "yaw180_noise" in names and len(names) == 11


def test_batch_rows_equal_single_runs_whatever_the_threads():
    seeds = [1, 2, 3, 4]
    one = ha.run_batch("yaw180_noise", seeds=seeds, threads=1)
    two = ha.run_batch("yaw180_noise", seeds=seeds, threads=2)
    assert one.keys() == two.keys()
    for k in one:
        np.testing.assert_array_equal(one[k], two[k], err_msg=k)
    assert list(one["seed"]) == [1, 1, 2, 2, 3, 3, 4, 4]
    assert list(one["controller"]) == ["baseline", "hybrid"] * 4
    assert one["seed"].dtype == np.uint64 and one["jumps"].dtype == np.int64
    for i, seed in enumerate(seeds):
        runs = ha.run("yaw180_noise", seed=seed)
        for j, r in enumerate(runs):
            row = 2 * i + j
            for key, value in r.metrics.items():
                if isinstance(value, list) and len(value) == 3:
                    for axis, v in zip(("roll", "pitch", "yaw"), value):
                        assert one[f"{key}_{axis}"][row] == v
                elif isinstance(value, list):
                    continue
                elif value is None:
                    assert math.isnan(one[key][row]), key
                else:
                    assert one[key][row] == value, key


def test_batch_over_parameter_sets():
    tab = ha.run_batch(
        SHORT,
        overrides=[{"controllers[1].delta": 0.0}, {"controllers.1.delta": 1.5}],
        controllers=["hybrid"],
    )
    assert list(tab["param_set"]) == [0, 1]
    assert list(tab["controller"]) == ["hybrid", "hybrid"]
    assert (tab["status"] == "completed").all()
    with pytest.raises(ha.ScenarioError, match=r"overrides\[0\]: controllers\[1\]\.delta"):
        ha.run_batch(SHORT, overrides=[{"controllers[1].delta": float("nan")}])
    with pytest.raises(ha.ScenarioError, match=r"index 5 out of range"):
        ha.run_batch(SHORT, overrides=[{"controllers[5].delta": 0.2}])


def test_batch_releases_the_gil():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    started = time.perf_counter()
    ha.run_batch("yaw180_noise", seeds=range(40))
    ended = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if started < x < ended]
    # the counting thread kept running while Rust worked
    assert len(during) >= 5, (len(during), ended - started)


def test_errors_carry_the_cli_messages(tmp_path):
    bad = tmp_path / "bad.toml"
    cases = {
        "syntax": SHORT.replace("delta = 0.11", "delta = = 0.11"),
        "unknown": SHORT.replace("delta = 0.11", "deltaa = 0.11"),
        "nan": SHORT.replace("delta = 0.11", "delta = nan"),
        "range": SHORT.replace("delta = 0.11", "delta = -0.5"),
        "type": SHORT.replace("duration_s = 1.5", 'duration_s = "long"'),
    }
    for case, text in cases.items():
        bad.write_text(text)
        out = cli("check", str(bad))
        assert out.returncode == 2
        message = out.stderr.splitlines()[0].removeprefix("error: ")
        with pytest.raises(ha.ScenarioError) as e:
            ha.run(str(bad))
        assert str(e.value) == message, case
        assert isinstance(e.value, ValueError)
    out = cli("run", "nope_not_here", "--no-log")
    with pytest.raises(ha.ScenarioError) as e:
        ha.run("nope_not_here")
    assert str(e.value) == out.stderr.strip().removeprefix("error: ")
    with pytest.raises(ha.ScenarioError, match="no such controller"):
        ha.run(SHORT, controllers=["hybird"])
    with pytest.raises(TypeError, match="scenario: expected a path"):
        ha.run(42)
    with pytest.raises(ha.ScenarioError, match=r"<dict>: .*duration_s"):
        ha.run({"name": "x"})
    with pytest.raises(ha.ScenarioError, match=r"<dict>: plant: cannot be given as a"):
        ha.run({"name": "x", "plant": object()})


def test_write_mcap_writes_the_cli_log(tmp_path):
    mcap_reader = pytest.importorskip("mcap.reader")
    runs = ha.run("yaw180_noise")
    path = tmp_path / "sub" / "y.mcap"
    n = runs.write_mcap(path)
    assert path.is_file() and n > 8000
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f, validate_crcs=True)
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        assert reader.get_summary().statistics.message_count == n
    assert json.loads(attachments["metrics.json"]) == runs.report()
    # the CLI's log of the same run, written as it ran, is the same file, byte for byte,
    # in either format
    cli_log = tmp_path / "cli.mcap"
    out = cli("run", "yaw180_noise", "-o", str(cli_log), "--quiet")
    assert out.returncode == 0, out.stderr
    assert cli_log.read_bytes() == path.read_bytes()
    out = cli("run", "yaw180_noise", "-o", str(cli_log), "--quiet", "--log-format", "json",
              "--compression", "lz4", "--chunk-size", "65536")
    assert out.returncode == 0, out.stderr
    runs.write_mcap(path, log_format="json", compression="lz4", chunk_size=65536)
    assert cli_log.read_bytes() == path.read_bytes()
    with open(path, "rb") as f:
        channels = mcap_reader.make_reader(f).get_summary().channels.values()
        assert {c.message_encoding for c in channels} == {"json"}
    with pytest.raises(ValueError, match="truth_hz: must be a positive number of Hz"):
        runs.write_mcap(tmp_path / "z.mcap", truth_hz=0)
    with pytest.raises(ValueError, match="compression: compression `gzip` is not one of"):
        runs.write_mcap(tmp_path / "z.mcap", compression="gzip")
    with pytest.raises(ValueError, match="log_format: log format `xml`"):
        runs.write_mcap(tmp_path / "z.mcap", log_format="xml")
    with pytest.raises(ValueError, match="compression_level: compression level 23"):
        runs.write_mcap(tmp_path / "z.mcap", compression_level=23)
    with pytest.raises(ValueError, match="chunk_size: chunk size 0 bytes"):
        runs.write_mcap(tmp_path / "z.mcap", chunk_size=0)
    assert not (tmp_path / "z.mcap").exists()


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs (needs root: skipped elsewhere), unmounted afterwards."""
    mount = tmp_path / "disk"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                          capture_output=True)
    if done.returncode != 0:
        # CI runs as root and sets HYBRID_REQUIRE_MOUNT: there the test must run
        assert "HYBRID_REQUIRE_MOUNT" not in os.environ, done.stderr
        pytest.skip("cannot mount a tmpfs here (needs root)")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


def test_write_mcap_refuses_a_log_larger_than_its_disk(small_disk):
    import errno
    runs = ha.run("antx_circle")  # about 4.7 MB of log
    path = small_disk / "c.mcap"
    with pytest.raises(OSError, match=r"c\.mcap: the log needs about .* MB and its file "
                       r"system has 1\.0 MB free; write it elsewhere") as e:
        runs.write_mcap(path)
    assert e.value.errno == errno.ENOSPC
    assert e.value.filename == str(path)
    assert list(small_disk.iterdir()) == []
