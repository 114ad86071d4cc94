//! Puts `memory.x` (the board's memory map) where cortex-m-rt's `link.x` finds it, and links
//! with `link.x`. Done here rather than in `.cargo/config.toml`'s rustflags so a `RUSTFLAGS`
//! in the environment cannot drop the linker script.

use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    std::fs::write(out.join("memory.x"), include_bytes!("memory.x"))?;
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=--nmagic");
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    Ok(())
}
