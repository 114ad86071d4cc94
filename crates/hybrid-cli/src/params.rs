//! `hybrid params LOG.ulg`: the attitude and rate-loop gains of the vehicle in a PX4 flight
//! log as a `[[controllers]]` entry of a scenario file (keys of the `baseline` cascade, SI
//! units), ready to paste, with comments saying which PX4 version and airframe the log is
//! from, which attitude law that firmware ran and which parameters the log lacks (the
//! scenario's defaults then stand).

use crate::Failure;
use clap::Args;
use hybrid_ulog::{AttitudeLaw, Ulog};
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ParamsArgs {
    /// A PX4 flight log (.ulg).
    #[arg(value_name = "LOG.ulg")]
    log: PathBuf,
}

/// `hybrid params`.
pub fn command(args: &ParamsArgs) -> Result<(), Failure> {
    let log = hybrid_ulog::read(&args.log, &[]).map_err(|e| Failure::Input(e.to_string()))?;
    print!("{}", controller_entry(&log));
    Ok(())
}

/// A number as TOML (shortest form that reads back the same `f64`).
fn num(x: f64) -> String {
    let s = format!("{x}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// The `[[controllers]]` entry of the log's gains, with its comments.
pub fn controller_entry(log: &Ulog) -> String {
    let g = log.attitude_gains();
    let mut out = String::new();
    let version = log
        .px4_version()
        .map_or_else(|| "no ver_sw_release".to_string(), |v| v.to_string());
    let sw = log.info.get("ver_sw").map_or("?", String::as_str);
    let airframe = log
        .parameter("SYS_AUTOSTART")
        .map_or_else(|| "?".to_string(), |a| format!("{a}"));
    let _ = writeln!(
        out,
        "# From {}: PX4 {version} (ver_sw {sw}), SYS_AUTOSTART {airframe}{}.",
        log.file,
        if log.complete { "" } else { ", log truncated" }
    );
    match g.law {
        AttitudeLaw::Quaternion => {
            let _ = writeln!(
                out,
                "# Its attitude law is the quaternion law with MC_YAW_WEIGHT, the baseline's."
            );
        }
        AttitudeLaw::LegacyDcm => {
            let _ = writeln!(
                out,
                "# Its firmware ran the older rotation-matrix attitude law (no MC_YAW_WEIGHT; yaw \
                 weight from the desired tilt), not the baseline's: kp below is that law's gain \
                 (roll/pitch MC_*_P x 0.2 / MC_*_TC), yaw_weight left to the default."
            );
        }
    }
    if !g.missing.is_empty() {
        let _ = writeln!(
            out,
            "# Not in the log (the defaults stand): {}",
            g.missing.join(", ")
        );
    }
    let _ = writeln!(
        out,
        "[[controllers]]\nkind = \"baseline\"\nlabel = \"px4_log\""
    );
    let vector = |out: &mut String, key: &str, v: &[Option<f64>; 3]| {
        if v.iter().all(Option::is_some) {
            let items: Vec<String> = v.iter().map(|x| num(x.unwrap_or_default())).collect();
            let _ = writeln!(out, "{key} = [{}]", items.join(", "));
        }
    };
    vector(&mut out, "kp", &g.kp);
    if let Some(w) = g.yaw_weight {
        let _ = writeln!(out, "yaw_weight = {}", num(w));
    }
    vector(&mut out, "rate_limit_rad_s", &g.rate_limit_rad_s);
    vector(&mut out, "rate_p", &g.rate_p);
    vector(&mut out, "rate_i", &g.rate_i);
    vector(&mut out, "rate_d", &g.rate_d);
    vector(&mut out, "rate_ff", &g.rate_ff);
    vector(&mut out, "rate_integrator_limit", &g.rate_integrator_limit);
    out
}
