"""Hostile input from Python: a record past the memory budget, a name that would leave its
output directory, a campaign past the budget: `ScenarioError` naming the field, never an
abort of the interpreter."""

import pytest

import hybrid_attitude as ha

SHORT = {
    "name": "short",
    "duration_s": 0.05,
    "plant": {"kind": "antx_attitude"},
    "reference": {"kind": "hold", "attitude_euler_deg": [0, 0, 90]},
    "controllers": [{"kind": "baseline"}],
}


def test_a_record_past_the_budget_raises_instead_of_aborting():
    with pytest.raises(ha.ScenarioError, match=r"short: duration_s: recording 1000000000 plant steps.*memory budget"):
        ha.run(dict(SHORT, duration_s=1e6))


def test_the_budget_is_settable_and_checked(monkeypatch):
    monkeypatch.setenv("HYBRID_MEMORY_BUDGET", "1KiB")
    with pytest.raises(ha.ScenarioError, match=r"memory budget of 1\.0 KiB"):
        ha.run(SHORT)
    monkeypatch.setenv("HYBRID_MEMORY_BUDGET", "a lot")
    with pytest.raises(ha.ScenarioError, match="is not a size"):
        ha.run(SHORT)
    monkeypatch.delenv("HYBRID_MEMORY_BUDGET")
    assert ha.run(SHORT)["baseline"].metrics["att_err_max_deg"] > 0


@pytest.mark.parametrize("name", ["../up", "/abs", ".hidden", "a\x00b", "n" * 201, ""])
def test_names_that_would_leave_their_directory_are_refused(name):
    with pytest.raises(ha.ScenarioError, match="name: must be 1 to 200 letters, digits"):
        ha.Scenario.from_dict(dict(SHORT, name=name))


def test_a_campaign_past_the_budget_raises(monkeypatch, tmp_path):
    (tmp_path / "short.toml").write_text(ha.Scenario.from_dict(SHORT).to_toml())
    (tmp_path / "c.toml").write_text(
        'name = "c"\nscenario = "short.toml"\nseeds = 1000\n[success]\nwithin_deg = 10\nby_s = 0.05\n'
    )
    monkeypatch.setenv("HYBRID_MEMORY_BUDGET", "100KiB")
    with pytest.raises(ha.ScenarioError, match="seeds: 1000 runs would keep"):
        ha.run_campaign(str(tmp_path / "c.toml"))
