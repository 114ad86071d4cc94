#!/usr/bin/env bash
# Every check of the project, in the order a reviewer would run them. Run from anywhere:
#   bash scripts/test-all.sh
# Needs: Rust (rustup) with rustfmt, clippy and the thumbv7em-none-eabihf target, and
# python3 with venv (the Python checks make their own environment in target/py-venv).
# The firmware test also needs qemu-system-arm, binutils-arm-none-eabi and gcc; the C ABI's
# tests gcc, g++, make, libgtest-dev, gcc-arm-none-eabi and libnewlib-arm-none-eabi (they skip
# with a message where one is missing, unless HYBRID_REQUIRE_C_TOOLS=1, which .ci/run sets);
# the fuzz step the nightly toolchain and cargo-fuzz.
# .ci/run installs those on a fresh machine, then calls this script.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*" >&2; }

step "format (cargo fmt --check)"
cargo fmt --all -- --check

step "lint (clippy, warnings are errors)"
cargo clippy --workspace --all-targets --all-features --locked -- -D warnings

step "tests (cargo test --workspace)"
cargo test --workspace --locked

step "MCAP logs of every bundled scenario, read back by the official Python reader (PyPI mcap + mcap-protobuf-support, CRCs on)"
# The CLI tests above left one log per bundled scenario in target/tmp/bundled-logs
# (protobuf, the default); one JSON log joins them.
python=$(bash scripts/py-env.sh)
logs=(target/tmp/bundled-logs/*.mcap)
if [ "${#logs[@]}" -ne "$(ls scenarios/*.toml | wc -l)" ]; then
  echo "expected one log per bundled scenario in target/tmp/bundled-logs, found ${#logs[@]}" >&2
  exit 1
fi
target/debug/hybrid run yaw180_noise --quiet --log-format json \
  -o target/tmp/json-logs/yaw180_noise.mcap > /dev/null
"$python" scripts/check_mcap.py --hybrid target/debug/hybrid \
  --layout foxglove/hybrid-attitude-layout.json --layout foxglove/quadrotor-layout.json \
  "${logs[@]}" target/tmp/json-logs/yaw180_noise.mcap

step "Python package: build the wheel, install it in a fresh venv, pytest, the examples"
fresh=target/py-fresh
python3 -m venv --clear "$fresh"
"$fresh/bin/python" -m pip install --quiet --disable-pip-version-check \
  ./crates/hybrid-py -r crates/hybrid-py/tests/requirements.txt
HYBRID_BIN=target/debug/hybrid "$fresh/bin/python" -m pytest -q crates/hybrid-py/tests
(cd target && "../$fresh/bin/python" -m mypy.stubtest hybrid_attitude)  # the .pyi stubs match
(cd target && MPLBACKEND=Agg "../$fresh/bin/python" ../examples/python/yaw180_compare.py yaw180_compare.png)
"$fresh/bin/python" examples/python/campaign_dask.py delta_sweep --seeds 10 --shards 4 --workers 2
# the learning example, briefly (its full run is about a minute: README, A worked example)
"$fresh/bin/python" examples/python/learn_cem.py --generations 2 --population 8 --seeds 2 \
  --campaign-seeds 4 --margin-seeds 1

step "hybrid-core feature matrix: std, serde"
cargo test -p hybrid-core --locked --no-default-features --features std --lib
cargo build -p hybrid-core --locked --features serde

step "firmware target: hybrid-core for thumbv7em-none-eabihf (Cortex-M4F)"
cargo build -p hybrid-core --locked --target thumbv7em-none-eabihf --release

step "firmware example (examples/firmware-m4f, its own workspace): format, clippy; its QEMU run is tests/tests/firmware_qemu.rs"
(cd examples/firmware-m4f && cargo fmt --check &&
  CARGO_TARGET_DIR=../../target/firmware cargo clippy --release --locked -- -D warnings)

step "docs (cargo doc, warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "benchmarks compile (cargo bench --no-run)"
cargo bench -p hybrid-benches --locked --no-run

step "fuzz targets (fuzz/, cargo-fuzz on nightly): format, then every target briefly on its seed corpus"
(cd fuzz && cargo fmt --check)
bash scripts/fuzz.sh 4

printf '\nall checks passed\n' >&2
