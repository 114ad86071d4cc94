#!/usr/bin/env bash
# PX4's own unit tests of AttitudeControl and RateControl, UNCHANGED, from a PX4 release
# checkout (or any tree with PX4's paths, like a minimal extract):
#   src/modules/mc_att_control/AttitudeControl/AttitudeControlTest.cpp
#   src/lib/rate_control/rate_control_test.cpp
# built and run with the system's gtest (Debian libgtest-dev)
#   (1) against PX4's own AttitudeControl.cpp and rate_control.cpp, and
#   (2) against our drop-ins (crates/hybrid-core-c/px4: AttitudeControl.hpp and
#       lib/rate_control/rate_control.hpp on hybrid-core's C ABI). Our include directory comes
#       first, so <AttitudeControl.hpp> and <lib/rate_control/rate_control.hpp> resolve to
#       ours (checked from the compiler's dependency list); PX4's matrix library and mathlib
#       come from the checkout. PX4's test never calls setHysteresis, so the hybrid's delta is
#       compiled in: -DHYBRID_PX4_DEFAULT_DELTA=<delta> sets the drop-in's default. Deltas run:
#       0 (stock PX4's sign), 0.11 (the thesis' hybrid) and $HYBRID_DELTA if it is another.
#   (3) our own gtest suites (crates/hybrid-core-c/px4/tests) against PX4's matrix library
#       instead of our small one.
# Prints PX4's tag (git describe --tags, or "unknown" when PX4_DIR is not the top of a git
# checkout) and every run's gtest results, with the convergence pairs that failed.
#
# Exit status 0 only if PX4's class passes everything, our drop-ins pass everything at
# delta 0, and our own suites pass. Failures of PX4's test at delta > 0 are reported, not
# fatal: PX4's convergence test flips the measured quaternion's sign every step and so
# assumes a sign-invariant law, which the hybrid is not inside its band (see
# crates/hybrid-core-c/px4/tests/attitude_control_test.cpp).
#
# Usage: scripts/px4-tests.sh PX4_DIR        (e.g. a checkout of PX4-Autopilot at v1.15.2)
# Env:   HYBRID_DELTA (default 0): an extra delta to run, a plain decimal like 0.05
#        CXX (default g++), CARGO_TARGET_DIR (default <repo>/target)
# Needs: g++ (C++17), libgtest-dev, cargo. Builds in <target>/px4-tests, never in PX4_DIR.
set -euo pipefail

usage() {
  echo "usage: $0 PX4_DIR   (a PX4 release checkout, e.g. PX4-Autopilot at v1.15.2)" >&2
  exit 2
}
[ $# -eq 1 ] || usage
[ -d "$1" ] || { echo "$0: no such directory: $1" >&2; exit 2; }

repo=$(cd "$(dirname "$0")/.." && pwd -P)
px4=$(cd "$1" && pwd -P)
cxx=${CXX:-g++}
target=${CARGO_TARGET_DIR:-$repo/target}
build=$target/px4-tests
dropins=$repo/crates/hybrid-core-c/px4
abi_include=$repo/crates/hybrid-core-c/include

extra_delta=${HYBRID_DELTA:-0}
if ! [[ $extra_delta =~ ^([0-9]+(\.[0-9]*)?|\.[0-9]+)$ ]]; then
  echo "$0: HYBRID_DELTA must be a non-negative decimal like 0.11, got '$extra_delta'" >&2
  exit 2
fi
deltas=(0 0.11)
if ! awk -v d="$extra_delta" 'BEGIN { exit !(d == 0 || d == 0.11) }'; then
  deltas+=("$extra_delta")
fi

att_dir=$px4/src/modules/mc_att_control/AttitudeControl
rate_dir=$px4/src/lib/rate_control
for f in "$att_dir/AttitudeControl.cpp" "$att_dir/AttitudeControlTest.cpp" \
  "$rate_dir/rate_control.cpp" "$rate_dir/rate_control_test.cpp" \
  "$px4/src/lib/matrix/matrix/math.hpp"; do
  [ -f "$f" ] || { echo "$0: $f missing: is $px4 a PX4 tree?" >&2; exit 2; }
done

if top=$(git -C "$px4" rev-parse --show-toplevel 2>/dev/null) && [ "$(cd "$top" && pwd -P)" = "$px4" ]; then
  px4_version="$(git -C "$px4" describe --tags 2>/dev/null || echo "no tag") (commit $(git -C "$px4" rev-parse HEAD))"
else
  px4_version="unknown (not a git checkout)"
fi

echo "==> hybrid-core-c staticlib (cargo build -p hybrid-core-c)" >&2
cargo build --quiet --manifest-path "$repo/Cargo.toml" -p hybrid-core-c
lib=$target/debug/libhybrid_core_c.a
[ -f "$lib" ] || { echo "$0: $lib was not built" >&2; exit 1; }

rm -rf "$build"
mkdir -p "$build/shims/uORB/topics"

# Two shims of headers PX4's build generates (our own lines, written here).
cat > "$build/shims/px4_boardconfig.h" <<'EOF'
/* Written by scripts/px4-tests.sh. PX4's build generates this header from the board's
 * Kconfig; nothing the tested classes, matrix or mathlib use needs a CONFIG_ symbol. */
#pragma once
EOF
cat > "$build/shims/uORB/topics/rate_ctrl_status.h" <<'EOF'
/* Written by scripts/px4-tests.sh. PX4's uORB generator makes this header from
 * msg/RateCtrlStatus.msg; only the plain struct, with that message's fields, is needed
 * (RateControl::getRateControlStatus fills it). */
#pragma once
#include <stdint.h>
struct rate_ctrl_status_s {
	uint64_t timestamp;     /* [us] */
	float rollspeed_integ;  /* rate integrators */
	float pitchspeed_integ;
	float yawspeed_integ;
	float wheel_rate_integ; /* fixed-wing ground steering only */
};
EOF

flags=(-std=c++17 -O2 -Wall -Wextra)
px4_inc=(-I"$px4/src" -I"$px4/src/lib" -I"$px4/src/lib/matrix"
  -I"$px4/platforms/common/include" -I"$build/shims")
theirs_inc=(-I"$att_dir" "${px4_inc[@]}")
ours_inc=(-I"$dropins" -I"$abi_include" "${px4_inc[@]}")
link=(-lgtest -lgtest_main -pthread -ldl -lm)

# The header a translation unit really includes for <name>, from g++'s dependency list.
resolved() { # resolved NAME SOURCE FLAGS...
  local name=$1 source=$2
  shift 2
  "$cxx" "$@" -MM "$source" | tr ' \\' '\n\n' | grep -E "/$name\$" || true
}

# Runs a test program; its log is $build/<label>.log; returns the program's status.
run_test() { # run_test LABEL PROGRAM
  local rc=0
  "$2" > "$build/$1.log" 2>&1 || rc=$?
  return $rc
}

results=()
all_ok=1

# One line per run: passed/ran, the failed tests, the failed input combinations.
record() { # record LOG_LABEL WHAT TEST_FILE RC gate|report
  local label=$1 what=$2 file=$3 rc=$4 gates=$5 log=$build/$1.log
  local ran passed failed pairs line
  ran=$(sed -n 's/^\[==========\] \([0-9]*\) tests\{0,1\} from .* ran\..*/\1/p' "$log" | tail -1)
  passed=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) tests\{0,1\}\..*/\1/p' "$log" | tail -1)
  failed=$(sed -n 's/^\[  FAILED  \] \([A-Za-z_][^ ]*\)\( (.*)\)\{0,1\}$/\1/p' "$log" | sort -u | tr '\n' ' ')
  pairs=$(awk '/^--- Input combination:/ { c = $4 " " $5 }
    /: Failure$/ && c != "" && !(c in seen) { seen[c] = 1; l = l (l ? ", " : "") "(" c ")" }
    END { print l }' "$log")
  line=$(printf '%-34s %-28s %s/%s passed' "$what" "$file" "${passed:-0}" "${ran:-?}")
  [ -n "$failed" ] && line+="; FAILED: ${failed% }"
  [ -n "$pairs" ] && line+="; failing input combinations: $pairs"
  [ "$rc" -ne 0 ] && [ -z "$failed" ] && line+="; exit status $rc"
  results+=("$line")
  if [ "$gates" = gate ] && [ "$rc" -ne 0 ]; then
    all_ok=0
  fi
  echo "--- $what, $file (log $log)"
  grep -E '^\[ +(OK|FAILED) +\] [A-Za-z]' "$log" || true
}

cd "$build"

echo "==> (1) PX4's classes with PX4's tests" >&2
"$cxx" "${flags[@]}" "${theirs_inc[@]}" -c "$att_dir/AttitudeControl.cpp" -o px4_AttitudeControl.o
"$cxx" "${flags[@]}" "${theirs_inc[@]}" -c "$att_dir/AttitudeControlTest.cpp" -o px4_AttitudeControlTest.o
"$cxx" px4_AttitudeControlTest.o px4_AttitudeControl.o -o px4_attitude_control_test "${link[@]}"
"$cxx" "${flags[@]}" "${theirs_inc[@]}" -c "$rate_dir/rate_control.cpp" -o px4_rate_control.o
"$cxx" "${flags[@]}" "${theirs_inc[@]}" -c "$rate_dir/rate_control_test.cpp" -o px4_rate_control_test.o
"$cxx" px4_rate_control_test.o px4_rate_control.o -o px4_rate_control_test "${link[@]}"
rc=0; run_test px4-AttitudeControlTest ./px4_attitude_control_test || rc=$?
record px4-AttitudeControlTest "PX4's AttitudeControl" AttitudeControlTest.cpp "$rc" gate
rc=0; run_test px4-rate_control_test ./px4_rate_control_test || rc=$?
record px4-rate_control_test "PX4's RateControl" rate_control_test.cpp "$rc" gate

echo "==> (2) our drop-ins with PX4's tests" >&2
for header in AttitudeControl.hpp rate_control.hpp; do
  source=$att_dir/AttitudeControlTest.cpp
  [ "$header" = rate_control.hpp ] && source=$rate_dir/rate_control_test.cpp
  got=$(resolved "$header" "$source" "${flags[@]}" "${ours_inc[@]}")
  case "$got" in
    "$dropins"/*) echo "    <$header> -> $got" >&2 ;;
    *) echo "$0: <$header> resolved to '$got', not to our drop-in under $dropins" >&2; exit 1 ;;
  esac
done
for d in "${deltas[@]}"; do
  "$cxx" "${flags[@]}" -DHYBRID_PX4_DEFAULT_DELTA="$d" "${ours_inc[@]}" \
    "$att_dir/AttitudeControlTest.cpp" "$lib" -o "ours_attitude_control_test_$d" "${link[@]}"
  rc=0; run_test "ours-delta-$d-AttitudeControlTest" "./ours_attitude_control_test_$d" || rc=$?
  gate=report
  [ "$d" = 0 ] && gate=gate
  record "ours-delta-$d-AttitudeControlTest" "our AttitudeControl, delta $d" AttitudeControlTest.cpp "$rc" "$gate"
done
# RateControl has no delta: one run.
"$cxx" "${flags[@]}" "${ours_inc[@]}" "$rate_dir/rate_control_test.cpp" "$lib" \
  -o ours_rate_control_test "${link[@]}"
rc=0; run_test ours-rate_control_test ./ours_rate_control_test || rc=$?
record ours-rate_control_test "our RateControl" rate_control_test.cpp "$rc" gate

echo "==> (3) our own suites with PX4's matrix library" >&2
for suite in attitude_control_test rate_control_test; do
  "$cxx" "${flags[@]}" "${ours_inc[@]}" "$dropins/tests/$suite.cpp" "$lib" \
    -o "suite_$suite" "${link[@]}"
  rc=0; run_test "suite-$suite" "./suite_$suite" || rc=$?
  record "suite-$suite" "our suite with PX4's matrix" "$suite.cpp" "$rc" gate
done

echo "==> (4) PX4's class and ours side by side at delta 0, on random inputs" >&2
"$cxx" "${flags[@]}" -I"$att_dir" "${ours_inc[@]}" "$dropins/tests/compare_with_px4.cpp" "$lib" \
  -o compare_with_px4 -pthread -ldl -lm
rc=0
compare=$(./compare_with_px4) || rc=$?
echo "$compare"
results+=("$(printf '%-34s %-28s %s' "PX4's class vs ours, delta 0" compare_with_px4.cpp "${compare#compare_with_px4: }")")
[ "$rc" -ne 0 ] && all_ok=0

echo
echo "PX4 tree:    $px4"
echo "PX4 version: $px4_version"
echo "Compiler:    $("$cxx" --version | head -1)"
printf '%s\n' "${results[@]}"
if [ "$all_ok" = 1 ]; then
  echo "OK: PX4's classes pass PX4's tests, our drop-ins pass them at delta 0, our suites pass, ours matches PX4's class on random inputs."
  exit 0
fi
echo "FAILED: see the lines above and the logs in $build." >&2
exit 1
