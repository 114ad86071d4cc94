"""A bundled robustness campaign as shards on a Dask cluster, merged into one result.

Each shard is self-contained (the campaign's TOML and a range of run ids), so a worker
process rebuilds the campaign and computes its runs bit for bit as one machine would (same
build and platform); `merge` checks that every run came back exactly once.

    pip install ./crates/hybrid-py pandas dask distributed
    python examples/python/campaign_dask.py [CAMPAIGN] [--seeds N] [--shards K] [--workers W]

Default: `delta_sweep` with 40 seeds (14 groups, 560 runs) in 8 shards on a local cluster of
2 worker processes. To use a real cluster, replace `LocalCluster(...)` by its address:
`Client("tcp://scheduler:8786")` (every worker needs the same `hybrid_attitude`).
"""

import argparse
import time

import distributed
import pandas as pd

import hybrid_attitude as ha


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("campaign", nargs="?", default="delta_sweep",
                        help="a bundled campaign name or a campaign file (default delta_sweep)")
    parser.add_argument("--seeds", type=int, default=40, help="seeds per group (default 40)")
    parser.add_argument("--shards", type=int, default=8, help="number of shards (default 8)")
    parser.add_argument("--workers", type=int, default=2,
                        help="local worker processes (default 2)")
    args = parser.parse_args()

    campaign = ha.Campaign(args.campaign, seeds=args.seeds)
    print(f"{campaign.name}: {campaign.description}")
    print(f"{len(campaign.groups)} groups x {campaign.seeds} seeds = {len(campaign)} runs; "
          f"success: {campaign.criterion['describe']}")

    started = time.perf_counter()
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                  processes=True, dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        executor = client.get_executor()  # the concurrent.futures interface
        # one thread per shard: the cluster already runs one task per worker thread
        futures = [executor.submit(ha.run_shard, shard, threads=1)
                   for shard in campaign.shards(args.shards)]
        result = ha.merge(f.result() for f in futures)
    elapsed = time.perf_counter() - started
    print(f"{len(result)} runs in {elapsed:.1f} s on {args.workers} Dask workers "
          f"(cluster start-up included): {len(result) / elapsed:.0f} runs/s\n")

    columns = ["controller", "describe", "success_rate", "settle_median_s", "settle_p95_s",
               "jumps_mean", "sign_changes_median", "unwinding_p95_deg", "long_way_share"]
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        print(result.summary[columns].to_string(index=False))
    if result.failed:
        run, seed = result.failed[0]
        print(f"\n{len(result.failed)} runs failed; replay the first (run {run}, seed {seed}) "
              f"with: ha.run(ha.Campaign({args.campaign!r}, seeds={args.seeds}).scenario({run}))")


if __name__ == "__main__":  # worker processes re-import this file: start the cluster here only
    main()
