//! # firmware-m4f: the hybrid cascade on a Cortex-M4F
//!
//! Bare-metal firmware for `thumbv7em-none-eabihf`, run on QEMU's `netduinoplus2` board
//! (STM32F405, Cortex-M4 with FPU). At start-up it builds the core's hybrid kinematic cascade
//! in `f32` from the thesis config; its main loop then waits for each SysTick period of the
//! 1 kHz rate loop and steps the cascade against the built-in plant of [`scenario`] for
//! 3 s. It prints one line per tick over semihosting (the moments and `eta_e` as bit patterns,
//! `h` and the jump count), then its memory figures, and exits with status 0, or 1 on an
//! error, an input fault or a panic.
//!
//! `cargo run --release` from this folder runs it (`.cargo/config.toml` sets the target and
//! QEMU as the runner). The host test `tests/tests/firmware_qemu.rs` builds and runs it,
//! compares every line with the same loop computed on the host, and counts instructions per
//! step with the TCG plugin `qemu-plugin/insn_marks.c`, which watches [`insn_mark`].

#![no_std]
#![no_main]

mod scenario;

use core::fmt::{self, Write as _};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use hybrid_core::{AttitudeSetpoint, Cascade, CascadeOutput, ConfigError, Controller, Measurement};
use scenario::{RATE_HZ, STEPS, Scenario};

/// Core clock of QEMU's STM32F405 model \[Hz\] (fixed at 168 MHz; real silicon starts on its
/// 16 MHz internal oscillator until the PLL is set up). QEMU does not model cycles, so the
/// pacing below keeps the loop's shape, not real-time accuracy.
const CORE_HZ: u32 = 168_000_000;

#[entry]
fn main() -> ! {
    let status = match run() {
        Ok(()) => debug::EXIT_SUCCESS,
        Err(e) => {
            if let Ok(mut err) = hio::hstderr() {
                let _ = print_line(&mut err, format_args!("firmware-m4f: {e}"));
            }
            debug::EXIT_FAILURE
        }
    };
    debug::exit(status);
    loop {
        cortex_m::asm::wfi();
    }
}

fn run() -> Result<(), Error> {
    let mut out = hio::hstdout().map_err(|()| Error::Semihosting)?;
    let peripherals = cortex_m::Peripherals::take().ok_or(Error::Peripherals)?;

    // Start-up: build the controller once from its validated config.
    let mut ctrl = build_controller().map_err(Error::Config)?;

    // Stack needed by one step, per kind of tick: a dry run on copies, painted per step.
    let (stack_attitude, stack_rate) = probe_step_stack(&ctrl);
    // The firmware's own peak stack: paint the free RAM now, look at it after the run.
    stack::paint_free();

    // The rate-loop clock: SysTick wraps every 1 ms (polled; a real firmware would run the
    // step in its interrupt or in an RTIC/Embassy task woken by it).
    let mut syst = peripherals.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(CORE_HZ / RATE_HZ - 1);
    syst.clear_current();
    syst.enable_counter();

    print_line(
        &mut out,
        format_args!(
            "firmware-m4f: hybrid kinematic cascade (f32), rate loop {RATE_HZ} Hz, \
             attitude law every {} ticks, {STEPS} ticks",
            ctrl.config().attitude_divider
        ),
    )?;
    // An empty bracket first: the plugin's calibration (what two marks cost by themselves).
    insn_mark();
    insn_mark();
    let mut scenario = Scenario::new();
    let (mut jumps, mut faults) = (0, 0);
    for _ in 0..STEPS {
        while !syst.has_wrapped() {}
        let record = scenario.tick(|meas, sp| {
            insn_mark();
            let out = control_step(&mut ctrl, meas, sp);
            insn_mark();
            out
        });
        jumps = record.jumps;
        faults += u32::from(record.fault);
        print_line(&mut out, format_args!("{record}"))?;
    }
    syst.disable_counter();

    print_line(
        &mut out,
        format_args!(
            "memory state={} stack_attitude={stack_attitude} stack_rate={stack_rate} \
             stack_peak={}",
            core::mem::size_of::<Cascade<f32>>(),
            stack::peak()
        ),
    )?;
    print_line(
        &mut out,
        format_args!("done ticks={STEPS} jumps={jumps} faults={faults}"),
    )?;
    if faults > 0 {
        return Err(Error::Faults(faults));
    }
    Ok(())
}

/// The controller's construction, kept out of line so its code has its own symbol (the host
/// test adds it to the controller's flash share).
#[unsafe(no_mangle)]
#[inline(never)]
fn build_controller() -> Result<Cascade<f32>, ConfigError> {
    scenario::controller()
}

/// One controller step, out of line for the same reason: attitude law (on attitude ticks)
/// and rate PID; moments normalized to `[-1, 1]`.
#[unsafe(no_mangle)]
#[inline(never)]
fn control_step(
    ctrl: &mut Cascade<f32>,
    meas: &Measurement<f32>,
    sp: &AttitudeSetpoint<f32>,
) -> CascadeOutput<f32> {
    ctrl.step(meas, sp)
}

/// The mark the instruction-counting plugin watches: it reads its instruction counter each
/// time this function's first instruction runs and reports the count between the two marks
/// of each pair.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn insn_mark() {
    // SAFETY: an empty asm block; it only keeps the call (and memory accesses around it)
    // where it is written.
    unsafe { core::arch::asm!("", options(nostack, preserves_flags)) }
}

/// The deepest stack one step uses, over the whole scenario, for attitude and rate ticks.
fn probe_step_stack(ctrl: &Cascade<f32>) -> (usize, usize) {
    let mut ctrl = ctrl.clone();
    let mut scenario = Scenario::new();
    let (mut attitude, mut rate) = (0, 0);
    for _ in 0..STEPS {
        scenario.tick(|meas, sp| {
            let (out, used) = stack::use_of(|| control_step(&mut ctrl, meas, sp));
            let deepest = if out.attitude_tick {
                &mut attitude
            } else {
                &mut rate
            };
            *deepest = used.max(*deepest);
            out
        });
    }
    (attitude, rate)
}

/// Stack measurement by painting: fill unused stack with a pattern, run, find the lowest
/// word that changed. Nothing else runs meanwhile (no interrupts are enabled).
mod stack {
    use core::ptr;

    const PAINT: u32 = 0x5aa5_c33c;
    /// Painted below the current stack pointer for one measured call \[bytes\].
    pub const WINDOW: usize = 4096;
    /// Left unpainted right below the stack pointer (room for the painting itself) \[bytes\].
    const GUARD: usize = 64;

    unsafe extern "C" {
        /// cortex-m-rt: the lowest address the stack may grow to (end of static RAM).
        static _stack_end: u32;
        /// cortex-m-rt: the initial stack pointer (top of RAM).
        static _stack_start: u32;
    }

    fn bottom() -> usize {
        (&raw const _stack_end) as usize
    }

    fn top() -> usize {
        (&raw const _stack_start) as usize
    }

    fn sp() -> usize {
        cortex_m::register::msp::read() as usize
    }

    #[inline(always)]
    fn paint(from: usize, to: usize) {
        let mut p = from;
        while p < to {
            // SAFETY: `[from, to)` is free stack below the stack pointer, inside RAM, and
            // word-aligned; nothing else uses it while we run.
            unsafe { ptr::write_volatile(p as *mut u32, PAINT) };
            p += 4;
        }
    }

    /// The lowest address in `[from, to)` whose word is not the pattern (`to` if none).
    fn lowest_used(from: usize, to: usize) -> usize {
        let mut p = from;
        // SAFETY: as in `paint`: word-aligned RAM below the stack pointer, read only.
        while p < to && unsafe { ptr::read_volatile(p as *const u32) } == PAINT {
            p += 4;
        }
        p
    }

    /// Runs `f`; gives its result and the stack it used \[bytes below this function's stack
    /// pointer\], `WINDOW` meaning "at least that much".
    #[inline(never)]
    pub fn use_of<R>(f: impl FnOnce() -> R) -> (R, usize) {
        let sp = sp();
        let from = (sp - WINDOW).max(bottom());
        paint(from, sp - GUARD);
        let r = f();
        (r, sp - lowest_used(from, sp))
    }

    /// Paints all free stack below the current stack pointer.
    pub fn paint_free() {
        paint(bottom(), sp() - GUARD);
    }

    /// The deepest the stack has been since [`paint_free`] \[bytes from the top of RAM\].
    pub fn peak() -> usize {
        top() - lowest_used(bottom(), top())
    }
}

/// Why the run failed.
enum Error {
    Semihosting,
    Peripherals,
    Config(ConfigError),
    Line,
    Faults(u32),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Semihosting => f.write_str("semihosting output unavailable"),
            Self::Peripherals => f.write_str("core peripherals already taken"),
            // The field only: printing the offending value would link f64 formatting
            // (about 14 KiB of flash) for a message that should never appear.
            Self::Config(e) => write!(f, "bad controller config: {}", e.field),
            Self::Line => f.write_str("output line too long"),
            Self::Faults(n) => write!(f, "{n} ticks with input faults"),
        }
    }
}

/// Formats one line into a stack buffer and writes it with a single semihosting call.
fn print_line(out: &mut hio::HostStream, args: fmt::Arguments<'_>) -> Result<(), Error> {
    let mut line = Line {
        buf: [0; 160],
        len: 0,
    };
    line.write_fmt(args).map_err(|_| Error::Line)?;
    line.write_str("\n").map_err(|_| Error::Line)?;
    out.write_all(&line.buf[..line.len])
        .map_err(|()| Error::Semihosting)
}

struct Line {
    buf: [u8; 160],
    len: usize,
}

impl fmt::Write for Line {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        let dst = self.buf.get_mut(self.len..end).ok_or(fmt::Error)?;
        dst.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    if let Ok(mut err) = hio::hstderr() {
        let _ = print_line(&mut err, format_args!("firmware-m4f: {info}"));
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
