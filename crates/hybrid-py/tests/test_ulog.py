"""A PX4 flight log's tuning from Python: `ulog_params` gives what `hybrid params` prints,
and its controller dict flies in a scenario dict."""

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


def test_a_bad_log_raises_scenario_error_naming_it(tmp_path):
    bad = tmp_path / "bad.ulg"
    bad.write_bytes(b"not a log")
    with pytest.raises(ha.ScenarioError, match=r"bad\.ulg.*not a ULog file"):
        ha.ulog_params(bad)
