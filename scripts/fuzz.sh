#!/usr/bin/env bash
# Run every fuzz target (fuzz/fuzz_targets, cargo-fuzz on the nightly toolchain) for the
# given time, each on its committed seed corpus (fuzz/corpus/TARGET, left unchanged: new
# inputs go to target/fuzz-corpus/TARGET), and print each target's last libFuzzer stats line
# (executions, coverage). A crash stops with libFuzzer's report and the input saved under
# fuzz/artifacts/TARGET/.
#   bash scripts/fuzz.sh SECONDS_PER_TARGET [TARGET ...]     (default: every target)
#   JOBS=2 bash scripts/fuzz.sh 600                          (two targets at a time)
# Needs: rustup's nightly toolchain and cargo-fuzz (`cargo install --locked cargo-fuzz`).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?usage: scripts/fuzz.sh SECONDS [TARGET ...]}
shift
targets=("$@")
if [ "${#targets[@]}" -eq 0 ]; then
  mapfile -t targets < <(cd fuzz && cargo +nightly fuzz list)
fi
jobs=${JOBS:-1}
root=$(pwd)
(cd fuzz && cargo +nightly fuzz build -O)

run_one() {
  local t=$1
  local work="$root/target/fuzz-corpus/$t"
  local log="$root/target/fuzz-logs/$t.log"
  mkdir -p "$work" "$(dirname "$log")"
  if (cd "$root/fuzz" && cargo +nightly fuzz run -O "$t" "$work" "corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 \
        >"$log" 2>&1); then
    local stats
    stats=$(grep -E '^#[0-9]+' "$log" | tail -1)
    local execs
    execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
    printf '%-16s ok   %s executions; last: %s\n' "$t" "${execs:-?}" "$stats"
  else
    printf '%-16s FAIL (see %s)\n' "$t" "$log"
    tail -30 "$log" >&2
    return 1
  fi
}
export -f run_one
export root seconds
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {}
