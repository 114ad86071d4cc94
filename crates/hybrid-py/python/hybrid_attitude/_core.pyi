"""Type stubs of the compiled core (`hybrid_attitude._core`).

Conventions: NED inertial, FRD body, quaternions [w, x, y, z] body -> NED (Hamilton), SI
units, float64 arrays.
"""

import os
from typing import (
    Any,
    Iterable,
    Iterator,
    Literal,
    Mapping,
    Optional,
    Protocol,
    Sequence,
    Union,
    final,
)

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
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
    "SIGNALS",
    "Scenario",
    "ScenarioError",
    "Shard",
    "VecEnv",
    "__version__",
    "_restore_campaign",
    "_restore_result",
    "bundled_campaigns",
    "bundled_scenarios",
    "loops",
    "merge",
    "replay",
    "run",
    "run_batch",
    "run_shard",
    "ulog_params",
]
SIGNALS: list[str]
"""Names of the recorded signals, the keys of `RunResult.signals`."""

class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names the file (or `<string>`,
    `<dict>`, `overrides[i]`), the line and column or the field path, and the reason,
    exactly as the `hybrid` command prints it."""

_ScenarioLike = Union["Scenario", str, os.PathLike[str], Mapping[str, Any]]
"""A `Scenario`, a path, a bundled scenario name, TOML text, or a dict of the TOML
structure."""

@final
class Scenario:
    """A validated scenario (the TOML format of `scenarios/`)."""

    @staticmethod
    def load(path: Union[str, os.PathLike[str]]) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str) -> "Scenario": ...
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "Scenario": ...
    @staticmethod
    def bundled(name: str) -> "Scenario": ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str:
        """A path, `bundled:NAME`, `<string>` or `<dict>`."""
    @property
    def seed(self) -> int: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def plant_hz(self) -> int: ...
    @property
    def controllers(self) -> list[str]:
        """Controller labels in run order."""
    def with_seed(self, seed: int) -> "Scenario": ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class RunResult:
    """One controller's run. Every signal has one row per plant step: quaternions (N, 4)
    [w, x, y, z]; vectors (N, 3); angles rad; rates rad/s; positions NED m. Quadrotor
    columns are (0, k) on attitude-only plants."""

    label: str
    kind: str
    seed: int
    status: str
    """`completed`, `non_finite` or `cancelled`."""
    end_s: float
    command_kind: str
    """What `command` holds: `moments` (normalized), `torque` [N m] or `rate` [rad/s]."""
    metrics: dict[str, Any]
    """The metrics, keyed as in `hybrid run --json` (None where undefined)."""
    signals: dict[str, npt.NDArray[Any]]
    jump_times: npt.NDArray[np.float64]
    """Times of the jumps of h [s], shape (J,)."""
    jump_counts: npt.NDArray[np.uint32]
    """Jump count j after each jump (hybrid time (t, j)), shape (J,)."""
    @property
    def t(self) -> npt.NDArray[np.float64]:
        """Time [s], (N,)."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """True attitude, (N, 4)."""
    @property
    def q_meas(self) -> npt.NDArray[np.float64]:
        """Attitude the controller saw (noisy, delayed, held), (N, 4)."""
    @property
    def q_d(self) -> npt.NDArray[np.float64]:
        """Desired attitude (after the reference filter), (N, 4)."""
    @property
    def q_e(self) -> npt.NDArray[np.float64]:
        """True attitude error q_d^-1 q (thesis 1.28), (N, 4)."""
    @property
    def q_e_meas(self) -> npt.NDArray[np.float64]:
        """The controller's attitude error, (N, 4)."""
    @property
    def euler(self) -> npt.NDArray[np.float64]:
        """True ZYX Euler angles (roll, pitch, yaw) [rad], (N, 3)."""
    @property
    def euler_d(self) -> npt.NDArray[np.float64]:
        """Desired ZYX Euler angles [rad], (N, 3)."""
    @property
    def omega(self) -> npt.NDArray[np.float64]:
        """True body rate [rad/s], (N, 3)."""
    @property
    def omega_meas(self) -> npt.NDArray[np.float64]:
        """Gyro measurement [rad/s], (N, 3)."""
    @property
    def omega_d(self) -> npt.NDArray[np.float64]:
        """Desired rate, desired frame [rad/s], (N, 3)."""
    @property
    def rate_sp(self) -> npt.NDArray[np.float64]:
        """Cascade body-rate setpoint [rad/s] (zero for torque laws), (N, 3)."""
    @property
    def command(self) -> npt.NDArray[np.float64]:
        """Command to the plant (see `command_kind`), (N, 3)."""
    @property
    def h(self) -> npt.NDArray[np.int8]:
        """Logic variable in force, +1 or -1, (N,)."""
    @property
    def att_err(self) -> npt.NDArray[np.float64]:
        """True attitude error angle [rad] in [0, pi], (N,)."""
    @property
    def position(self) -> npt.NDArray[np.float64]:
        """Quadrotor position NED [m], (N, 3)."""
    @property
    def position_sp(self) -> npt.NDArray[np.float64]:
        """Quadrotor position setpoint NED [m], (N, 3)."""
    @property
    def velocity(self) -> npt.NDArray[np.float64]:
        """Quadrotor velocity NED [m/s], (N, 3)."""
    @property
    def thrust_sp(self) -> npt.NDArray[np.float64]:
        """Collective thrust setpoint (normalized), (N,)."""
    @property
    def motor_thrust(self) -> npt.NDArray[np.float64]:
        """Motor thrust commands [N], PX4 numbering, (N, 4)."""

@final
class Runs:
    """The runs of one scenario and seed: index by position or label, iterate."""

    @property
    def scenario(self) -> Scenario: ...
    @property
    def labels(self) -> list[str]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, key: Union[int, str], /) -> RunResult: ...
    def __iter__(self) -> Iterator[RunResult]: ...
    def report(self) -> dict[str, Any]:
        """The document `hybrid run --json` prints (with `log` None)."""
    def write_mcap(
        self,
        path: Union[str, os.PathLike[str]],
        *,
        truth_hz: float = 100.0,
        scene_hz: float = 50.0,
        log_format: Literal["protobuf", "json"] = "protobuf",
        compression: Literal["zstd", "lz4", "none"] = "zstd",
        compression_level: int = 1,
        chunk_size: int = 1048576,
    ) -> int:
        """Write the MCAP log `hybrid run` writes (same options, same bytes), atomically;
        returns the message count. OSError with errno ENOSPC when the log's estimated size
        is more than the free space (nothing written) or the disk fills up (the partial file
        removed)."""

class _ExternalController(Protocol):
    """A Python controller: ``level`` (``"moments"``, ``"rates"``, ``"attitude"`` or
    ``"motors"``), optionally ``label``, ``reset(info)`` once per batch (``info``: ``n``,
    ``seeds``, ``rate_dt``, ``level``, ``label``, ``fields``) and ``step(obs)`` once per
    rate-loop tick for every vehicle at once: ``obs`` maps ``t``, ``q``, ``gyro``,
    ``alpha``, ``q_d``, ``omega_d``, ``q_d_raw``, ``position``, ``velocity``,
    ``position_sp``, ``velocity_sp``, ``yaw_sp``, ``thrust_sp``, ``attitude_sample``,
    ``active`` and ``raw`` to ``(N, ...)`` arrays; it returns a float64 ``(N, width)``
    array of commands."""

    level: str
    def step(self, obs: Mapping[str, npt.NDArray[Any]]) -> npt.NDArray[np.float64]: ...

_External = Union[_ExternalController, Sequence[_ExternalController], Mapping[str, _ExternalController]]

def run(
    scenario: _ScenarioLike,
    *,
    seed: Optional[int] = None,
    controllers: Optional[Sequence[str]] = None,
    external: Optional[_External] = None,
) -> Runs:
    """Run every controller of a scenario (or the named ones) and any Python controllers
    (``external``); GIL released between their ticks."""

def run_batch(
    scenario: _ScenarioLike,
    *,
    seeds: Optional[Iterable[int]] = None,
    overrides: Optional[Sequence[Mapping[str, Any]]] = None,
    controllers: Optional[Sequence[str]] = None,
    threads: Optional[int] = None,
    external: Optional[_External] = None,
) -> dict[str, npt.NDArray[Any]]:
    """Many seeds and/or parameter sets in parallel in Rust (GIL released); one row per
    run: param_set, seed, controller, kind, status and every scalar metric."""

def bundled_scenarios() -> list[tuple[str, str]]:
    """(name, description) of every bundled scenario."""

def loops(
    scenario: _ScenarioLike,
    controllers: Optional[Sequence[str]] = None,
) -> dict[str, dict[str, Any]]:
    """Each controller's loops linearized about its setpoint (the `hybrid loops` figures):
    `{label: {kind, stable, coupled, rate_period_s, attitude_period_s, plant_assumption, poles, axes}}`,
    `axes[axis]["rate" | "attitude"]` with margins and Bode arrays, poles as complex
    arrays `s`, `z` with `natural_frequency_rad_s`, `damping`."""

# ---------------------------------------------------------------- campaigns

_CampaignLike = Union["Campaign", str, os.PathLike[str], Mapping[str, Any]]
"""A `Campaign`, a path, a bundled campaign name, TOML text, or a dict of the TOML
structure."""

_Table = Any
"""A pandas DataFrame when pandas is importable, else a dict of numpy arrays (column name ->
1-D array, all the same length)."""

@final
class Campaign:
    """A validated robustness campaign (`scenarios/campaigns/`): one scenario run over
    seeds, initial attitudes, initial rates, noise levels and delta. Each (controller,
    setting) is a group; each group runs every seed; run id = group * seeds + k for seed
    first_seed + k. `seeds` replaces the file's seed count. Bad input raises
    `ScenarioError` with the `hybrid` command's one-line message (file, field, problem)."""

    def __new__(cls, campaign: _CampaignLike, *, seeds: Optional[int] = None) -> "Campaign":
        """A path, a bundled campaign name, TOML text (contains a newline or `=`), a dict
        or a `Campaign`."""
    @staticmethod
    def load(path: Union[str, os.PathLike[str]], *, seeds: Optional[int] = None) -> "Campaign":
        """A campaign file; a named scenario is looked up beside it, then among the bundled
        ones."""
    @staticmethod
    def bundled(name: str, *, seeds: Optional[int] = None) -> "Campaign": ...
    @staticmethod
    def from_toml(text: str, *, seeds: Optional[int] = None) -> "Campaign":
        """Campaign TOML; a named scenario must be a bundled one (or inline `[scenario]`)."""
    @staticmethod
    def from_dict(d: Mapping[str, Any], *, seeds: Optional[int] = None) -> "Campaign":
        """The TOML structure as dicts and lists (`None`: not given)."""
    def with_seeds(self, seeds: int) -> "Campaign": ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> str:
        """A path, `bundled:NAME`, `<string>`, `<dict>` or `<shard>`."""
    @property
    def seeds(self) -> int:
        """Seeds per group."""
    @property
    def first_seed(self) -> int: ...
    @property
    def scenario_source(self) -> str:
        """Where the scenario came from: a path, `bundled:NAME` or `inline`."""
    @property
    def base_scenario(self) -> Scenario:
        """The scenario after the overrides, all its controllers."""
    @property
    def groups(self) -> list[dict[str, Any]]:
        """One dict per group, in run order: group, controller, kind, noise_kind,
        noise_level (sigma or alpha), delta, yaw_error_deg [deg], rate_norm_rad_s [rad/s]
        (None where not applicable or not varied), parameters (a dict of the `[sweep]` paths
        and their values, present when the campaign has a `[sweep]`), describe (str), runs
        (range of ids)."""
    @property
    def swept(self) -> list[str]:
        """The parameters with more than one value."""
    @property
    def criterion(self) -> dict[str, Any]:
        """within_deg [deg] (5 or 10), by_s [s], position_within_m [m] (None: not checked),
        describe: a run succeeds when it completes, its true attitude error stays within
        within_deg from by_s to the end and (quadrotor) its largest position error after the
        transient is within position_within_m."""
    def __len__(self) -> int:
        """Runs: groups x seeds."""
    def run_key(self, run: int) -> tuple[int, int]:
        """(group, seed) of run `run`."""
    def to_toml(self) -> str:
        """Self-contained TOML: the scenario inline, the overrides applied."""
    def scenario(self, run: int) -> Scenario:
        """Run `run` as a one-controller scenario; `run(c.scenario(i))` replays it with the
        same metrics and all the signals."""
    def shards(self, n: int) -> list["Shard"]:
        """`n` contiguous shards of nearly equal size (fewer if there are fewer runs)."""
    def run(
        self,
        *,
        threads: Optional[int] = None,
        progress: bool = False,
        external: Optional[_External] = None,
    ) -> "CampaignResult":
        """Every run, on `threads` threads (default one per core; the rows do not depend on
        it), GIL released; `progress`: tqdm if installed, else a line on stderr. Ctrl-C
        raises KeyboardInterrupt."""
    def margins(
        self,
        *,
        threads: Optional[int] = None,
        progress: bool = False,
        external: Optional[_External] = None,
    ) -> "MarginResult":
        """The `[[margins]]` searches (`hybrid margins`): per family, group and seed the
        harshest level that meets the success criterion, by bisection; the results do not
        depend on `threads`. ValueError without `[[margins]]`."""
    @property
    def margin_families(self) -> list[dict[str, Any]]:
        """One dict per `[[margins]]` family: name, parameter, from, to, resolution, unit."""
    def __eq__(self, other: object, /) -> bool:
        """Same `to_toml()`."""
    def __hash__(self) -> int: ...

@final
class Shard:
    """Runs start..stop of a campaign, self-contained (the campaign's `to_toml()` text) and
    picklable by value: `executor.submit(run_shard, shard)` on concurrent.futures or Dask
    (`Client.get_executor()`); on Ray `ray.util.multiprocessing.Pool().map(run_shard,
    shards)` or a `@ray.remote` function calling `run_shard`; `merge` the results. Give
    `threads=1` to `run_shard` when the executor runs one task per core."""

    def __new__(
        cls,
        campaign_toml: str,
        start: int,
        stop: int,
        index: Optional[int] = None,
        count: Optional[int] = None,
    ) -> "Shard": ...
    @property
    def campaign_toml(self) -> str: ...
    @property
    def campaign(self) -> Campaign: ...
    @property
    def name(self) -> str: ...
    @property
    def start(self) -> int:
        """First run id."""
    @property
    def stop(self) -> int:
        """One past the last run id."""
    @property
    def index(self) -> int:
        """Position among the shards of one `Campaign.shards(n)` call."""
    @property
    def count(self) -> int:
        """Number of shards that call made."""
    @property
    def runs(self) -> range: ...
    def __len__(self) -> int: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class CampaignResult:
    """Rows of a campaign, a shard or merged shards (metrics only) and per-group statistics.
    `runs` and `summary` are pandas DataFrames when pandas is importable, else dicts of
    numpy arrays (`runs_dict()`, `summary_dict()`: always dicts); a new table per call.
    dtypes: counts and ids int64, values float64 (NaN: undefined), flags bool, text str.
    Picklable (the campaign TOML and the rows; NaN and inf kept)."""

    @property
    def campaign(self) -> Campaign: ...
    @property
    def runs(self) -> _Table:
        """One row per run in id order: run, group, seed, controller, kind, noise_kind,
        noise_level, delta, yaw_error_deg [deg], rate_norm_rad_s [rad/s],
        initial_q_e_w/x/y/z, initial_error_deg [deg] (0-360; > 180: eta_e(0) < 0),
        initial_rate_x/y/z_rad_s [rad/s], status, success, then every scalar metric by its
        `hybrid run --json` name (per-axis: _roll, _pitch, _yaw; settle times NaN if
        unsettled)."""
    def runs_dict(self) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def summary(self) -> _Table:
        """One row per group: group, controller, kind, the setting, describe, runs,
        successes, success_rate, settle_median_s / settle_p95_s / settle_max_s [s] (inf
        for unsettled runs; numpy's linear quantiles), final_err_max_deg [deg], worst_run,
        worst_seed, jumps_mean / _median / _max, jumped_share, sign_changes_median,
        total_variation_median, effort_median, unwinding_median_deg / _p95_deg / _max_deg,
        error_rise_median_deg / _p95_deg, long_way_share, failed_runs (count), failed_seeds
        (the first 20, space-separated), failed
        (object: the list of (run, seed) per group)."""
    def summary_dict(self) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def failed(self) -> list[tuple[int, int]]:
        """(run, seed) of every run that failed the criterion, in id order."""
    @property
    def is_complete(self) -> bool:
        """Every run of the campaign is here."""
    @property
    def run_ids(self) -> npt.NDArray[np.int64]: ...
    def __len__(self) -> int: ...
    def __eq__(self, other: object, /) -> bool:
        """Same campaign and the same rows (NaN equal to NaN)."""

@final
class MarginResult:
    """A campaign's margin searches: per family, group and seed the harshest level survived
    (in the family's unit), and per family and group their distribution."""

    @property
    def campaign(self) -> Campaign: ...
    @property
    def seeds(self) -> _Table:
        """One row per family, group and seed: family, parameter, group, controller, seed,
        margin, bracket ("within"; "below": failed at `from`; "above": survived `to`, a
        lower bound), runs."""
    def seeds_dict(self) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def summary(self) -> list[dict[str, Any]]:
        """One dict per family and group: family, parameter, unit, group, controller,
        setting, from, to, seeds, median, p10, p90, min, max, below, above, runs."""
    @property
    def table(self) -> str:
        """The table `hybrid margins` prints."""
    def margins(self, family: str, controller: str) -> npt.NDArray[np.float64]:
        """The margins of one family for one controller's group, in seed order."""

def ulog_params(path: Union[str, os.PathLike[str]]) -> dict[str, Any]:
    """The attitude and rate-loop gains of the vehicle in a PX4 flight log (ULog): file,
    px4_version ("v1.11.2" or None), ver_sw, airframe (SYS_AUTOSTART), law ("quaternion":
    the baseline's; "legacy_dcm": older firmware), controller (a [[controllers]] entry as a
    dict, SI units), rates (rate_loop_hz, attitude_loop_hz where the log has them), missing
    (parameters the log lacks), toml (what `hybrid params` prints).
    ScenarioError when the file is not a readable ULog."""

@final
class ReplayResult:
    """A PX4 flight log replayed (`replay(path)`): one row per replayed sample (a logged
    rate setpoint); rates in rad/s, quaternions [w, x, y, z] body -> NED."""

    @property
    def file(self) -> str: ...
    @property
    def semantics(self) -> str:
        """"quaternion", "quaternion-v1.11" or "legacy-dcm"."""
    @property
    def table(self) -> str:
        """The table `hybrid replay` prints."""
    @property
    def summary(self) -> dict[str, Any]:
        """The summary `hybrid replay --json` prints (without `log`)."""
    @property
    def t_s(self) -> npt.NDArray[np.float64]:
        """Log time [s] (PX4's clock)."""
    @property
    def logged(self) -> npt.NDArray[np.float64]:
        """PX4's rate setpoint, (n, 3)."""
    @property
    def replayed(self) -> npt.NDArray[np.float64]:
        """The firmware's law replayed, (n, 3)."""
    @property
    def baseline(self) -> npt.NDArray[np.float64]:
        """hybrid-core's baseline, (n, 3)."""
    @property
    def hybrid(self) -> npt.NDArray[np.float64]:
        """The hybrid law, (n, 3)."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """The attitude used, (n, 4)."""
    @property
    def q_d(self) -> npt.NDArray[np.float64]:
        """The setpoint used, (n, 4)."""
    @property
    def yaw_rate(self) -> npt.NDArray[np.float64]: ...
    @property
    def h(self) -> npt.NDArray[np.float64]:
        """The hybrid's h (+1 or -1)."""
    @property
    def baseline_sign(self) -> npt.NDArray[np.float64]: ...
    @property
    def jumped(self) -> npt.NDArray[np.float64]:
        """1.0 where h jumped."""
    @property
    def eta_e(self) -> npt.NDArray[np.float64]: ...
    @property
    def attitude_age_s(self) -> npt.NDArray[np.float64]: ...
    @property
    def setpoint_age_s(self) -> npt.NDArray[np.float64]: ...
    def write_mcap(self, path: Union[str, os.PathLike[str]]) -> None:
        """Write the MCAP overlay `hybrid replay` writes."""
    def __len__(self) -> int: ...

def replay(
    path: Union[str, os.PathLike[str]],
    *,
    delta: float = 0.11,
    semantics: Optional[str] = None,
    fresh_ms: float = 5.0,
    allow_truncated: bool = False,
) -> ReplayResult:
    """Replay a PX4 flight log's attitude loop (what `hybrid replay` does). ScenarioError for
    an unreadable log, missing topics or parameters, or a bad argument."""

def run_shard(shard: Shard, *, threads: Optional[int] = None) -> CampaignResult:
    """Run one shard (default one thread per core, GIL released)."""

def merge(results: Iterable[CampaignResult]) -> CampaignResult:
    """Join shards' results: every run of one campaign exactly once, else ValueError naming
    the missing or duplicated run, or the result from another campaign."""

def bundled_campaigns() -> list[tuple[str, str]]:
    """(name, description) of every bundled campaign."""

def _restore_campaign(text: str, source: str) -> Campaign:
    """Unpickle a Campaign."""

def _restore_result(campaign_toml: str, source: str, rows: str) -> CampaignResult:
    """Unpickle a CampaignResult."""

# ---------------------------------------------------------------- the controllers

_Vector3Like = Union[npt.NDArray[Any], Sequence[float]]
"""3 numbers: a 1-D array or any sequence of floats/ints."""

_QuaternionLike = Union[npt.NDArray[Any], Sequence[float]]
"""4 numbers [w, x, y, z] (Hamilton), body -> NED; need not be unit (the core renormalizes;
NaN, infinite or zero is an input fault, flagged, never raised)."""

_MatrixLike = Union[float, npt.NDArray[Any], Sequence[float], Sequence[Sequence[float]]]
"""A 3x3 matrix as a scenario file accepts it: a number s (s I), 3 numbers (a diagonal) or
3 rows of 3 numbers."""

@final
class Cascade:
    """The attitude cascade: attitude P law (sign rule) -> PX4 rate PID -> moments in [-1, 1].

    kind 'baseline': PX4's sign of canonical() (thesis 1.4.3, (1.34)); 'hybrid': the logic
    variable h with hysteresis delta (2.13), (2.33); 'continuous': h fixed at h0 (1.4.2).
    omega_sp = sat(-2 K (.) s eps_e + yaw feed-forward, +-rate_limit) [rad/s], FRD body,
    q_e = q_d^-1 (x) q. step() is the rate loop at rate_hz; the attitude law runs on every
    attitude_divider-th step (the first included) and its setpoint is held in between.
    Defaults: the thesis' yaw-180 tuning (3.1.2, Table 3.2), the scenario file's keys.
    Bad gains raise ValueError naming the argument, component, value and reason.
    """

    def __new__(
        cls,
        *,
        kind: Literal["hybrid", "baseline", "continuous"] = "hybrid",
        kp: Optional[_Vector3Like] = (10.0, 10.0, 2.8),
        yaw_weight: Optional[float] = 1.0,
        rate_limit_rad_s: Optional[_Vector3Like] = (10.0, 10.0, 10.0),
        rate_p: Optional[_Vector3Like] = (0.08, 0.08, 0.2),
        rate_i: Optional[_Vector3Like] = (0.05, 0.05, 0.1),
        rate_d: Optional[_Vector3Like] = (0.0015, 0.0015, 0.0),
        rate_ff: Optional[_Vector3Like] = (0.0, 0.0, 0.0),
        rate_integrator_limit: Optional[_Vector3Like] = (0.3, 0.3, 0.3),
        delta: Optional[float] = None,
        h0: int = 1,
        rate_hz: float = 1000.0,
        attitude_divider: int = 4,
    ) -> "Cascade":
        """delta: hysteresis half-width, 'hybrid' only (None: 0.11; >= 1 never jumps);
        h0: +1 or -1; rate_hz [Hz]; attitude_divider: rate steps per attitude step."""
    def step(
        self,
        q_wb: _QuaternionLike,
        omega_b: _Vector3Like,
        q_d: _QuaternionLike,
        yaw_rate: float = 0.0,
        alpha_b: Optional[_Vector3Like] = None,
    ) -> npt.NDArray[np.float64]:
        """One rate-loop step: measured attitude q_wb [w, x, y, z], body rate omega_b
        [rad/s] (FRD), desired attitude q_d, yaw-rate feed-forward [rad/s] about NED down,
        angular acceleration alpha_b [rad/s^2] for the D term (None: zero). Returns the
        normalized moments (roll, pitch, yaw), shape (3,), in [-1, 1]. NaN inputs hold and
        are flagged in `last`."""
    def reset(self, h0: Optional[int] = None) -> None:
        """Initial state (integrator zero, attitude law due, no jumps), h = h0 (default the
        constructor's)."""
    @property
    def h(self) -> int:
        """The sign in force, +1 or -1."""
    @property
    def jumps(self) -> int:
        """Jumps of h since construction or reset (the baseline's sign switches)."""
    @property
    def kind(self) -> str: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def attitude_divider(self) -> int: ...
    @property
    def integral(self) -> npt.NDArray[np.float64]:
        """The rate PID's integrator, (3,), normalized-moment units."""
    @property
    def last(self) -> Optional[dict[str, Any]]:
        """The last step's output, None before the first step: moments (3,), rate_sp_b (3,)
        [rad/s], q_e (4,) [w, x, y, z], h, jumped, jumps, attitude_tick, rate_pid (dict of
        (3,): torque, p, i, d, ff), saturation (dict positive/negative: 3 bools), fault
        (bool), fault_flags (dict attitude, setpoint, rates, held)."""
    @property
    def config(self) -> dict[str, Any]:
        """The constructor's keyword arguments: Cascade(**c.config) is the same cascade."""
    def __repr__(self) -> str: ...

@final
class HybridTorque:
    """Mayhew's hybrid torque law (thesis 2.2, (2.23)): tau = -c h eps_e - K_omega omega
    [N m], FRD body, q_e = q_d^-1 (x) q, h with hysteresis delta (2.13). Defaults: the
    mayhew_stabilization scenario (3.1.1): c = 1, K_omega = 2 I, delta = 0.11."""

    def __new__(
        cls,
        *,
        c: Optional[float] = 1.0,
        k_omega: Optional[_MatrixLike] = 2.0,
        delta: Optional[float] = 0.11,
        h0: int = 1,
        rate_hz: float = 1000.0,
    ) -> "HybridTorque":
        """c > 0 [N m]; k_omega [N m s/rad] symmetric positive-definite; delta >= 0;
        h0 +1 or -1; rate_hz [Hz]."""
    def step(
        self,
        q_wb: _QuaternionLike,
        omega_b: _Vector3Like,
        q_d: Optional[_QuaternionLike] = None,
    ) -> npt.NDArray[np.float64]:
        """Torque tau [N m], (3,), for attitude q_wb, body rate omega_b [rad/s] and the
        attitude to stabilize q_d (None: identity)."""
    def reset(self, h0: Optional[int] = None) -> None: ...
    @property
    def h(self) -> int: ...
    @property
    def jumps(self) -> int: ...
    @property
    def kind(self) -> str:
        """'mayhew'."""
    @property
    def rate_hz(self) -> float: ...
    @property
    def last(self) -> Optional[dict[str, Any]]:
        """torque_b, proportional (-c h eps_e), damping (-K_omega omega) (3,) [N m]; q_e (4,);
        h, jumped, jumps, fault, fault_flags."""
    @property
    def config(self) -> dict[str, Any]: ...
    def __repr__(self) -> str: ...

@final
class HybridPidLike:
    """Su's hybrid PID-like tracking law (thesis 2.3, (2.30)), torque [N m], FRD body:
    tau = -Xi - h (J C_i + c_p I) eps_e - C_d omega_e - C_d C_i I_e, I_e_dot = h eps_e,
    omega_e = omega - R(q_e)^T omega_d (2.28), Xi of (2.29). Defaults: su_tracking (3.2.1,
    Table 3.3), J = [[30, 10, 5], [10, 20, 3], [5, 3, 15]] kg m^2."""

    def __new__(
        cls,
        *,
        inertia_kg_m2: Optional[_MatrixLike] = [[30.0, 10.0, 5.0], [10.0, 20.0, 3.0], [5.0, 3.0, 15.0]],
        c_i: Optional[_MatrixLike] = 0.1,
        c_d: Optional[_MatrixLike] = 15.0,
        c_p: Optional[float] = 25.0,
        delta: Optional[float] = 0.11,
        h0: int = 1,
        rate_hz: float = 1000.0,
    ) -> "HybridPidLike":
        """inertia_kg_m2, c_i [1/s], c_d [N m s/rad]: symmetric positive-definite;
        c_p > 0 [N m]; delta >= 0; h0 +1 or -1; rate_hz [Hz] (the integral's step)."""
    def step(
        self,
        q_wb: _QuaternionLike,
        omega_b: _Vector3Like,
        q_d: Optional[_QuaternionLike] = None,
        omega_d: Optional[_Vector3Like] = None,
        omega_d_dot: Optional[_Vector3Like] = None,
    ) -> npt.NDArray[np.float64]:
        """Torque [N m], (3,). q_d (None: identity), omega_d [rad/s] and omega_d_dot
        [rad/s^2] in the desired frame (None: zero); step(q, w, **ReferenceFilter.step(...))
        works."""
    def reset(self, h0: Optional[int] = None) -> None: ...
    @property
    def h(self) -> int: ...
    @property
    def jumps(self) -> int: ...
    @property
    def kind(self) -> str:
        """'hybrid_pid_like'."""
    @property
    def rate_hz(self) -> float: ...
    @property
    def integral(self) -> npt.NDArray[np.float64]:
        """I_e [s] the next step uses, (3,)."""
    @property
    def last(self) -> Optional[dict[str, Any]]:
        """torque_b, feedforward (-Xi), proportional, damping, integral (3,) [N m]; i_e (3,)
        [s]; q_e (4,); omega_e (3,) [rad/s]; h, jumped, jumps, fault, fault_flags."""
    @property
    def config(self) -> dict[str, Any]: ...
    def __repr__(self) -> str: ...

@final
class AntxHybridPid:
    """The ANT-X hybrid PID (thesis 2.4.2, (2.34)), normalized moments in [-1, 1]:
    u = -(C_d omega_e + (J C_i + c_p I) h eps_e + C_i C_d I_e), I_e_dot = h eps_e, all gains
    diagonal. Defaults: antx_tracking (3.2.2, (3.5)-(3.7))."""

    def __new__(
        cls,
        *,
        inertia_kg_m2: Optional[_MatrixLike] = (0.00307, 0.00307, 0.00239),
        c_i: Optional[_MatrixLike] = (18.0, 18.0, 0.003),
        c_d: Optional[_MatrixLike] = (0.1, 0.1, 0.2),
        c_p: Optional[float] = 0.008,
        delta: Optional[float] = 0.11,
        anti_windup: Optional[bool] = True,
        h0: int = 1,
        rate_hz: float = 1000.0,
    ) -> "AntxHybridPid":
        """Diagonal matrices (a number, 3 numbers or a diagonal 3x3), each entry > 0;
        c_p > 0; delta >= 0; anti_windup: conditional integration while saturated."""
    def step(
        self,
        q_wb: _QuaternionLike,
        omega_b: _Vector3Like,
        q_d: Optional[_QuaternionLike] = None,
        omega_d: Optional[_Vector3Like] = None,
        omega_d_dot: Optional[_Vector3Like] = None,
    ) -> npt.NDArray[np.float64]:
        """Normalized moments (roll, pitch, yaw), (3,). omega_d_dot is not used by (2.34)
        (checked only)."""
    def reset(self, h0: Optional[int] = None) -> None: ...
    @property
    def h(self) -> int: ...
    @property
    def jumps(self) -> int: ...
    @property
    def kind(self) -> str:
        """'antx_hybrid_pid'."""
    @property
    def rate_hz(self) -> float: ...
    @property
    def integral(self) -> npt.NDArray[np.float64]:
        """I_e [s] the next step uses, (3,)."""
    @property
    def last(self) -> Optional[dict[str, Any]]:
        """moments, raw, proportional, damping, integral (3,); i_e (3,) [s]; saturation
        (dict positive/negative); q_e (4,); omega_e (3,) [rad/s]; h, jumped, jumps, fault,
        fault_flags."""
    @property
    def config(self) -> dict[str, Any]: ...
    def __repr__(self) -> str: ...

@final
class ReferenceFilter:
    """The S^3 reference filter (thesis 2.4.2, (2.35)-(2.38)): q_sp -> (q_d, omega_d,
    omega_d_dot). omega_f_dot = -w_n^2 e_v - 2 xi w_n omega_f, q_f_dot = 1/2 q_f (x)
    [0, omega_f]. Defaults: w_n = 20 rad/s, xi = 1, K_R = I, forward Euler (the thesis')."""

    def __new__(
        cls,
        *,
        natural_frequency_rad_s: float = 20.0,
        damping: float = 1.0,
        discretization: Literal["forward_euler", "euler", "exponential_map", "exponential"] = "forward_euler",
        k_r: Optional[_MatrixLike] = 1.0,
        rate_hz: float = 1000.0,
        q0: Optional[_QuaternionLike] = (1.0, 0.0, 0.0, 0.0),
    ) -> "ReferenceFilter": ...
    def step(self, q_sp: _QuaternionLike) -> dict[str, npt.NDArray[np.float64]]:
        """Advance one period; the sample at its start: q_d (4,), omega_d (3,) [rad/s],
        omega_d_dot (3,) [rad/s^2], desired frame."""
    def reset(self, q0: Optional[_QuaternionLike] = None) -> None: ...
    @property
    def state(self) -> dict[str, npt.NDArray[np.float64]]:
        """q_f (4,), omega_f (3,) [rad/s], q_sp (4,)."""
    @property
    def last(self) -> Optional[dict[str, Any]]:
        """The last sample plus fault (bool) and fault_flags."""
    @property
    def rate_hz(self) -> float: ...
    @property
    def config(self) -> dict[str, Any]: ...
    def __repr__(self) -> str: ...

@final
class VecEnv:
    """N vehicles of one scenario driven by an agent at a level (the engine of
    ``hybrid_attitude.gym``)."""

    def __new__(
        cls,
        scenario: _ScenarioLike,
        num_envs: int,
        *,
        level: str = "moments",
        controller: str = "agent",
        overrides: Optional[Mapping[str, Any]] = None,
        action_repeat: int = 1,
        observation: str = "controller",
        reward: Optional[Mapping[str, float]] = None,
        max_rate_rad_s: float = 50.0,
        max_position_error_m: float = 10.0,
        initial_attitude_deg: float = 0.0,
        threads: Optional[int] = None,
    ) -> "VecEnv": ...
    @property
    def num_envs(self) -> int: ...
    @property
    def level(self) -> str: ...
    @property
    def action_names(self) -> list[str]: ...
    @property
    def observation_names(self) -> list[str]: ...
    @property
    def action_bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    @property
    def observation_bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration_s(self) -> float: ...
    def reset(self, seed: Optional[int] = None, *, copy: bool = True) -> npt.NDArray[np.float64]: ...
    def step(
        self, actions: npt.NDArray[np.float64], *, copy: bool = True
    ) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]
    ]: ...
    def truth(self) -> npt.NDArray[np.float64]: ...
    def episode_returns(self) -> npt.NDArray[np.float64]: ...
