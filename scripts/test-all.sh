#!/usr/bin/env bash
# Every check of the project, in the order a reviewer would run them. Run from anywhere:
#   bash scripts/test-all.sh
# Needs: Rust (rustup) with rustfmt, clippy and the thumbv7em-none-eabihf target.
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

step "hybrid-core feature matrix: std, serde"
cargo test -p hybrid-core --locked --no-default-features --features std --lib
cargo build -p hybrid-core --locked --features serde

step "firmware target: hybrid-core for thumbv7em-none-eabihf (Cortex-M4F)"
cargo build -p hybrid-core --locked --target thumbv7em-none-eabihf --release

step "docs (cargo doc, warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "benchmarks compile (cargo bench --no-run)"
cargo bench -p hybrid-benches --locked --no-run

printf '\nall checks passed\n' >&2
