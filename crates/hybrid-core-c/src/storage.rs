//! The opaque states: caller-owned, fixed-size storage holding a tag and a core value.
//!
//! A state struct of the header is `uint64_t storage[N]` (8-byte aligned, `8 N` bytes).
//! Inside lies a [`Slot`]: a tag word that `*_init` writes and every call checks, then the
//! core controller. The core types are plain data (no pointers, no `Drop`), so the storage
//! may be copied and dropped by C freely. The build fails when a core type outgrows its
//! storage or needs a larger alignment (the `const` assertions of [`opaque!`]).

use crate::status::HybridStatus;

/// The tag and the value, as stored.
#[repr(C)]
pub(crate) struct Slot<V> {
    tag: u32,
    value: V,
}

/// A header state type and the core value it stores.
pub(crate) trait Opaque: Sized {
    /// The core value.
    type Value;
    /// Written by `*_init`, checked by every call (distinct per type, never 0).
    const TAG: u32;
}

/// Declares the storage struct of a state with its size constant, and checks at build time
/// that the core value (with its tag) fits and needs no larger alignment than 8.
macro_rules! opaque {
    ($name:ident, $value:ty, $words:expr, $tag:expr) => {
        impl $crate::storage::Opaque for $name {
            type Value = $value;
            const TAG: u32 = $tag;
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

/// The value in `state`, after checking the pointer and the tag.
pub(crate) fn get_mut<'a, S: Opaque>(state: *mut S) -> Result<&'a mut S::Value, HybridStatus> {
    check_mut(state)?;
    let slot = state.cast::<Slot<S::Value>>();
    // SAFETY: non-null and aligned; the tag is a plain `u32` at offset 0 (any bits are a valid
    // `u32`), inside the caller's storage.
    let tag = unsafe { (&raw const (*slot).tag).read() };
    if tag != S::TAG {
        return Err(HybridStatus::NotInitialized);
    }
    // SAFETY: the tag says `*_init` wrote a valid value here; the caller owns the storage
    // for the duration of the call and passes it to one call at a time.
    Ok(unsafe { &mut (*slot).value })
}

/// A shared view of the value in `state`.
pub(crate) fn get<'a, S: Opaque>(state: *const S) -> Result<&'a S::Value, HybridStatus> {
    get_mut(state.cast_mut()).map(|v| &*v)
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
