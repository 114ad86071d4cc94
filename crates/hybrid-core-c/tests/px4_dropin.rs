//! The PX4 drop-ins from C++: g++ builds our gtest suites `px4/tests/attitude_control_test.cpp`
//! and `px4/tests/rate_control_test.cpp` against the drop-ins `px4/AttitudeControl.hpp` and
//! `px4/lib/rate_control/rate_control.hpp` (with our matrix header, no PX4 tree), the C++
//! wrapper and the staticlib cargo built for this test (`-std=c++17 -Wall -Wextra -Werror`,
//! once plainly and once with `-fsanitize=address,undefined`; the attitude suite once more
//! with `-DHYBRID_PX4_DEFAULT_DELTA=0.11`, the default the hybrid run of PX4's own test file
//! uses), runs them and reads gtest's summary: every test ran passed, none failed, and PX4's
//! cases are among them.
//!
//! PX4's own, unchanged test files run against the drop-ins in `scripts/px4-tests.sh`.
//! Skipped with a message where `g++` or the gtest headers are missing.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("px4-dropin");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn have_gxx_and_gtest() -> bool {
    if Command::new("g++").arg("--version").output().is_err() {
        common::skip("g++ not found");
        return false;
    }
    if !Path::new("/usr/include/gtest/gtest.h").exists() {
        common::skip(
            "gtest headers not found (/usr/include/gtest/gtest.h; apt install libgtest-dev)",
        );
        return false;
    }
    true
}

/// One build of a suite.
struct Variant {
    name: &'static str,
    sanitize: bool,
    defines: &'static [&'static str],
}

const PLAIN: Variant = Variant {
    name: "plain",
    sanitize: false,
    defines: &[],
};
const SANITIZED: Variant = Variant {
    name: "san",
    sanitize: true,
    defines: &[],
};
const DEFAULT_DELTA_HYBRID: Variant = Variant {
    name: "delta011",
    sanitize: false,
    defines: &["-DHYBRID_PX4_DEFAULT_DELTA=0.11"],
};

/// Builds the suite `px4/tests/<suite>.cpp` as `variant`, returns the program.
fn build(suite: &str, variant: &Variant) -> PathBuf {
    let source = crate_dir().join("px4/tests").join(format!("{suite}.cpp"));
    let exe = out_dir().join(format!("{suite}-{}", variant.name));
    let mut cmd = Command::new("g++");
    cmd.args(["-std=c++17", "-Wall", "-Wextra", "-Werror", "-O1"])
        .args(variant.defines)
        .arg("-I")
        .arg(crate_dir().join("px4"));
    if variant.sanitize {
        cmd.args([
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            "-g",
        ]);
    }
    cmd.arg(&source)
        .arg(common::staticlib())
        .args(["-lgtest", "-lgtest_main", "-pthread", "-ldl", "-lm"])
        .arg("-o")
        .arg(&exe);
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "g++ {} ({}) failed:\n{}",
        source.display(),
        variant.name,
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

/// gtest's summary of a run: the tests that ran, passed and failed, and the passing names.
#[derive(Debug)]
struct Summary {
    ran: usize,
    passed: usize,
    failed: usize,
    ok: Vec<String>,
}

fn count_after(line: &str, tag: &str) -> Option<usize> {
    line.strip_prefix(tag)?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn summary(stdout: &str) -> Summary {
    let mut s = Summary {
        ran: 0,
        passed: 0,
        failed: 0,
        ok: Vec::new(),
    };
    for line in stdout.lines() {
        if let Some(n) = count_after(line, "[==========] ").filter(|_| line.contains(" ran.")) {
            s.ran = n;
        } else if let Some(n) = count_after(line, "[  PASSED  ] ") {
            s.passed = n;
        } else if let Some(n) = count_after(line, "[  FAILED  ] ") {
            s.failed = n; // "[  FAILED  ] 2 tests, listed below:"
        } else if let Some(name) = line.strip_prefix("[       OK ] ") {
            s.ok.push(name.split_whitespace().next().unwrap_or("").to_owned());
        }
    }
    s
}

/// Runs `exe`, asserts a clean exit and an empty stderr (the sanitizers report there).
fn run(exe: &Path) -> String {
    let out = Command::new(exe)
        .env("ASAN_OPTIONS", "detect_leaks=1:abort_on_error=0")
        .env("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.is_empty(),
        "{} failed ({}):\n{stdout}\n{stderr}",
        exe.display(),
        out.status
    );
    stdout
}

fn check_suite(suite: &str, variants: &[&Variant], must_pass: &[&str]) {
    for variant in variants {
        let stdout = run(&build(suite, variant));
        let s = summary(&stdout);
        assert!(
            s.ran > 0,
            "{suite} ({}): no tests ran:\n{stdout}",
            variant.name
        );
        assert_eq!(s.failed, 0, "{suite} ({}):\n{stdout}", variant.name);
        assert_eq!(s.passed, s.ran, "{suite} ({}):\n{stdout}", variant.name);
        for name in must_pass {
            assert!(
                s.ok.iter().any(|ok| ok == name),
                "{suite} ({}): {name} did not pass:\n{stdout}",
                variant.name
            );
        }
    }
}

#[test]
fn attitude_control_dropin_passes_px4s_cases_and_ours() {
    if !have_gxx_and_gtest() {
        return;
    }
    check_suite(
        "attitude_control_test",
        &[&PLAIN, &SANITIZED, &DEFAULT_DELTA_HYBRID],
        &[
            // PX4's cases at delta 0 and 0.11.
            "BaselineAndHybrid/Px4CaseAtDelta.AllZeroCase/0",
            "BaselineAndHybrid/Px4CaseAtDelta.AllZeroCase/1",
            "BaselineAndHybrid/Px4CaseAtDelta.YawWeightScaling/0",
            "BaselineAndHybrid/Px4CaseAtDelta.YawWeightScaling/1",
            "Px4Convergence.AllPairsConvergeWithPx4Sign",
            "Px4Convergence.HybridConvergesOnEveryPair",
            "Px4Convergence.SetpointSignFlipChangesNothing",
            // What the hybrid promises instead.
            "HybridPromise.NoiseAcrossZeroInsideTheBandKeepsH",
            "HybridPromise.PastMinusDeltaHJumpsOnce",
            "HybridPromise.DeltaZeroGivesPx4sHandComputedValues",
            "HybridPromise.NanInputsAreHeld",
        ],
    );
}

#[test]
fn rate_control_dropin_passes_px4s_case_and_ours() {
    if !have_gxx_and_gtest() {
        return;
    }
    check_suite(
        "rate_control_test",
        &[&PLAIN, &SANITIZED],
        &[
            "RateControlPx4Case.AllZeroCase",
            "RateControlLaw.TermsMatchHandComputedValues",
            "RateControlLaw.SaturationFlagsStopWindup",
            "RateControlLaw.DtChangesScaleTheIntegratorStep",
            "RateControlLaw.UnusableDtFreezesTheIntegrator",
            "RateControlLaw.ResetOneAxisKeepsTheOthersExactly",
        ],
    );
}

#[test]
fn gtest_summaries_are_read() {
    let s = summary(
        "[==========] 3 tests from 2 test suites ran. (53 ms total)\n\
         [       OK ] A.B (0 ms)\n\
         [  PASSED  ] 2 tests.\n\
         [  FAILED  ] 1 test, listed below:\n\
         [  FAILED  ] C.D\n\
         \n 1 FAILED TEST\n",
    );
    assert_eq!((s.ran, s.passed, s.failed), (3, 2, 1));
    assert_eq!(s.ok, ["A.B"]);
}
