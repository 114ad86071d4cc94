//! The Crazyflie controller's frame and unit conversions from C, without the firmware: gcc
//! builds `tests/c/crazyflie_frames.c` with `examples/c/crazyflie/src/hybrid_cf_frames.c`
//! against `include/hybrid_core.h` and the staticlib cargo built for this test
//! (`-std=c11 -Wall -Wextra -Werror -pedantic`, once plainly and once with
//! `-fsanitize=address,undefined`), runs it, and expects every check to pass: a nose-up
//! pitch, a left yaw and a right roll of the Crazyflie as NED/FRD quaternions, the
//! quaternion field order, arbitrary attitudes against R_ned = F R_cf F, the gyro axes, the
//! moments back to the legacy output and through the firmware's mixer equations, the gain
//! conversion, and the controller's pipeline flying a rigid-body Crazyflie in closed loop.
//!
//! Skipped with a message where `gcc` is missing. The firmware build and its Python tests
//! are `scripts/crazyflie.sh`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn crazyflie_src() -> PathBuf {
    crate_dir().join("../../examples/c/crazyflie/src")
}

fn out_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("crazyflie-frames");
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

fn build(name: &str, sanitize: bool) -> PathBuf {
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
    .arg("-I")
    .arg(crazyflie_src())
    .arg(crate_dir().join("tests/c/crazyflie_frames.c"))
    .arg(crazyflie_src().join("hybrid_cf_frames.c"))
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
        "gcc {name} failed:\n{}",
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
fn the_crazyflie_conversions_and_closed_loop_hold_from_c() {
    if !have_gcc() {
        return;
    }
    for sanitize in [false, true] {
        let name = if sanitize {
            "crazyflie-frames-san"
        } else {
            "crazyflie-frames"
        };
        let stdout = run(&build(name, sanitize));
        assert!(stdout.contains(" checks, 0 failed"), "{stdout}");
        // the three closed-loop flights ran
        assert_eq!(stdout.matches("flew to").count(), 3, "{stdout}");
    }
}
