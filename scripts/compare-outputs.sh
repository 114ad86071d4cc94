#!/usr/bin/env bash
# Show that a change wrote no output byte differently: build REV (default HEAD~1) and the
# working tree, write every bundled output with both
# (scripts/golden-outputs.sh), and compare the SHA-256 manifests. Exits 1 on any difference,
# listing the files that differ.
#
#   scripts/compare-outputs.sh 7d144a0
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rev=${1:-HEAD~1}
work="$root/target/compare-outputs"
mkdir -p "$work"
tree="$work/tree-$rev"
if [[ ! -d "$tree" ]]; then
  git -C "$root" worktree add --detach "$tree" "$rev" >/dev/null
fi
echo "building $rev in $tree"
cargo build --release -q -p hybrid-cli --manifest-path "$tree/Cargo.toml" --target-dir "$work/target"
echo "building the working tree"
cargo build --release -q -p hybrid-cli --manifest-path "$root/Cargo.toml"
HYBRID="$work/target/release/hybrid" "$root/scripts/golden-outputs.sh" "$work/before" > /dev/null 2>&1
HYBRID="$root/target/release/hybrid" "$root/scripts/golden-outputs.sh" "$work/after" > /dev/null 2>&1
if diff "$work/before/SHA256SUMS" "$work/after/SHA256SUMS" > "$work/diff.txt"; then
  echo "identical: $(wc -l < "$work/after/SHA256SUMS") files (reports, MCAP logs, loop reports, campaign tables) of $rev and the working tree"
else
  echo "DIFFERENT (before < > after):"
  cat "$work/diff.txt"
  exit 1
fi
