//! # hybrid-core-c: the core from C and C++
//!
//! A C ABI over [`hybrid_core`], for flight stacks written in C or C++ (PX4, the Crazyflie):
//! the baseline and hybrid cascades (attitude law with PX4's yaw weight and yaw-rate
//! feed-forward, then PX4's rate PID), the attitude law alone (PX4's `AttitudeControl` role),
//! the rate PID alone (PX4's `RateControl`), Mayhew's hybrid torque law (2.23) and the S^3
//! reference filter (2.38), each in `f32` (firmware) and `f64` (host). The header
//! `include/hybrid_core.h` is generated from this crate by cbindgen and committed; the test
//! `tests/header.rs` regenerates it and fails on a difference (`HYBRID_BLESS=1` rewrites it).
//! `include/hybrid_core.hpp` wraps it in C++ classes (RAII, no exceptions, no allocation).
//!
//! ## The contract
//!
//! - **Storage is the caller's.** Every controller is an opaque, fixed-size struct
//!   (`HybridCascadeF32`, ...) whose size and alignment are constants of the header
//!   (`HYBRID_CASCADE_F32_SIZE`, `HYBRID_STATE_ALIGN`), checked against the Rust types at
//!   build time. Declare it `static`, on the stack or in a class; `*_init` fills it. It holds
//!   no pointer and no resource: nothing to free, and a `memcpy` of it is a snapshot.
//! - **Every call returns a [`HybridStatus`].** A null or misaligned pointer, a state that
//!   was never initialized, a bad gain (with a [`HybridConfigError`] that names the field,
//!   the axis, the value and the rule, [`hybrid_config_error_message`] in words) and a NaN,
//!   infinite or zero input ([`HybridStatus::InputFault`]: the output is still written and
//!   holds the previous command, as the core does) are codes. Nothing is changed by a call
//!   that returns [`HybridStatus::NullPointer`], [`HybridStatus::Misaligned`],
//!   [`HybridStatus::NotInitialized`] or [`HybridStatus::InvalidConfig`].
//! - **Frames and units** are the core's: NED world, FRD body, `q = [w, x, y, z]` rotating
//!   body vectors into NED, rad and rad/s, moments normalized to `[-1, 1]` (the cascades) or
//!   N m (Mayhew's law). A flight stack in another convention converts at its edge (the
//!   Crazyflie example in `examples/c/crazyflie` does).
//! - **No allocator, no global state, no clock, no panics.** The core's `step` has no error
//!   path and never panics (fuzzed); this crate checks pointers before it touches them.
//!   Panic strategy: on a host, a panic that reached an `extern "C"` function would abort the
//!   process (Rust's rule for `extern "C"`); on a bare target (`target_os = "none"`) the
//!   `panic-handler` feature supplies a handler that executes a permanently undefined
//!   instruction (a HardFault the firmware's fault handler sees), then spins. The firmware
//!   test links the staticlib with `--gc-sections` and checks that no panic path survives.
//!
//! ## Safety (every `unsafe extern "C"` function)
//!
//! Each pointer argument is null or points to a live, aligned, initialized object of its
//! type (an array of the documented length for `const float *` arguments), writable where it
//! is an output; outputs overlap neither the state nor the inputs. A state is used by one
//! call at a time (the read-only getters `*_config`, `*_logic`, `*_integral` may overlap each
//! other, never a step or a setter). Null and misaligned pointers are detected and refused
//! with a status; dangling ones cannot be.
//!
//! `HYBRID_STATUS_NOT_INITIALIZED` detects storage that is zeroed (a `static`, or after
//! `memset`) and a state written by another build of the library (the tag mixes the version
//! and the layout). It cannot detect a stack variable that was never initialized: its bytes
//! may still hold an earlier state from the same address. Initialize every state with its
//! `*_init` (or zero it) before the first call.
//!
//! ## Quaternion signs
//!
//! The hybrid laws read the sign of `eta_e = q_d . q`: `q` and `-q` are the same attitude but
//! not the same input. Feed the measured `q` and the setpoint `q_d` sign-continuous over time
//! (an estimator's output normally is; a setpoint built from a wrapped yaw angle or from a
//! rotation matrix is not: flip it to the hemisphere of the previous one, as the PX4 drop-in
//! and the Crazyflie example do). The baseline (`HYBRID_SIGN_PX4_CANONICAL`) does not care.
//!
//! ## Threads
//!
//! A state is owned by one context at a time (one task, one interrupt); calls on different
//! states are independent. There is no shared or global data.

#![cfg_attr(target_os = "none", no_std)]
// Raw pointers from C are the point of this crate; every unsafe block says why it is sound.
#![allow(unsafe_code)]
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
// One contract for all of them: the crate docs' *Safety* section.
#![allow(clippy::missing_safety_doc)]

pub mod attitude;
pub mod cascade;
pub mod mayhew;
pub mod rate;
pub mod reference;
pub mod status;
mod storage;
pub mod types;

pub use attitude::*;
pub use cascade::*;
pub use mayhew::*;
pub use rate::*;
pub use reference::*;
pub use status::*;
pub use types::*;

/// Bare-metal panic handler: a permanently undefined instruction (HardFault), then spin.
/// Unreachable from the ABI (see the crate docs); here so the staticlib links into C.
#[cfg(all(target_os = "none", feature = "panic-handler"))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    #[cfg(target_arch = "arm")]
    // SAFETY: `udf` only raises the UsageFault/HardFault exception; it touches no memory.
    unsafe {
        core::arch::asm!("udf #0", options(nomem, nostack));
    }
    loop {
        core::hint::spin_loop();
    }
}
