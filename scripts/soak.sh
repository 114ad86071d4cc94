#!/usr/bin/env bash
# Long-run soak (not in CI): peak memory and wall time of
#   1. a 1-hour simulated quadrotor flight with noise (bundled antx_circle_noisy, duration
#      3600 s, 1 kHz plant: 3.6 million steps) and its MCAP log, `hybrid run`;
#   2. the same flight kept in memory for figures (`hybrid plot`), within the memory budget;
#   3. a campaign of 10^6 runs (a 20 ms yaw step of the ANT-X attitude plant, 250,000 seeds
#      x 2 controllers x 2 deltas), `hybrid campaign`.
# Prints one line per job: wall time, peak resident memory (GNU time), output sizes.
#   bash scripts/soak.sh [OUT_DIR]        (default target/soak)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/soak}
mkdir -p "$out"
cargo build --release -p hybrid-cli --locked >/dev/null 2>&1 || cargo build --release -p hybrid-cli
hybrid=$PWD/target/release/hybrid

measure() {
  local name=$1
  shift
  /usr/bin/time -f "%e %M" -o "$out/$name.time" "$@" >"$out/$name.out" 2>"$out/$name.err" || {
    echo "$name: FAILED (see $out/$name.err)"
    tail -5 "$out/$name.err"
    return 1
  }
  read -r wall kib <"$out/$name.time"
  printf '%-22s wall %8.1f s   peak RSS %8.1f MiB\n' "$name" "$wall" "$(echo "$kib / 1024" | bc -l)"
}

sed 's/^duration_s = .*/duration_s = 3600.0/; s/^name = .*/name = "soak_flight_1h"/' \
  scenarios/antx_circle_noisy.toml >"$out/soak_flight_1h.toml"
measure flight_1h_log "$hybrid" run "$out/soak_flight_1h.toml" --quiet -o "$out/soak_flight_1h.mcap"
echo "  log: $(du -h "$out/soak_flight_1h.mcap" | cut -f1)"
measure flight_1h_plot "$hybrid" plot "$out/soak_flight_1h.toml" --quiet -o "$out/plots" --format png

cat >"$out/soak_short.toml" <<'TOML'
name = "soak_short"
duration_s = 0.02
[plant]
kind = "antx_attitude"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 90]
[noise.attitude]
kind = "uniform"
sigma = 0.0349
[[controllers]]
kind = "baseline"
[[controllers]]
kind = "hybrid"
delta = 0.11
TOML
cat >"$out/soak_campaign.toml" <<'TOML'
name = "soak_campaign"
scenario = "soak_short.toml"
seeds = 250000
delta = [0.05, 0.11]
[success]
within_deg = 10
by_s = 0.02
TOML
measure campaign_1e6 "$hybrid" campaign "$out/soak_campaign.toml" --quiet --no-plots -o "$out/campaign"
echo "  runs file: $(du -h "$out"/campaign/runs.* | cut -f1 | head -1)"
