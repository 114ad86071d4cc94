#!/usr/bin/env bash
# A long simulated flight and its log, for memory and speed figures (not part of CI):
#   scripts/soak-log.sh [DURATION_S] [HYBRID_BINARY]
# Runs the bundled antx_circle (full quadrotor, three controllers, 1 kHz) stretched to
# DURATION_S simulated seconds (default 3600) with its default log (protobuf, zstd), then the
# same with --no-log, and prints wall time, peak resident memory and the log's size. A run
# logs as it goes and keeps no record, so the peak stays flat whatever the duration.
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${1:-3600}
hybrid=${2:-target/release/hybrid}
[ -x "$hybrid" ] || cargo build --release -p hybrid-cli
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^duration_s = .*/duration_s = $duration/" scenarios/antx_circle.toml > "$work/long.toml"
measure() {
  /usr/bin/time -f "%e s wall, %M KiB peak RSS" "$hybrid" run "$work/long.toml" --quiet "$@" \
    2>&1 >/dev/null | tail -1
}
echo "antx_circle for $duration simulated s, 3 controllers:"
echo "  with its log: $(measure -o "$work/long.mcap")"
echo "  log size: $(du -h "$work/long.mcap" | cut -f1) ($(stat -c %s "$work/long.mcap") bytes)"
echo "  --no-log:     $(measure --no-log)"
