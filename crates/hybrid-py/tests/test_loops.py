"""Loop analysis from Python: the same figures as `hybrid loops --json`, Bode data as numpy."""

import json
import os
import subprocess

import numpy as np
import pytest

import hybrid_attitude as ha


def test_loops_figures_and_arrays():
    res = ha.loops("antx_tracking")
    assert list(res) == ["antx_hybrid_pid", "baseline"]
    pid = res["antx_hybrid_pid"]
    assert pid["kind"] == "antx_hybrid_pid" and pid["stable"] and not pid["coupled"]
    roll = pid["axes"]["roll"]
    assert abs(roll["rate"]["crossover_rad_s"] - 45.0) < 1.0  # C_d B
    att = roll["attitude"]
    for key in ("frequency_rad_s", "magnitude_db", "phase_deg"):
        assert isinstance(att[key], np.ndarray) and att[key].dtype == np.float64
        assert att[key].shape == att["frequency_rad_s"].shape
    # the Bode data pass through 0 dB at the crossover
    wc = att["crossover_rad_s"]
    assert abs(np.interp(np.log(wc), np.log(att["frequency_rad_s"]), att["magnitude_db"])) < 0.1
    s = roll["poles"]["s"]
    assert s.dtype == np.complex128
    slow = s[np.argmin(np.abs(s))]
    assert abs(slow.real + 0.055) < 0.02 and abs(abs(slow.imag) - 2.92) < 0.1
    assert att["delay_margin_s"] == pytest.approx(att["phase_margin_deg"] / 180 * np.pi / wc)


def test_loops_selection_and_errors():
    res = ha.loops("yaw180_noise", controllers=["hybrid"])
    assert list(res) == ["hybrid"]
    assert res["hybrid"]["axes"]["yaw"]["rate"]["crossover_rad_s"] > 30
    with pytest.raises(ha.ScenarioError, match="nope"):
        ha.loops("yaw180_noise", controllers=["nope"])
    with pytest.raises(ha.ScenarioError):
        ha.loops("no_such_scenario")


@pytest.mark.skipif("HYBRID_BIN" not in os.environ, reason="needs the hybrid binary")
def test_loops_equal_the_cli_json():
    out = subprocess.run(
        [os.environ["HYBRID_BIN"], "loops", "yaw180_noise", "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    doc = json.loads(out)
    py = ha.loops("yaw180_noise")
    for c in doc["controllers"]:
        for a in c["axes"]:
            for name in ("rate", "attitude"):
                for key, value in a[name].items():
                    if key != "loop":
                        assert py[c["label"]]["axes"][a["axis"]][name][key] == value


def test_the_plants_assumption_travels_with_the_figures():
    # The identified ANT-X model's yaw axis is ours, not the lab's: said beside the figures.
    out = subprocess.run(
        [os.environ["HYBRID_BIN"], "loops", "yaw180_noise", "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    doc = json.loads(out)
    py = ha.loops("yaw180_noise")
    for c in doc["controllers"]:
        note = c["plant_assumption"]
        assert "B_z = 163.9 rad/s^2" in note and "our assumption" in note
        assert py[c["label"]]["plant_assumption"] == note
    # a rigid body has nothing assumed
    assert all(c["plant_assumption"] is None for c in ha.loops("mayhew_stabilization").values())
