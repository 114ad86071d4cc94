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

/// The staticlib cargo built with this test: `target/<profile>/deps/libhybrid_core_c.a`,
/// beside the test program (`cargo test` leaves it there; only `cargo build` copies it up to
/// `target/<profile>/`, where an older one may lie).
#[allow(dead_code)] // firmware_c builds its own, for the M4F
pub fn staticlib() -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("the test program's path");
    let deps = exe.parent().expect("the test program's folder");
    let lib = deps.join("libhybrid_core_c.a");
    assert!(lib.exists(), "{} not built", lib.display());
    lib
}
