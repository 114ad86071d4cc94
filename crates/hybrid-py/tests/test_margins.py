"""Disturbances, sweeps of any scenario path and margins by search, from Python (issue 17):
the scenario keys and campaign axes are the file's, the margin search is the CLI's (the same
table, byte for byte)."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import hybrid_attitude as ha

REPO = Path(__file__).resolve().parents[3]

HOVER = {
    "name": "hover_wind",
    "duration_s": 4.0,
    "plant": {"kind": "quadrotor", "rotor_drag_kg_s": 0.08},
    "trajectory": {"kind": "hold", "position_ned_m": [0, 0, -1.5]},
    "controllers": [{"kind": "baseline"}],
}


def test_disturbance_keys_act_and_bad_ones_name_their_field():
    calm = ha.run(HOVER)["baseline"]
    windy = ha.run({**HOVER, "disturbances": {"wind": {"mean_ned_m_s": [3, 0, 0]}}})["baseline"]
    # the wind pushes the hovering vehicle north before the position loop catches it
    assert windy.position[:, 0].max() > 0.05
    assert np.abs(calm.position[:, 0]).max() < 1e-9
    with pytest.raises(ha.ScenarioError, match=r"disturbances\.actuator\.motor_faults\[0\]\.motor"):
        ha.run({**HOVER, "disturbances": {"actuator": {"motor_faults": [
            {"motor": 7, "efficiency": 0.5}]}}})
    with pytest.raises(ha.ScenarioError, match=r"disturbances\.wind.*only for plant kind"):
        ha.run({**ha.Scenario.bundled("yaw180_noise").to_dict(),
                "disturbances": {"wind": {"mean_ned_m_s": [1, 0, 0]}}})


def test_a_sweep_of_any_scenario_path_makes_groups():
    c = ha.Campaign({
        "name": "delay_sweep", "scenario": "yaw180_noise", "seeds": 2,
        "controllers": ["hybrid"],
        "sweep": {"disturbances.actuator.delay_s": [0.0, 0.01, 0.02]},
    })
    assert c.swept == ["disturbances.actuator.delay_s"]
    delays = [g["parameters"]["disturbances.actuator.delay_s"] for g in c.groups]
    assert delays == [0.0, 0.01, 0.02]
    runs = c.run().runs_dict()
    assert list(runs["disturbances.actuator.delay_s"]) == [0.0, 0.0, 0.01, 0.01, 0.02, 0.02]
    with pytest.raises(ha.ScenarioError, match=r'sweep\."disturbances\.actuator\.delay_s"'):
        ha.Campaign({"name": "bad", "scenario": "yaw180_noise", "seeds": 1,
                     "sweep": {"disturbances.actuator.delay_s": [0.0025]}})


def test_margins_from_python_are_the_cli_table(tmp_path):
    m = ha.margins("robustness_margins", seeds=2)
    assert "MarginResult" in repr(m)
    families = [f["name"] for f in m.campaign.margin_families]
    assert families == ["noise", "adversarial", "delay", "wind", "inertia", "motor_loss"]
    seeds = m.seeds_dict()
    assert len(seeds["margin"]) == 6 * 3 * 2
    assert set(seeds["bracket"]) <= {"within", "below", "above"}
    hybrid = m.margins("adversarial", "hybrid")
    baseline = m.margins("adversarial", "baseline")
    assert hybrid.shape == (2,) and np.all(hybrid > baseline)
    summary = {(s["family"], s["controller"]): s for s in m.summary}
    assert summary[("delay", "hybrid")]["unit"] == "s"
    with pytest.raises(ValueError, match="family: no `gust`"):
        m.margins("gust", "hybrid")
    with pytest.raises(ValueError, match=r"no \[\[margins\]\]"):
        ha.Campaign("yaw180_seeds").margins()
    hybrid_bin = Path(os.environ.get("HYBRID_BIN", REPO / "target" / "debug" / "hybrid"))
    if not hybrid_bin.is_file():
        pytest.skip(f"the hybrid binary is not built at {hybrid_bin} (set HYBRID_BIN)")
    out = subprocess.run(
        [str(hybrid_bin), "margins", "robustness_margins", "--seeds", "2", "-q", "--no-plots",
         "-o", str(tmp_path / "m")],
        capture_output=True, text=True, check=True)
    assert m.table in out.stdout
    csv = (tmp_path / "m" / "margins.csv").read_text().splitlines()
    assert csv[0] == "family,parameter,group,controller,seed,margin,bracket,runs"
    assert len(csv) == 1 + 36


def test_plot_margins_draws_a_panel_per_family(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    m = ha.Campaign({
        "name": "two", "scenario": "adversarial_noise", "seeds": 2,
        "success": {"within_deg": 10},
        "margins": [
            {"name": "adversarial", "parameter": "noise.attitude.alpha",
             "from": 0.0, "to": 0.3, "resolution": 0.01},
            {"name": "delay", "parameter": "disturbances.actuator.delay_s",
             "from": 0.0, "to": 0.1, "resolution": 0.002, "unit": "s"},
        ],
    }).margins()
    for kind in ("box", "survival"):
        fig = ha.plot_margins(m, kind=kind)
        assert len(fig.axes) == 2
        fig.savefig(tmp_path / f"{kind}.png")
        assert (tmp_path / f"{kind}.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="kind"):
        ha.plot_margins(m, kind="violin")
