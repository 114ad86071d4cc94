"""Robust hybrid attitude control for multirotors: the hybrid-attitude engine from Python.

The same Rust engine as the ``hybrid`` command, not a re-implementation:

>>> import hybrid_attitude as ha
>>> runs = ha.run("yaw180_noise")            # a bundled name, a path, TOML text or a dict
>>> runs["hybrid"].metrics["jumps"]
0
>>> runs["baseline"].q.shape                 # (N, 4), [w, x, y, z], body -> NED
(3000, 4)

Robustness campaigns (``scenarios/campaigns/``: one scenario over seeds, initial attitudes,
initial rates, noise and ``delta``) run in Rust on every core, or as picklable shards on any
executor (Dask, Ray, ``concurrent.futures``)::

    result = ha.run_campaign("yaw180_seeds", seeds=100)     # every core of this machine
    result.summary[["controller", "success_rate", "settle_median_s", "jumps_mean"]]
    shards = ha.Campaign("delta_sweep").shards(8)
    result = ha.merge(executor.map(ha.run_shard, shards))   # any executor, then one table

Margins by search (a campaign's ``[[margins]]``: per controller, the harshest level of a
disturbance or fault it survives, seed by seed)::

    m = ha.margins("robustness_margins", seeds=8)
    print(m.table)                                   # median [p10, p90] per controller
    m.seeds                                          # one row per family, group and seed
    ha.plot_margins(m).savefig("margins.png")        # matplotlib: a box per controller

Your own controller in our loop: any object with a ``level`` (``"moments"``, ``"rates"``,
``"attitude"``, ``"motors"``) and ``step(obs) -> commands``, called once per rate-loop tick
with arrays for every vehicle of the batch (``obs["q"]`` is ``(N, 4)``), runs wherever a
built-in law does, mixed with them::

    runs = ha.run("yaw180_noise", external={"mine": MyLaw()})      # beside baseline, hybrid
    ha.run_campaign("yaw180_seeds", seeds=100, external=MyLaw())    # the same tables
    ha.margins("robustness_margins", external=MyLaw())               # the same margin table

Gymnasium environments (``import hybrid_attitude.gym``; ``gymnasium.make_vec`` gives one
Rust engine for all vehicles): see ``hybrid_attitude.gym``.

Conventions: NED inertial frame, FRD body frame, quaternions ``[w, x, y, z]`` (Hamilton)
rotating body vectors into NED, attitude error ``q_e = q_d^-1 q``; SI units (rad, rad/s,
m, s); arrays are float64.
"""

import os as _os
import typing as _t

from ._core import (
    SIGNALS,
    AntxHybridPid,
    Campaign,
    CampaignResult,
    Cascade,
    HybridPidLike,
    HybridTorque,
    MarginResult,
    ReferenceFilter,
    ReplayResult,
    RunResult,
    Runs,
    Scenario,
    ScenarioError,
    Shard,
    VecEnv,
    __version__,
    bundled_campaigns,
    bundled_scenarios,
    loops,
    merge,
    replay,
    run,
    run_batch,
    run_shard,
    ulog_params,
)
from ._plots import plot_margins

__all__ = [
    "SIGNALS",
    "AntxHybridPid",
    "Campaign",
    "CampaignResult",
    "Cascade",
    "HybridPidLike",
    "HybridTorque",
    "MarginResult",
    "ReferenceFilter",
    "ReplayResult",
    "RunResult",
    "Runs",
    "Scenario",
    "ScenarioError",
    "Shard",
    "VecEnv",
    "__version__",
    "bundled_campaigns",
    "bundled_scenarios",
    "loops",
    "margins",
    "merge",
    "plot_margins",
    "replay",
    "run",
    "run_batch",
    "run_campaign",
    "run_shard",
    "ulog_params",
]


def run_campaign(
    campaign: _t.Union[Campaign, str, "_os.PathLike[str]", _t.Mapping[str, _t.Any]],
    *,
    seeds: _t.Optional[int] = None,
    threads: _t.Optional[int] = None,
    progress: bool = False,
    external: _t.Any = None,
) -> CampaignResult:
    """Run a whole campaign on this machine: ``Campaign(campaign, seeds=seeds).run(...)``.

    ``campaign``: a ``Campaign``, a path, a bundled campaign name (``bundled_campaigns()``),
    TOML text or a dict of the TOML structure. ``seeds`` replaces the seed count per group;
    ``threads`` defaults to one per core (the rows do not depend on it); ``progress`` shows
    a progress bar (tqdm if installed). The GIL is released while the runs go; Ctrl-C stops
    them and raises ``KeyboardInterrupt``. ``external``: Python controllers (as ``run``'s),
    each a group of the campaign beside its own controllers.
    """
    return Campaign(campaign, seeds=seeds).run(threads=threads, progress=progress, external=external)



def margins(
    campaign: _t.Union[Campaign, str, "_os.PathLike[str]", _t.Mapping[str, _t.Any]],
    *,
    seeds: _t.Optional[int] = None,
    threads: _t.Optional[int] = None,
    progress: bool = False,
    external: _t.Any = None,
) -> MarginResult:
    """Search a campaign's ``[[margins]]`` on this machine (what ``hybrid margins`` does):
    ``Campaign(campaign, seeds=seeds).margins(...)``. For every family (a scenario value
    from its benign end ``from`` to its harsh end ``to``), every group and seed, the
    harshest level that still meets the campaign's success criterion, by bisection.
    ``threads`` defaults to one per core (the results do not depend on it); ``progress``
    shows a progress bar over the searches; Ctrl-C raises ``KeyboardInterrupt``.
    ``external``: Python controllers (as ``run``'s), searched beside the campaign's own.
    """
    return Campaign(campaign, seeds=seeds).margins(threads=threads, progress=progress, external=external)
