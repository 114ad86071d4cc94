#!/usr/bin/env bash
# Write every bundled scenario's `--json` report and MCAP log, every bundled campaign's CSV
# and summary, and every scenario's `hybrid loops --json`, into DIR, then a SHA-256 manifest
# DIR/SHA256SUMS. Run it before and after a refactor and compare the manifests:
#
#   scripts/golden-outputs.sh /tmp/before            # on the old commit
#   scripts/golden-outputs.sh /tmp/after             # on the new one
#   diff /tmp/before/SHA256SUMS /tmp/after/SHA256SUMS && echo identical
#
# `scripts/compare-outputs.sh REV` does both, building REV in a git worktree.
#
# HYBRID (environment) names the `hybrid` binary; by default it is built here in release.
set -euo pipefail
out=${1:?usage: golden-outputs.sh DIR}
root=$(cd "$(dirname "$0")/.." && pwd)
if [[ -z "${HYBRID:-}" ]]; then
  cargo build --release -q -p hybrid-cli --manifest-path "$root/Cargo.toml"
  HYBRID="$root/target/release/hybrid"
fi
rm -rf "$out"
mkdir -p "$out/runs" "$out/loops" "$out/campaigns"
out=$(cd "$out" && pwd)
cd "$out"
for file in "$root"/scenarios/*.toml; do
  name=$(basename "$file" .toml)
  # Relative paths so that the reports (which name their log) do not depend on DIR.
  "$HYBRID" run "$name" --json -q -o "runs/$name.mcap" > "runs/$name.json"
  "$HYBRID" loops "$name" --json > "loops/$name.json"
done
for file in "$root"/scenarios/campaigns/*.toml; do
  name=$(basename "$file" .toml)
  # The table without its wall-clock line ("N runs in T s: R runs/s on K threads").
  "$HYBRID" campaign "$name" -q --no-plots -o "campaigns/$name" | grep -v ' runs/s on ' \
    > "campaigns/$name.txt"
done
find runs loops campaigns -type f | LC_ALL=C sort | xargs sha256sum > SHA256SUMS
echo "$(wc -l < SHA256SUMS) files hashed into $out/SHA256SUMS"
