//! The C-calling firmware on an emulated Cortex-M4F: `examples/firmware-m4f-c` builds
//! `examples/c/scenario.c` with Debian's `arm-none-eabi-gcc` and newlib, links the staticlib
//! cargo builds for `thumbv7em-none-eabihf`, and runs on QEMU's `netduinoplus2` (the Rust
//! firmware's board and command). Checked:
//!
//! 1. **Equivalence.** Every tick's line equals, bit for bit, the Rust loop of
//!    `examples/firmware-m4f/src/scenario.rs` (compiled here): the C ABI on the M4F gives the
//!    same bits as the core on this host.
//! 2. **Instructions per step** through the ABI (QEMU's TCG plugin
//!    `examples/firmware-m4f/qemu-plugin/insn_marks.c`, less an empty pair of marks), per
//!    attitude and rate tick, beside the Rust firmware's figures in the README.
//! 3. **Footprint**: the whole firmware (`arm-none-eabi-size`) and the controller's share
//!    (the symbols of hybrid-core, hybrid-core-c, nalgebra, simba, num-traits and libm), the
//!    state, the stack of one step (painted by the firmware).
//! 4. **No panic path** from the ABI: in the call graph of the ELF (direct branches), no
//!    panicking function is reachable from any exported `hybrid_*` function but
//!    `hybrid_config_error_message`, whose float formatting (reached through `fmt`'s function
//!    pointers) keeps core's internal asserts.
//!
//! Skipped, with a message, where `arm-none-eabi-gcc` or `qemu-system-arm` is missing
//! (`.ci/run` installs them).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[path = "../../../examples/firmware-m4f/src/scenario.rs"]
#[allow(dead_code)]
mod scenario;

mod common;

use hybrid_core::Controller;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const QEMU_TIMEOUT: Duration = Duration::from_secs(120);

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn have(program: &str) -> bool {
    let ok = Command::new(program).arg("--version").output().is_ok();
    if !ok {
        common::skip(&format!("{program} not found (.ci/run installs it)"));
    }
    ok
}

/// The firmware's ELF: the staticlib for the M4F (its own target dir, so this nested cargo
/// never waits for the outer one's lock), then make.
fn build() -> PathBuf {
    let target_dir = root().join("target/firmware-c");
    let cargo = option_env!("CARGO").unwrap_or("cargo");
    let out = Command::new(cargo)
        .current_dir(root())
        .args([
            "build",
            "-p",
            "hybrid-core-c",
            "--target",
            "thumbv7em-none-eabihf",
            "--release",
            "--locked",
        ])
        .env("CARGO_TARGET_DIR", &target_dir)
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "staticlib build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target_dir.join("thumbv7em-none-eabihf/release/libhybrid_core_c.a");
    let build_dir = target_dir.join("elf");
    let out = Command::new("make")
        .arg("-B")
        .arg("-C")
        .arg(root().join("examples/firmware-m4f-c"))
        .arg(format!("LIB={}", lib.display()))
        .arg(format!("BUILD={}", build_dir.display()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "make failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    build_dir.join("firmware-m4f-c.elf")
}

fn tool(program: &str, args: &[&str], elf: &Path) -> String {
    let out = Command::new(program).args(args).arg(elf).output().unwrap();
    assert!(out.status.success(), "{program} failed");
    String::from_utf8(out.stdout).unwrap()
}

fn run_qemu(elf: &Path, extra: &[String]) -> String {
    let mut child = Command::new("qemu-system-arm")
        .args(["-machine", "netduinoplus2", "-nographic"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(extra)
        .arg("-kernel")
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        stdout.read_to_string(&mut s).map(|_| s)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            panic!("QEMU did not exit within {QEMU_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = reader.join().unwrap().unwrap();
    assert!(status.success(), "firmware exited with {status}:\n{out}");
    out
}

fn field(stdout: &str, prefix: &str, key: &str) -> u64 {
    stdout
        .lines()
        .find(|l| l.starts_with(prefix))
        .and_then(|l| {
            l.split_whitespace()
                .find_map(|w| w.strip_prefix(&format!("{key}=")))
        })
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {key}= in the {prefix} line:\n{stdout}"))
}

fn spread(mut xs: Vec<u64>) -> (u64, u64, u64) {
    xs.sort_unstable();
    (xs[0], xs[xs.len() / 2], xs[xs.len() - 1])
}

/// The call graph of `elf` (demangled names): each function and the functions its direct
/// branches (`bl`, `b`, `b.w`, conditional `b<cc>.w`, `blx` to a symbol) reach. Indirect
/// calls (`blx rN`) are not followed; the core and the ABI make none (no trait objects, no
/// function pointers).
fn call_graph(elf: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let dis = tool(
        "arm-none-eabi-objdump",
        &["-d", "-C", "--no-show-raw-insn"],
        elf,
    );
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut current = String::new();
    for line in dis.lines() {
        if let Some(name) = line
            .split_once(" <")
            .filter(|(addr, _)| !addr.is_empty() && addr.chars().all(|c| c.is_ascii_hexdigit()))
            .and_then(|(_, rest)| rest.strip_suffix(">:"))
        {
            current = name.to_string();
            graph.entry(current.clone()).or_default();
            continue;
        }
        // An instruction line: "addr:\tmnemonic\toperands <target+0x..>".
        let mut fields = line.split('\t');
        let mnemonic = fields.nth(1).unwrap_or("").trim();
        let is_branch = mnemonic.starts_with('b')
            && !mnemonic.starts_with("bic")
            && !mnemonic.starts_with("bfc")
            && !mnemonic.starts_with("bfi")
            && !mnemonic.starts_with("bkpt");
        if !is_branch {
            continue;
        }
        let Some((_, target)) = fields.next().and_then(|operands| operands.split_once(" <")) else {
            continue;
        };
        let target = target.strip_suffix('>').unwrap_or(target);
        let target = target.split_once("+0x").map_or(target, |(name, _)| name);
        if target != current {
            graph
                .entry(current.clone())
                .or_default()
                .insert(target.to_string());
        }
    }
    graph
}

/// Functions that only exist to panic.
fn is_panic(name: &str) -> bool {
    let name = name.trim_start_matches('<');
    name.starts_with("core::panicking::")
        || name.contains("rust_begin_unwind")
        || name.contains("unwrap_failed")
        || name.contains("expect_failed")
        || name.starts_with("core::slice::index::")
        || name.contains("slice_error_fail")
        || name.contains("str_index_overflow_fail")
}

/// Everything reachable from `roots` in `graph`.
fn reachable(graph: &BTreeMap<String, BTreeSet<String>>, roots: &[String]) -> BTreeSet<String> {
    let mut seen: BTreeSet<String> = roots.iter().cloned().collect();
    let mut todo: Vec<String> = roots.to_vec();
    while let Some(f) = todo.pop() {
        for callee in graph.get(&f).into_iter().flatten() {
            if seen.insert(callee.clone()) {
                todo.push(callee.clone());
            }
        }
    }
    seen
}

#[test]
fn the_c_firmware_equals_rust_and_reports_its_cost() {
    if !(have("arm-none-eabi-gcc") && have("qemu-system-arm") && have("gcc") && have("make")) {
        return;
    }
    let elf = build();

    // The instruction-counting plugin and the firmware's mark.
    let plugin = root().join("target/firmware-c/insn_marks.so");
    let gcc = Command::new("gcc")
        .args([
            "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&plugin)
        .arg(root().join("examples/firmware-m4f/qemu-plugin/insn_marks.c"))
        .output()
        .unwrap();
    assert!(gcc.status.success(), "plugin build failed");
    let mark = tool("arm-none-eabi-nm", &[], &elf)
        .lines()
        .find_map(|l| l.strip_suffix(" T insn_mark"))
        .map(|a| format!("0x{a}"))
        .expect("insn_mark in the symbol table");
    let counts_path = root().join("target/firmware-c/insn-counts.txt");
    let arg = format!(
        "{},mark={mark},out={}",
        plugin.display(),
        counts_path.display()
    );
    let stdout = run_qemu(&elf, &["-plugin".to_string(), arg]);

    // 1. Bit for bit against the Rust loop.
    let mut ctrl = scenario::controller().unwrap();
    let mut plant = scenario::Scenario::new();
    let rust: Vec<scenario::Record> = (0..scenario::STEPS)
        .map(|_| plant.tick(|m, sp| ctrl.step(m, sp)))
        .collect();
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("step ")).collect();
    assert_eq!(lines.len(), rust.len());
    for (c, r) in lines.iter().zip(&rust) {
        assert_eq!(*c, r.to_string(), "first difference");
    }
    assert!(stdout.contains("done ticks=3000 jumps=1 faults=0"));

    // 2. Instructions per step.
    let counts: Vec<u64> = std::fs::read_to_string(&counts_path)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(
        counts.len(),
        rust.len() + 1,
        "a calibration pair, then one per tick"
    );
    let (mut attitude, mut rate) = (Vec::new(), Vec::new());
    for (record, count) in rust.iter().zip(&counts[1..]) {
        let n = count - counts[0];
        if record.attitude_tick {
            attitude.push(n);
        } else {
            rate.push(n);
        }
    }
    let (a, r) = (spread(attitude), spread(rate));
    assert!(r.0 > 100 && r.2 < a.0, "rate {r:?} vs attitude {a:?}");
    assert!(a.2 < 20_000, "attitude ticks {a:?}");

    // 3. Footprint.
    let berkeley = tool("arm-none-eabi-size", &[], &elf);
    let sizes: Vec<u64> = berkeley
        .lines()
        .nth(1)
        .unwrap()
        .split_whitespace()
        .take(3)
        .map(|w| w.parse().unwrap())
        .collect();
    let (text, data, bss) = (sizes[0], sizes[1], sizes[2]);
    let symbols = tool("arm-none-eabi-nm", &["-C", "-S", "--size-sort"], &elf);
    let (mut ctrl_flash, mut abi_flash) = (0, 0);
    for line in symbols.lines() {
        let mut words = line.splitn(4, ' ');
        let (Some(_), Some(size), Some(kind), Some(name)) =
            (words.next(), words.next(), words.next(), words.next())
        else {
            continue;
        };
        if !matches!(kind, "T" | "t" | "R" | "r") {
            continue;
        }
        let size = u64::from_str_radix(size, 16).unwrap();
        let abi = name.starts_with("hybrid_") || name.contains("hybrid_core_c::");
        let core = [
            "hybrid_core::",
            "nalgebra::",
            "simba::",
            "num_traits::",
            "libm::",
        ]
        .iter()
        .any(|c| name.contains(c));
        if abi {
            abi_flash += size;
        }
        if abi || core {
            ctrl_flash += size;
        }
    }
    let state = field(&stdout, "memory", "state");
    let stack_step = field(&stdout, "memory", "stack_step");
    assert!(stack_step > 0 && stack_step < 4096);

    // 4. No panic path from the ABI: nothing reachable from an exported `hybrid_*` function
    // (the error message aside: core's float formatting keeps internal asserts) panics.
    let graph = call_graph(&elf);
    let roots: Vec<String> = graph
        .keys()
        .filter(|f| f.starts_with("hybrid_") && *f != "hybrid_config_error_message")
        .cloned()
        .collect();
    assert!(
        roots.iter().any(|f| f == "hybrid_cascade_f32_step"),
        "the call graph lacks the ABI: {roots:?}"
    );
    let reached = reachable(&graph, &roots);
    let panics: Vec<&String> = reached.iter().filter(|f| is_panic(f)).collect();
    assert!(
        panics.is_empty(),
        "panic paths reachable from the ABI: {panics:?}"
    );
    // The parser does see branches to panics: core's float formatting (linked for the error
    // message, which reaches it through `fmt::Arguments`' function pointers) calls them.
    let panic_callers = graph
        .values()
        .filter(|callees| callees.iter().any(|c| is_panic(c)))
        .count();
    assert!(
        panic_callers > 0,
        "the call graph follows no branch (objdump format?)"
    );

    eprintln!(
        "firmware_c: instructions per step through the C ABI (QEMU counts instructions), \
         min/median/max:\n  attitude tick: {}/{}/{}\n  rate tick: {}/{}/{}\n\
         firmware: flash {} B (text {text} + data {data}), static RAM {} B\n\
         controller's share: flash {ctrl_flash} B (of which the ABI {abi_flash} B), RAM \
         {} B (state storage {state} + stack of one step {stack_step})\n\
         no panic reachable from the {} ABI functions linked ({} functions reached); \
         {panic_callers} functions of core's float formatting call panics",
        a.0,
        a.1,
        a.2,
        r.0,
        r.1,
        r.2,
        text + data,
        data + bss,
        state + stack_step,
        roots.len(),
        reached.len(),
    );
}
