//! The opaque states: caller-owned, fixed-size storage holding a tag and a core value.
//!
//! A state struct of the header is `uint64_t storage[N]` (8-byte aligned, `8 N` bytes).
//! Inside lies a [`Slot`]: a 64-bit tag that `*_init` writes and every call checks (it mixes
//! the type, the crate version and the value's layout, so zeroed storage and a state saved
//! by another build read as not initialized), then the core controller. The core types are plain data (no pointers, no `Drop`), so the storage
//! may be copied and dropped by C freely. The build fails when a core type outgrows its
//! storage or needs a larger alignment (the `const` assertions of [`opaque!`]).

use crate::status::HybridStatus;

/// The tag and the value, as stored.
#[repr(C)]
pub(crate) struct Slot<V> {
    tag: u64,
    value: V,
}

/// FNV-1a over `bytes`, at compile time.
const fn fnv1a(bytes: &[u8], mut hash: u64) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    hash
}

/// A state's tag: its type's base tag mixed with the crate version and the value's size and
/// alignment, so a state written by another build (another layout) reads as not initialized.
pub(crate) const fn tag_of<V>(base: u32) -> u64 {
    let mut hash = fnv1a(env!("CARGO_PKG_VERSION").as_bytes(), 0xcbf2_9ce4_8422_2325);
    hash = fnv1a(&(size_of::<V>() as u64).to_le_bytes(), hash);
    hash = fnv1a(&(align_of::<V>() as u64).to_le_bytes(), hash);
    hash = fnv1a(&base.to_le_bytes(), hash);
    // Never 0: zeroed storage must not match.
    if hash == 0 { 1 } else { hash }
}

/// A header state type and the core value it stores.
pub(crate) trait Opaque: Sized {
    /// The core value.
    type Value;
    /// Written by `*_init`, checked by every call (distinct per type and build, never 0).
    const TAG: u64;
}

/// Declares the storage struct of a state with its size constant, and checks at build time
/// that the core value (with its tag) fits and needs no larger alignment than 8.
macro_rules! opaque {
    ($name:ident, $value:ty, $words:expr, $tag:expr) => {
        impl $crate::storage::Opaque for $name {
            type Value = $value;
            const TAG: u64 = $crate::storage::tag_of::<$value>($tag);
        }
        const _: () = {
            assert!(
                core::mem::size_of::<$crate::storage::Slot<$value>>()
                    <= core::mem::size_of::<$name>()
            );
            assert!(
                core::mem::align_of::<$crate::storage::Slot<$value>>()
                    <= core::mem::align_of::<$name>()
            );
            assert!(core::mem::size_of::<$name>() == 8 * $words);
            assert!(core::mem::align_of::<$name>() == $crate::HYBRID_STATE_ALIGN);
        };
    };
}
pub(crate) use opaque;

/// Fills `state` with `value` and its tag.
pub(crate) fn init<S: Opaque>(state: *mut S, value: S::Value) -> Result<(), HybridStatus> {
    check_mut(state)?;
    // SAFETY: `state` is non-null, aligned to 8 (>= the slot's alignment, checked at build
    // time) and points to `size_of::<S>()` writable bytes (>= the slot's size).
    unsafe {
        state
            .cast::<Slot<S::Value>>()
            .write(Slot { tag: S::TAG, value })
    };
    Ok(())
}

/// The slot in `state`, after checking the pointer and the tag.
fn checked_slot<S: Opaque>(state: *const S) -> Result<*const Slot<S::Value>, HybridStatus> {
    if state.is_null() {
        return Err(HybridStatus::NullPointer);
    }
    if !state.is_aligned() {
        return Err(HybridStatus::Misaligned);
    }
    let slot = state.cast::<Slot<S::Value>>();
    // SAFETY: non-null and aligned; the tag is a plain `u64` at offset 0 of the caller's
    // storage (initialized memory per the contract: static, zeroed or filled by `*_init`).
    let tag = unsafe { (&raw const (*slot).tag).read() };
    if tag != S::TAG {
        return Err(HybridStatus::NotInitialized);
    }
    Ok(slot)
}

/// The value in `state`, after checking the pointer and the tag.
pub(crate) fn get_mut<'a, S: Opaque>(state: *mut S) -> Result<&'a mut S::Value, HybridStatus> {
    let slot = checked_slot(state.cast_const())?.cast_mut();
    // SAFETY: the tag says this build's `*_init` wrote a valid value here; the caller owns
    // the storage for the duration of the call and passes it to one call at a time.
    Ok(unsafe { &mut (*slot).value })
}

/// A shared view of the value in `state` (the getters: no exclusive reference is formed).
pub(crate) fn get<'a, S: Opaque>(state: *const S) -> Result<&'a S::Value, HybridStatus> {
    let slot = checked_slot(state)?;
    // SAFETY: as in `get_mut`; only read, so readers may overlap each other (not a step).
    Ok(unsafe { &(*slot).value })
}

fn check_mut<S>(state: *mut S) -> Result<(), HybridStatus> {
    if state.is_null() {
        Err(HybridStatus::NullPointer)
    } else if !state.is_aligned() {
        Err(HybridStatus::Misaligned)
    } else {
        Ok(())
    }
}

/// Reads a C input struct after checking the pointer.
pub(crate) fn read<T: Copy>(ptr: *const T) -> Result<T, HybridStatus> {
    if ptr.is_null() {
        Err(HybridStatus::NullPointer)
    } else if !ptr.is_aligned() {
        Err(HybridStatus::Misaligned)
    } else {
        // SAFETY: non-null and aligned; the C types are plain data in which every bit
        // pattern is valid (floats, integers; no `bool`, no enum).
        Ok(unsafe { ptr.read() })
    }
}

/// Checks an output pointer; the write happens in [`write`].
pub(crate) fn check_out<T>(ptr: *mut T) -> Result<(), HybridStatus> {
    check_mut(ptr)
}

/// Writes an output checked by [`check_out`].
pub(crate) fn write<T>(ptr: *mut T, value: T) {
    if !ptr.is_null() && ptr.is_aligned() {
        // SAFETY: non-null and aligned, writable per the caller's contract.
        unsafe { ptr.write(value) };
    }
}

/// `Ok(())` as `HybridStatus::Ok`, an error as itself.
pub(crate) fn status(result: Result<HybridStatus, HybridStatus>) -> HybridStatus {
    result.unwrap_or_else(|e| e)
}

/// The `*_logic` getters: `h` and the jump counter of the law in `state`, read by `of`.
pub(crate) fn write_logic<S: Opaque>(
    state: *const S,
    h: *mut i8,
    jumps: *mut u32,
    of: impl FnOnce(&S::Value) -> hybrid_core::LogicState,
) -> HybridStatus {
    status((|| {
        check_out(h)?;
        check_out(jumps)?;
        let logic = of(get(state)?);
        write(h, logic.h.as_i8());
        write(jumps, logic.jumps);
        Ok(HybridStatus::Ok)
    })())
}
