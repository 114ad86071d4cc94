//! Closed-loop tests of hybrid-attitude live in this crate's `tests/` folder; this library
//! is empty on purpose (a virtual workspace root cannot own test targets).
