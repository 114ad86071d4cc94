//! The firmware example `examples/firmware-m4f` on an emulated Cortex-M4F: built for
//! `thumbv7em-none-eabihf`, run under QEMU with its `.cargo/config.toml` runner command
//! (`netduinoplus2`, an STM32F405), and checked three ways:
//!
//! 1. **Equivalence.** Every tick it prints (moments and `eta_e` as `f32` bit patterns, `h`,
//!    the jump count) equals, bit for bit, the same loop run here on the host: the closed
//!    loop lives in the firmware's `src/scenario.rs`, which this test compiles too.
//!    Why the bits can be equal although the firmware's core does its math with `libm` and
//!    this host's with `std` (hybrid-tests enables `std`): the thesis cascade (yaw weight 1)
//!    and the scenario use only `+ - * /`, comparisons and `sqrt`, all correctly rounded by
//!    IEEE 754 in `f32` on both sides (x86-64 SSE, no x87 excess precision; the M4F's FPv4-SP
//!    with denormals on, its reset state; `libm`'s software `sqrtf` is correctly rounded like
//!    `sqrtss`), and Rust never fuses `a * b + c` into an FMA on its own. A config with yaw
//!    weight below 1 would add `atan2` and `sin_cos`, where `libm` and the host's C library
//!    round differently (on an x86-64 Debian host, `libm` 0.2.16's `sinf` and `cosf` differ
//!    from glibc's by 1 ulp on about 1.2 % of inputs in `[-3.2, 3.2]`, `atan2f` on 0.2 %,
//!    `sqrtf` never); then only an ulp bound could be promised.
//! 2. **Instructions per step**, counted by the TCG plugin `qemu-plugin/insn_marks.c`
//!    (built here with gcc) between the firmware's marks around each `control_step` call,
//!    for attitude ticks (attitude law + rate PID) and rate ticks (rate PID only). QEMU does
//!    not model cycles: these are instructions, and a real M4F spends at least as many
//!    cycles (more for divisions, square roots, loads and taken branches).
//! 3. **Footprint**: flash and RAM of the whole firmware (`arm-none-eabi-size`, Berkeley
//!    format: flash = text + data, static RAM = data + bss), and the controller's share:
//!    flash = the symbols (`arm-none-eabi-nm -S`) of hybrid-core, nalgebra, simba,
//!    num-traits and libm plus the firmware's two out-of-line wrappers `build_controller`
//!    and `control_step` (which inline `Cascade::new` and `Cascade::step`); RAM = the
//!    `Cascade<f32>` state plus the deepest stack of one step (measured by the firmware by
//!    stack painting). Bounds: under 32 KiB of flash and 2 KiB of RAM.
//!
//! Skipped, with a message, only where `qemu-system-arm` is missing (`.ci/run` installs it,
//! with `binutils-arm-none-eabi`). The figures are printed to stderr on every run.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failure

#[path = "../../examples/firmware-m4f/src/scenario.rs"]
mod scenario;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use hybrid_core::Controller;
use scenario::{Record, STEPS, Scenario};

/// How long one QEMU run may take (3 s of paced ticks, a loaded CI machine) before it is
/// killed and the test fails.
const QEMU_TIMEOUT: Duration = Duration::from_secs(120);

/// Issue 7's budget for the controller's share of a firmware.
const CONTROLLER_FLASH_MAX: u64 = 32 * 1024;
const CONTROLLER_RAM_MAX: u64 = 2 * 1024;

/// Crates whose code is the controller's (as `nm -C` spells their paths).
const CONTROLLER_CRATES: [&str; 5] = [
    "hybrid_core::",
    "nalgebra::",
    "simba::",
    "num_traits::",
    "libm::",
];
/// The firmware's out-of-line wrappers around `Cascade::new` and `Cascade::step`.
const CONTROLLER_WRAPPERS: [&str; 2] = ["build_controller", "control_step"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn firmware_dir() -> PathBuf {
    root().join("examples/firmware-m4f")
}

/// Where the firmware, the plugin and the counts go: its own target dir, so this nested
/// build never waits for the lock of the outer `cargo test`.
fn out_dir() -> PathBuf {
    root().join("target/firmware")
}

/// Writes straight to stderr, past the test harness' output capture, so skip notices and
/// figures show in every run's log.
fn report(text: &str) {
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// The built firmware, or `None` when QEMU is missing (both tests then skip).
fn firmware() -> Option<&'static PathBuf> {
    static ELF: OnceLock<Option<PathBuf>> = OnceLock::new();
    ELF.get_or_init(|| {
        if Command::new("qemu-system-arm")
            .arg("--version")
            .stdout(Stdio::null())
            .output()
            .is_err()
        {
            report(
                "firmware_qemu: SKIPPED: qemu-system-arm not found \
                 (apt-get install qemu-system-arm; .ci/run installs it)",
            );
            return None;
        }
        let cargo = option_env!("CARGO").unwrap_or("cargo");
        // From the firmware's folder, so its .cargo/config.toml (target) applies; without
        // the outer build's flags, which are for the host.
        let out = Command::new(cargo)
            .current_dir(firmware_dir())
            .args(["build", "--release", "--locked"])
            .env("CARGO_TARGET_DIR", out_dir())
            .env_remove("RUSTFLAGS")
            .env_remove("CARGO_ENCODED_RUSTFLAGS")
            .env_remove("CARGO_BUILD_TARGET")
            .output()
            .expect("cargo runs");
        assert!(
            out.status.success(),
            "firmware build failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        Some(out_dir().join("thumbv7em-none-eabihf/release/firmware-m4f"))
    })
    .as_ref()
}

/// The QEMU command of the firmware's `.cargo/config.toml` runner (the README's command),
/// as program and arguments, the ELF's path to be appended after `-kernel`.
fn runner() -> Vec<String> {
    let config = std::fs::read_to_string(firmware_dir().join(".cargo/config.toml")).unwrap();
    let line = config
        .lines()
        .find_map(|l| l.trim().strip_prefix("runner = "))
        .expect("a runner line");
    let words: Vec<String> = line
        .trim_matches('"')
        .split_whitespace()
        .map(String::from)
        .collect();
    assert_eq!(words.first().map(String::as_str), Some("qemu-system-arm"));
    assert_eq!(words.last().map(String::as_str), Some("-kernel"));
    words
}

/// Runs QEMU with `extra` arguments before `-kernel ELF`; its stdout, after checking that
/// the firmware exited with status 0 within the timeout.
fn run_qemu(elf: &Path, extra: &[String]) -> String {
    let mut words = runner();
    let kernel = words.pop().unwrap();
    words.extend(extra.iter().cloned());
    words.push(kernel);
    let mut child = Command::new(&words[0])
        .args(&words[1..])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("qemu starts");
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        stdout.read_to_string(&mut s).map(|_| s)
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        stderr.read_to_string(&mut s).map(|_| s)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "QEMU did not exit within {QEMU_TIMEOUT:?}: {}",
                words.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let (out, err) = (out.join().unwrap().unwrap(), err.join().unwrap().unwrap());
    assert!(
        status.success(),
        "firmware exited with {status} ({}):\n{err}\n{}",
        words.join(" "),
        out.lines().rev().take(5).collect::<Vec<_>>().join("\n")
    );
    out
}

/// The loop of the firmware, run on the host with the host's build of the core.
fn host_records() -> Vec<Record> {
    let mut ctrl = scenario::controller().unwrap();
    let mut scenario = Scenario::new();
    (0..STEPS)
        .map(|_| scenario.tick(|meas, sp| ctrl.step(meas, sp)))
        .collect()
}

/// The firmware's `step ...` lines.
fn step_lines(stdout: &str) -> Vec<&str> {
    stdout.lines().filter(|l| l.starts_with("step ")).collect()
}

/// The value of `key=value` on the firmware's line starting with `prefix`.
fn field(stdout: &str, prefix: &str, key: &str) -> u64 {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in the firmware's output"));
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {key}= in `{line}`"))
}

/// Distance in units in the last place between two `f32` bit patterns.
fn ulps(a: u32, b: u32) -> u64 {
    let ordered = |x: u32| {
        let x = i64::from(x as i32);
        if x < 0 { i64::from(i32::MIN) - x } else { x }
    };
    ordered(a).abs_diff(ordered(b))
}

#[test]
fn firmware_output_equals_the_host_bit_for_bit() {
    let Some(elf) = firmware() else { return };
    let stdout = run_qemu(elf, &[]);
    let firmware = step_lines(&stdout);
    let host = host_records();
    assert_eq!(firmware.len(), host.len(), "ticks printed by the firmware");
    for (line, record) in firmware.iter().zip(&host) {
        let expected = record.to_string();
        if *line != expected {
            let words: Vec<u32> = line
                .split_whitespace()
                .skip(5)
                .take(4)
                .map(|w| u32::from_str_radix(w, 16).unwrap_or(0))
                .collect();
            let mut off: Vec<u64> = record
                .moments
                .iter()
                .zip(&words)
                .map(|(&a, &b)| ulps(a, b))
                .collect();
            off.push(ulps(record.eta_e, words.get(3).copied().unwrap_or(0)));
            panic!(
                "tick {} differs (ulps of moments and eta_e: {off:?}):\n  firmware {line}\n  host     {expected}",
                record.k
            );
        }
    }
    // The scenario is what its docs say: one jump, at the second setpoint, no faults.
    let jumps: Vec<u32> = host
        .windows(2)
        .filter(|w| w[1].jumps != w[0].jumps)
        .map(|w| w[1].k)
        .collect();
    assert_eq!(jumps, [STEPS / 2], "ticks where h jumped");
    assert_eq!(field(&stdout, "done", "jumps"), 1);
    assert_eq!(field(&stdout, "done", "faults"), 0);
    report(&format!(
        "firmware_qemu: {} ticks of the firmware under QEMU equal the host's bit for bit \
         (moments, eta_e, h, jumps)",
        host.len()
    ));
}

/// `(min, median, max)`.
fn spread(mut xs: Vec<u64>) -> (u64, u64, u64) {
    xs.sort_unstable();
    (xs[0], xs[xs.len() / 2], xs[xs.len() - 1])
}

/// A tool's stdout, failing with a hint where binutils-arm-none-eabi is missing.
fn tool(program: &str, args: &[&str], elf: &Path) -> String {
    let out = Command::new(program)
        .args(args)
        .arg(elf)
        .output()
        .unwrap_or_else(|e| {
            panic!("{program}: {e} (apt-get install binutils-arm-none-eabi; .ci/run installs it)")
        });
    assert!(out.status.success(), "{program} failed");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn firmware_cost_per_step_and_footprint() {
    let Some(elf) = firmware() else { return };

    // The plugin, and the address of the firmware's mark.
    let plugin = out_dir().join("insn_marks.so");
    let source = firmware_dir().join("qemu-plugin/insn_marks.c");
    let gcc = Command::new("gcc")
        .args([
            "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&plugin)
        .arg(&source)
        .output()
        .expect("gcc runs");
    assert!(
        gcc.status.success(),
        "plugin build failed:\n{}",
        String::from_utf8_lossy(&gcc.stderr)
    );
    let symbols = tool("arm-none-eabi-nm", &["-C", "-S", "--size-sort"], elf);
    let mark = tool("arm-none-eabi-nm", &[], elf)
        .lines()
        .find_map(|l| l.strip_suffix(" T insn_mark"))
        .map(|addr| format!("0x{addr}"))
        .expect("insn_mark in the symbol table");

    let counts_path = out_dir().join("insn-counts.txt");
    let arg = format!(
        "{},mark={mark},out={}",
        plugin.display(),
        counts_path.display()
    );
    let stdout = run_qemu(elf, &["-plugin".to_string(), arg]);
    let host = host_records();
    let lines = step_lines(&stdout);
    assert_eq!(lines.len(), host.len());
    assert!(
        lines.iter().zip(&host).all(|(l, r)| *l == r.to_string()),
        "plugin run differs"
    );

    // Instructions per step: each pair's count minus the empty pair's.
    let counts: Vec<u64> = std::fs::read_to_string(&counts_path)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(
        counts.len(),
        host.len() + 1,
        "one calibration pair, then one pair per tick"
    );
    let calibration = counts[0];
    let (mut attitude, mut rate) = (Vec::new(), Vec::new());
    for (record, count) in host.iter().zip(&counts[1..]) {
        let n = count - calibration;
        if record.attitude_tick {
            attitude.push(n)
        } else {
            rate.push(n)
        }
    }
    let (a, r) = (spread(attitude), spread(rate));
    assert!(
        r.0 > 100 && r.2 < a.0,
        "rate ticks {r:?} cheaper than attitude ticks {a:?}"
    );
    assert!(a.2 < 20_000, "attitude ticks {a:?}");

    // Footprint of the whole firmware (Berkeley format: text data bss dec hex filename).
    let berkeley = tool("arm-none-eabi-size", &[], elf);
    let sizes: Vec<u64> = berkeley
        .lines()
        .nth(1)
        .unwrap()
        .split_whitespace()
        .take(3)
        .map(|w| w.parse().unwrap())
        .collect();
    let (text, data, bss) = (sizes[0], sizes[1], sizes[2]);

    // The controller's share: its crates' symbols and the two wrappers.
    let (mut ctrl_flash, mut ctrl_static_ram) = (0, 0);
    for line in symbols.lines() {
        let mut words = line.splitn(4, ' ');
        let (Some(_addr), Some(size), Some(kind), Some(name)) =
            (words.next(), words.next(), words.next(), words.next())
        else {
            continue;
        };
        let ours = CONTROLLER_WRAPPERS.contains(&name)
            || CONTROLLER_CRATES.iter().any(|c| name.contains(c));
        if !ours {
            continue;
        }
        let size = u64::from_str_radix(size, 16).unwrap();
        match kind {
            "T" | "t" | "R" | "r" => ctrl_flash += size,
            _ => ctrl_static_ram += size,
        }
    }
    let state = field(&stdout, "memory", "state");
    let stack_attitude = field(&stdout, "memory", "stack_attitude");
    let stack_rate = field(&stdout, "memory", "stack_rate");
    let stack_peak = field(&stdout, "memory", "stack_peak");
    // The firmware paints 4 KiB below the stack pointer per measured step: less was used.
    assert!(stack_attitude < 4096 && stack_rate < 4096);
    let ctrl_ram = ctrl_static_ram + state + stack_attitude.max(stack_rate);

    report(&format!(
        "firmware_qemu: instructions per controller step (QEMU counts instructions, not \
         cycles), min/median/max:\n  attitude tick (attitude law + rate PID): {}/{}/{}\n  \
         rate tick (rate PID only): {}/{}/{}\n\
         firmware: flash {} B (text {text} + data {data}), static RAM {} B (data + bss), \
         peak stack {stack_peak} B\n\
         controller's share: flash {ctrl_flash} B, RAM {ctrl_ram} B (state {state} + stack \
         of one step {} (attitude) / {stack_rate} (rate) + static {ctrl_static_ram})",
        a.0,
        a.1,
        a.2,
        r.0,
        r.1,
        r.2,
        text + data,
        data + bss,
        stack_attitude,
    ));
    assert!(
        ctrl_flash < CONTROLLER_FLASH_MAX,
        "controller flash {ctrl_flash} B over {CONTROLLER_FLASH_MAX}"
    );
    assert!(
        ctrl_ram < CONTROLLER_RAM_MAX,
        "controller RAM {ctrl_ram} B over {CONTROLLER_RAM_MAX}"
    );
}
