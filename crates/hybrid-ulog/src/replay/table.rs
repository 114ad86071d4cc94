//! The report: the agreement table and the hybrid's differences, as `hybrid replay` prints
//! them.

use super::run::Replay;

/// An error in rad/s, compactly (`1.5e-8`, `0.0152`).
fn rad_s(x: f64) -> String {
    if !x.is_finite() {
        "inf".into()
    } else if x == 0.0 {
        "0".into()
    } else if x < 1e-3 {
        format!("{x:.1e}")
    } else {
        format!("{x:.4}")
    }
}

fn percent(share: f64) -> String {
    format!("{:.1} %", share * 100.0)
}

/// The report `hybrid replay` prints and `ha.replay(...).table` holds: a heading, the
/// agreement table (per axis, every sample and the fresh ones) and the hybrid's differences.
pub fn table(r: &Replay) -> String {
    use comfy_table::{CellAlignment, Table, presets};
    use std::fmt::Write;
    let mut out = String::new();
    let version = r.px4_version.as_deref().unwrap_or("no ver_sw_release");
    let sw = r.ver_sw.as_deref().unwrap_or("?");
    let airframe = r.airframe.map_or_else(|| "?".into(), |a| format!("{a}"));
    let _ = writeln!(
        out,
        "{}: PX4 {version} (ver_sw {sw}), SYS_AUTOSTART {airframe}{}",
        r.file,
        if r.complete {
            ""
        } else {
            " (truncated: replayed up to its last whole record)"
        }
    );
    let chosen = if r.semantics == r.detected.semantics {
        format!("detected: {}", r.detected.reason)
    } else {
        format!(
            "asked for; detected {} ({})",
            r.detected.semantics.name(),
            r.detected.reason
        )
    };
    let _ = writeln!(
        out,
        "semantics {} ({chosen}): {}",
        r.semantics.name(),
        r.semantics.describe()
    );
    let _ = writeln!(
        out,
        "{} rate setpoints, {} replayed ({} with the attitude law off or overridden, {} before \
         the first inputs, {} with inputs not finite; {} parameter changes applied); input age \
         median / p95: attitude {:.2} / {:.2} ms, setpoint {:.2} / {:.2} ms",
        r.rates_samples,
        r.samples.len(),
        r.skipped_inactive,
        r.skipped_no_input,
        r.skipped_bad_input,
        r.parameter_changes,
        r.attitude_age_ms.0,
        r.attitude_age_ms.1,
        r.setpoint_age_ms.0,
        r.setpoint_age_ms.1,
    );
    let _ = writeln!(out);
    let fresh_ms = r.fresh_age_s * 1e3;
    let _ = writeln!(
        out,
        "Replay of the firmware's law against PX4's logged rate setpoint, |replay - log| [rad/s]; \
         fresh: attitude and setpoint at most {fresh_ms} ms old ({} samples)",
        r.fresh_samples
    );
    let mut t = Table::new();
    t.load_preset(presets::ASCII_MARKDOWN);
    t.set_header([
        "axis",
        "median",
        "p95",
        "max",
        "within 1e-3",
        "fresh median",
        "fresh p95",
        "fresh within 1e-3",
    ]);
    for (i, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let a = &r.agreement[i];
        let mut row = vec![
            axis.to_string(),
            rad_s(a.median),
            rad_s(a.p95),
            rad_s(a.max),
            percent(a.within_tolerance),
        ];
        match &r.fresh_agreement {
            Some(f) => row.extend([
                rad_s(f[i].median),
                rad_s(f[i].p95),
                percent(f[i].within_tolerance),
            ]),
            None => row.extend(["-".to_string(), "-".into(), "-".into()]),
        }
        t.add_row(row);
    }
    for c in 1..8 {
        if let Some(col) = t.column_mut(c) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    let _ = writeln!(out, "{t}");
    let h = &r.hybrid;
    let _ = writeln!(out);
    let span = h.sign_differs_span_s.map_or_else(String::new, |(a, b)| {
        format!(" (log time {a:.3} to {b:.3} s)")
    });
    let _ = writeln!(
        out,
        "Hybrid law (delta {}) on the same inputs, against hybrid-core's baseline{}: h differs from \
         the baseline's sign on {} of {} samples{span}; {} jumps of h, {} sign changes of the \
         baseline; rate setpoints differ by more than 1e-3 rad/s on {} samples; largest attitude \
         error {:.1} deg",
        h.delta,
        if r.semantics.is_legacy() {
            " (the quaternion law with this log's gains, w = 1, no feed-forward)"
        } else {
            ""
        },
        h.samples_sign_differs,
        r.samples.len(),
        h.hybrid_jumps,
        h.baseline_sign_changes,
        h.samples_rate_differs,
        h.max_error_deg,
    );
    let mut t = Table::new();
    t.load_preset(presets::ASCII_MARKDOWN);
    t.set_header([
        "axis",
        "|hybrid - baseline| median",
        "p95",
        "max",
        "hybrid vs log within 1e-3",
    ]);
    for (i, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let d = &h.rate_difference[i];
        t.add_row([
            axis.to_string(),
            rad_s(d.median),
            rad_s(d.p95),
            rad_s(d.max),
            percent(h.against_log[i].within_tolerance),
        ]);
    }
    for c in 1..5 {
        if let Some(col) = t.column_mut(c) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    let _ = write!(out, "{t}");
    out
}
