//! Overrides (`--set PATH=VALUE`, Python `overrides=`): the first line is a key path, the
//! rest a TOML value, applied to a bundled scenario and validated. Never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

const BASE: &str = include_str!("../../scenarios/antx_hover_disturbed.toml");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (path, value) = text.split_once('\n').unwrap_or((text, "1.0"));
    let Ok(table) = toml::from_str::<toml::Table>(&format!("v = {value}")) else {
        return;
    };
    let Some(value) = table.get("v").cloned() else {
        return;
    };
    let Ok(base) = quad_sim::Scenario::from_toml(BASE) else {
        return;
    };
    let _ = base.with_overrides([(path, value)], "<fuzz>");
});
