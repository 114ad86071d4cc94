//! The C ABI from C: gcc builds the C programs against `include/hybrid_core.h` and the
//! staticlib cargo built for this test (`-Wall -Wextra -Werror -pedantic`, once plainly and
//! once with `-fsanitize=address,undefined`), runs them, and:
//! - `tests/c/contract.c` checks the documented status codes, config errors in words, held
//!   NaN inputs, the hysteresis and the rate PID's terms;
//! - `examples/c/scenario.c` runs the firmware example's closed loop through the ABI; every
//!   line equals, bit for bit, the same loop in Rust (`examples/firmware-m4f/src/scenario.rs`,
//!   compiled here too).
//!
//! Skipped with a message where `gcc` is missing.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[path = "../../../examples/firmware-m4f/src/scenario.rs"]
#[allow(dead_code)]
mod scenario;

mod common;

use hybrid_core::Controller;
use std::path::{Path, PathBuf};
use std::process::Command;

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("c-programs");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn have_gcc() -> bool {
    let ok = Command::new("gcc").arg("--version").output().is_ok();
    if !ok {
        common::skip("gcc not found");
    }
    ok
}

/// Builds `source` into `name` (with the sanitizers when `sanitize`), returns the program.
fn build(source: &Path, name: &str, sanitize: bool) -> PathBuf {
    let exe = out_dir().join(name);
    let mut cmd = Command::new("gcc");
    cmd.args([
        "-std=c11",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-O2",
    ])
    .arg("-I")
    .arg(crate_dir().join("include"))
    .arg(source)
    .arg(common::staticlib())
    .args(["-lm", "-lpthread", "-ldl"])
    .arg("-o")
    .arg(&exe);
    if sanitize {
        cmd.args([
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            "-g",
        ]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "gcc {} failed:\n{}",
        source.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

fn run(exe: &Path) -> String {
    let out = Command::new(exe)
        .env("ASAN_OPTIONS", "detect_leaks=1:abort_on_error=0")
        .env("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.is_empty(),
        "{} failed ({}):\n{stderr}",
        exe.display(),
        out.status
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_contract_holds_from_c() {
    if !have_gcc() {
        return;
    }
    let source = crate_dir().join("tests/c/contract.c");
    for sanitize in [false, true] {
        let name = if sanitize { "contract-san" } else { "contract" };
        let stdout = run(&build(&source, name, sanitize));
        assert!(stdout.contains(" checks, 0 failed"), "{stdout}");
    }
}

/// The Rust loop's lines: the same scenario, the core called directly.
fn rust_lines() -> Vec<String> {
    let mut ctrl = scenario::controller().unwrap();
    let mut plant = scenario::Scenario::new();
    (0..scenario::STEPS)
        .map(|_| plant.tick(|m, sp| ctrl.step(m, sp)).to_string())
        .collect()
}

#[test]
fn the_firmware_scenario_from_c_equals_rust_bit_for_bit() {
    if !have_gcc() {
        return;
    }
    let source = crate_dir().join("../../examples/c/scenario.c");
    let expected = rust_lines();
    for sanitize in [false, true] {
        let name = if sanitize { "scenario-san" } else { "scenario" };
        let stdout = run(&build(&source, name, sanitize));
        let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("step ")).collect();
        assert_eq!(lines.len(), expected.len(), "{name}: tick count");
        for (c, rust) in lines.iter().zip(&expected) {
            assert_eq!(*c, rust, "{name}: first difference");
        }
        // The loop is the one the firmware test describes: h jumps once, to -1.
        assert!(
            stdout.contains("done ticks=3000 jumps=1 faults=0"),
            "{stdout}"
        );
    }
}
