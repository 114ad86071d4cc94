"""PX4 flight logs from Python: `ulog_params` gives what `hybrid params` prints, and its
controller dict flies in a scenario dict; `replay` gives what `hybrid replay` prints, with
numpy arrays per replayed sample."""

from pathlib import Path

import pytest

import hybrid_attitude as ha

DATA = Path(__file__).resolve().parents[2] / "hybrid-ulog" / "tests" / "data"


def test_ulog_params_give_the_logs_gains_ready_for_a_scenario():
    p = ha.ulog_params(DATA / "sample_log_small.ulg")
    assert p["px4_version"] == "v1.11.2" and p["airframe"] == 13014.0
    assert p["law"] == "quaternion"
    c = p["controller"]
    assert c["kp"] == [6.5, 6.5, 2.8] and c["yaw_weight"] == 0.4
    assert p["toml"].startswith("# From ") and 'kind = "baseline"' in p["toml"]
    runs = ha.run({
        "name": "from_log", "duration_s": 1.0,
        "plant": {"kind": "antx_attitude"},
        "reference": {"kind": "hold", "attitude_euler_deg": [0, 0, 10]},
        "controllers": [c],
    })
    assert runs["px4_log"].metrics["final_att_err_deg"] < 10.0
    old = ha.ulog_params(str(DATA / "sample.ulg"))
    assert old["law"] == "legacy_dcm" and "yaw_weight" not in old["controller"]
    assert "MC_RR_INT_LIM" in old["missing"]
    assert p["rates"] == {"rate_loop_hz": 400.0, "attitude_loop_hz": 200.0}
    assert old["rates"] == {}


def test_a_bad_log_raises_scenario_error_naming_it(tmp_path):
    bad = tmp_path / "bad.ulg"
    bad.write_bytes(b"not a log")
    with pytest.raises(ha.ScenarioError, match=r"bad\.ulg.*not a ULog file"):
        ha.ulog_params(bad)


def test_replay_gives_the_cli_table_and_arrays(tmp_path):
    import json
    import subprocess

    import numpy as np

    r = ha.replay(DATA / "sample_log_small.ulg")
    assert r.semantics == "quaternion-v1.11" and len(r) == 319
    assert r.logged.shape == (319, 3) and r.q.shape == (319, 4)
    assert r.t_s.shape == (319,) and np.all(np.diff(r.t_s) > 0)
    s = r.summary
    assert s["semantics"] == "quaternion-v1.11" and s["fresh_samples"] == 44
    # The fresh samples match PX4 exactly; the others lag its 10 Hz setpoint.
    fresh = (r.attitude_age_s <= 0.005) & (r.setpoint_age_s <= 0.005)
    assert fresh.sum() == 44
    assert np.abs(r.replayed[fresh] - r.logged[fresh]).max() < 1e-6
    share = np.mean(np.abs(r.replayed - r.logged) <= 1e-3, axis=0)
    assert np.allclose(share, [a["within_tolerance"] for a in s["agreement"]])
    np.testing.assert_array_equal(r.replayed, r.baseline)

    # The same table as the command prints.
    import os
    exe = os.environ.get("HYBRID_BIN")
    if exe:
        out = subprocess.run(
            [exe, "replay", str(DATA / "sample_log_small.ulg"), "--no-log"],
            capture_output=True, text=True, check=True,
        ).stdout
        assert out.rstrip("\n") == r.table

    # The adversarial flip: the hybrid keeps its sign where the baseline's flips.
    a = ha.replay(DATA / "synthetic_adversarial.ulg", delta=0.11)
    assert np.count_nonzero(np.diff(a.baseline_sign)) > 1200
    assert a.jumped.sum() == 0 and np.all(a.h == a.h[0])
    assert a.summary["hybrid"]["samples_sign_differs"] == np.count_nonzero(a.h != a.baseline_sign)

    path = tmp_path / "overlay.mcap"
    a.write_mcap(path)
    assert path.read_bytes()[:8] == b"\x89MCAP0\r\n"
    json.dumps(s)  # plain JSON types


def test_replay_errors_name_the_argument_or_the_file(tmp_path):
    with pytest.raises(ha.ScenarioError, match="semantics: unknown"):
        ha.replay(DATA / "sample.ulg", semantics="px4")
    with pytest.raises(ha.ScenarioError, match="delta"):
        ha.replay(DATA / "sample.ulg", delta=-1)
    with pytest.raises(ha.ScenarioError, match=r"sample\.ulg.*MC_YAW_WEIGHT"):
        ha.replay(DATA / "sample.ulg", semantics="quaternion")
    cut = tmp_path / "cut.ulg"
    cut.write_bytes((DATA / "sample_log_small.ulg").read_bytes()[:400000])
    with pytest.raises(ha.ScenarioError, match="allow_truncated=True"):
        ha.replay(cut)
    assert ha.replay(cut, allow_truncated=True).summary["complete"] is False
