//! How much memory a run's record takes, and the budget it must fit in: a run that keeps its
//! record (`hybrid plot`, Python `run`) allocates every column up front, so a scenario asking
//! for more than the budget is refused before anything is allocated, with the size it would
//! need. Runs without a record (`hybrid run`, which logs as it runs; batches; campaigns) keep
//! their memory bounded whatever the duration and are not limited.
//!
//! A campaign keeps one row per run: [`CAMPAIGN_ROW_BYTES`] each, checked the same way.
//!
//! The budget is [`DEFAULT_BUDGET_BYTES`] (8 GiB: a third of a 24 GiB machine, leaving room
//! for a few runs in parallel), or the environment variable `HYBRID_MEMORY_BUDGET`: a number
//! of bytes, or with a unit (`500MB`, `16GiB`; k, M, G, T in powers of 1000, Ki, Mi, Gi, Ti
//! in powers of 1024).

use crate::Scenario;
use crate::model::plant::Plant;

/// The budget when `HYBRID_MEMORY_BUDGET` is not set \[bytes\].
pub const DEFAULT_BUDGET_BYTES: u64 = 8 << 30;

/// The environment variable that sets the budget.
pub const BUDGET_ENV: &str = "HYBRID_MEMORY_BUDGET";

/// Bytes of one recorded row of an attitude run: `t`, five quaternions, five 3-vectors,
/// `h`, the error angle.
pub const ATTITUDE_ROW_BYTES: u64 = 8 + 5 * 32 + 5 * 24 + 1 + 8;

/// Bytes the quadrotor adds to a row: position, its setpoint, velocity, thrust setpoint,
/// four motor thrusts.
pub const QUADROTOR_ROW_BYTES: u64 = 3 * 24 + 8 + 32;

/// Bytes one campaign run keeps, an upper estimate (its row, metrics and strings, and its
/// share of the tables written from them): `scripts/soak.sh` measured 2.7 KiB per run (a
/// 10^6-run campaign peaked at 2.66 GiB resident, 2026-12-17).
pub const CAMPAIGN_ROW_BYTES: u64 = 3 * 1024;

/// `text` as a number of bytes (`"1234"`, `"500MB"`, `"16GiB"`, `"1.5G"`).
pub fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number.parse().ok()?;
    let scale: f64 = match unit.trim().trim_end_matches(['B', 'b']) {
        "" => 1.0,
        "k" | "K" => 1e3,
        "M" | "m" => 1e6,
        "G" | "g" => 1e9,
        "T" | "t" => 1e12,
        "Ki" => 1024.0,
        "Mi" => 1024.0 * 1024.0,
        "Gi" => 1024.0 * 1024.0 * 1024.0,
        "Ti" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return None,
    };
    let bytes = value * scale;
    (bytes.is_finite() && bytes >= 0.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// The budget: `HYBRID_MEMORY_BUDGET` if set (an error naming it if it does not parse),
/// else [`DEFAULT_BUDGET_BYTES`].
pub fn budget_bytes() -> Result<u64, String> {
    match std::env::var(BUDGET_ENV) {
        Ok(text) => parse_bytes(&text).ok_or_else(|| {
            format!("{BUDGET_ENV}={text:?} is not a size (write bytes, or 500MB, 16GiB)")
        }),
        Err(_) => Ok(DEFAULT_BUDGET_BYTES),
    }
}

/// The bytes the record of one run of `scenario` takes.
pub fn record_bytes(scenario: &Scenario) -> u64 {
    let row = ATTITUDE_ROW_BYTES
        + match scenario.plant {
            Plant::Quadrotor(_) => QUADROTOR_ROW_BYTES,
            _ => 0,
        };
    scenario.timing.steps.saturating_add(1).saturating_mul(row)
}

/// A size for people, in powers of 1024 like the default budget: `1.5 GiB`, `320.0 MiB`.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    let units = [
        ("TiB", 1u64 << 40),
        ("GiB", 1 << 30),
        ("MiB", 1 << 20),
        ("KiB", 1 << 10),
    ];
    for (unit, size) in units {
        if bytes >= size {
            return format!("{:.1} {unit}", b / size as f64);
        }
    }
    format!("{bytes} bytes")
}

/// `Ok` when `runs` records of `scenario` fit in the budget; otherwise the reason, naming
/// `duration_s`, the size needed and the budget.
pub fn check_records(scenario: &Scenario, runs: usize) -> Result<(), String> {
    let budget = budget_bytes()?;
    let need = record_bytes(scenario).saturating_mul(runs as u64);
    if need <= budget {
        return Ok(());
    }
    Err(format!(
        "duration_s: recording {} plant steps of {runs} run{} would take {}, over the memory \
         budget of {} (set {BUDGET_ENV} to raise it); shorten duration_s, or run without a \
         record (`hybrid run` logs as it runs)",
        scenario.timing.steps,
        if runs == 1 { "" } else { "s" },
        human(need),
        human(budget),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_and_without_units() {
        assert_eq!(parse_bytes("1234"), Some(1234));
        assert_eq!(parse_bytes("500MB"), Some(500_000_000));
        assert_eq!(parse_bytes("16GiB"), Some(16 << 30));
        assert_eq!(parse_bytes(" 1.5G "), Some(1_500_000_000));
        assert_eq!(parse_bytes("2KiB"), Some(2048));
        for bad in ["", "lots", "-1", "1e3", "5 parsecs", "NaN"] {
            assert_eq!(parse_bytes(bad), None, "{bad}");
        }
    }
}
