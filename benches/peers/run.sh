#!/usr/bin/env bash
# Peer comparison (issue 7, item 4; not part of CI): RotorPy's SE3 controller on its default
# Crazyflie vs our full quadrotor with the hybrid kinematic cascade, both on a 1 m, 1 rad/s
# circle for 10 s at 1 kHz. Makes (once) target/peers-venv with the pinned packages of
# benches/peers/requirements.txt, builds and installs ./crates/hybrid-py into it (release,
# from the current source, every time), then runs benches/peers/compare.py, which prints the
# wall times, the ratio and a sanity check of each run.
#
#   bash benches/peers/run.sh                      # defaults: 5 RotorPy runs, 30 of ours
#   bash benches/peers/run.sh --reps-rotorpy 3 --reps-ours 10
#   bash benches/peers/run.sh --rev HEAD           # build ours from a commit, not the tree
#   bash benches/peers/run.sh --no-build           # reuse the package already in the venv
#   bash benches/peers/run.sh --vector             # many vehicles per call (vector.py)
#
# --rev REV exports the commit (git archive) to target/peers-src/COMMIT and builds it with
# its own target dir (target/peers-target), so edits in progress in the tree do not leak in.
#
# Needs python3 3.11 or newer with venv (the pins: numpy 2.4, pandas 3), and Rust (cargo) for
# the package build (a fresh build takes a few minutes on 2 cores).
set -euo pipefail

cd "$(dirname "$0")/../.."
venv=target/peers-venv
req=benches/peers/requirements.txt

if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
stamp="$venv/.requirements"
if ! cmp -s "$req" "$stamp"; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  cp "$req" "$stamp"
fi

rev=""
build=1
script=benches/peers/compare.py
pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --rev) rev="${2:?--rev needs a revision}"; shift 2 ;;
    --rev=*) rev="${1#--rev=}"; shift ;;
    --no-build) build=0; shift ;;
    --vector) script=benches/peers/vector.py; shift ;;
    *) pass+=("$1"); shift ;;
  esac
done

stamp_src="$venv/.built-from"
if [ -n "$rev" ]; then
  commit=$(git rev-parse --verify "$rev^{commit}")
  src="target/peers-src/$commit"
  if [ ! -d "$src" ]; then
    rm -rf "$src.tmp" && mkdir -p "$src.tmp"
    git archive "$commit" | tar -x -C "$src.tmp"
    mv "$src.tmp" "$src"
  fi
  pkg="$src/crates/hybrid-py"
  built_from="commit $(git describe --always "$commit")"
  export CARGO_TARGET_DIR="$PWD/target/peers-target"
else
  pkg=./crates/hybrid-py
  built_from="working tree at $(git describe --always --dirty 2>/dev/null || echo '(no git)')"
fi

# The package under test, built in release with the pinned maturin (on PATH for the build
# backend). --force-reinstall: the version does not change between commits.
if [ "$build" = 1 ]; then
  echo "building hybrid_attitude (release) from $built_from into $venv ..." >&2
  PATH="$PWD/$venv/bin:$PATH" "$venv/bin/python" -m pip install --quiet \
    --disable-pip-version-check --no-build-isolation --no-deps --force-reinstall "$pkg"
  echo "$built_from" >"$stamp_src"
elif [ -f "$stamp_src" ]; then
  built_from="$(cat "$stamp_src") (installed earlier)"
else
  built_from="unknown (installed earlier)"
fi

if [ "$script" = benches/peers/compare.py ]; then
  pass=(--built-from "$built_from" "${pass[@]}")
fi
exec "$venv/bin/python" "$script" "${pass[@]}"
