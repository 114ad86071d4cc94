//! What the C-side tests share.

/// A missing tool skips the test with a message, or fails it where every tool is required
/// (`.ci/run` sets `HYBRID_REQUIRE_C_TOOLS=1`, so CI cannot pass with these tests skipped).
pub fn skip(why: &str) {
    assert!(
        std::env::var_os("HYBRID_REQUIRE_C_TOOLS").is_none(),
        "{why}, and HYBRID_REQUIRE_C_TOOLS is set: install it (.ci/run does)"
    );
    eprintln!("skipped: {why}");
}
