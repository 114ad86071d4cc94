//! The metrics table `hybrid run` prints (one row per metric, one column per controller)
//! and the summary `hybrid campaign` prints (one row per group), as Markdown tables
//! (readable in a terminal, pastable into notes and issues).

use comfy_table::{CellAlignment, Table, presets};
use quad_sim::experiment::campaign::GroupSummary;
use quad_sim::{Metrics, RunResult, Scenario};

/// The line above the table.
pub fn heading(scenario: &Scenario, source: &str) -> String {
    format!(
        "{} ({source}), seed {}: {} s at {} Hz",
        scenario.file.name,
        scenario.seed(),
        scenario.file.duration_s,
        scenario.timing.plant_hz
    )
}

/// `x` with `digits` decimals, `-` when there is none.
pub(crate) fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
}

fn triple_u(v: [u32; 3]) -> String {
    format!("{} / {} / {}", v[0], v[1], v[2])
}

fn triple_f(v: [f64; 3]) -> String {
    format!("{:.2} / {:.2} / {:.2}", v[0], v[1], v[2])
}

/// Up to three jump times, then a count of the rest.
fn jump_times(t: &[f64]) -> String {
    if t.is_empty() {
        return "-".into();
    }
    let mut s: Vec<String> = t.iter().take(3).map(|x| format!("{x:.3}")).collect();
    if t.len() > 3 {
        s.push(format!("+{} more", t.len() - 3));
    }
    s.join(", ")
}

type Row = (&'static str, fn(&Metrics) -> String);

const ATTITUDE_ROWS: &[Row] = &[
    ("settle 10 deg [s]", |m| opt(m.settle_time_10deg_s, 3)),
    ("settle 5 deg [s]", |m| opt(m.settle_time_5deg_s, 3)),
    ("first within 10 deg [s]", |m| {
        opt(m.first_within_10deg_s, 3)
    }),
    ("att. error RMS [deg]", |m| {
        format!("{:.2}", m.att_err_rms_deg)
    }),
    ("att. error max [deg]", |m| {
        format!("{:.2}", m.att_err_max_deg)
    }),
    ("att. error final [deg]", |m| {
        format!("{:.3}", m.final_att_err_deg)
    }),
    ("rate error RMS [rad/s]", |m| {
        format!("{:.4}", m.rate_err_rms_rad_s)
    }),
    ("effort [u^2 s]", |m| format!("{:.4}", m.effort)),
    ("sign changes r/p/y", |m| triple_u(m.moment_sign_changes)),
    ("total variation r/p/y", |m| {
        triple_f(m.moment_total_variation)
    }),
    ("jumps", |m| m.jumps.to_string()),
    ("jump times [s]", |m| jump_times(&m.jump_times_s)),
    ("min h eta", |m| format!("{:.3}", m.min_h_eta)),
    ("path length [deg]", |m| format!("{:.1}", m.path_length_deg)),
    ("unwinding [deg]", |m| format!("{:.1}", m.unwinding_deg)),
];

const POSITION_ROWS: &[Row] = &[
    ("pos. error RMS [m]", |m| opt(m.pos_err_rms_m, 3)),
    ("pos. error max [m]", |m| opt(m.pos_err_max_m, 3)),
    ("pos. error final [m]", |m| opt(m.final_pos_err_m, 4)),
];

/// The table of `runs`, side by side.
pub fn metrics(runs: &[RunResult]) -> Table {
    let mut table = Table::new();
    table.load_preset(presets::ASCII_MARKDOWN);
    let mut header = vec!["metric".to_string()];
    header.extend(runs.iter().map(|r| r.label.clone()));
    table.set_header(header);
    let mut add = |name: &str, cell: &dyn Fn(&RunResult) -> String| {
        let mut row = vec![name.to_string()];
        row.extend(runs.iter().map(cell));
        table.add_row(row);
    };
    add("law", &|r| r.kind.name().to_string());
    if runs
        .iter()
        .any(|r| !matches!(r.status, quad_sim::ExitStatus::Completed))
    {
        add("status", &|r| r.status.name().to_string());
    }
    for (name, f) in ATTITUDE_ROWS {
        add(name, &|r| f(&r.metrics));
    }
    if runs.iter().any(|r| r.metrics.pos_err_rms_m.is_some()) {
        for (name, f) in POSITION_ROWS {
            add(name, &|r| f(&r.metrics));
        }
    }
    if runs.iter().any(|r| r.metrics.input_faults > 0) {
        add("input faults", &|r| r.metrics.input_faults.to_string());
    }
    for i in 1..=runs.len() {
        if let Some(col) = table.column_mut(i) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    table
}

/// A settling time \[s\]: `> T` when it is infinite (runs that never settle within the
/// `duration` T), `-` when undefined.
fn settle_cell(x: f64, duration: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.is_infinite() {
        format!("> {duration}")
    } else {
        format!("{x:.3}")
    }
}

fn number(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "-".into()
    }
}

fn percent(share: f64) -> String {
    number(100.0 * share, 1)
}

/// The summary `hybrid campaign` prints: one row per group (the setting column only when
/// something is swept); `duration` \[s\] bounds the settling times.
pub fn campaign(summaries: &[GroupSummary], duration: f64) -> Table {
    let mut table = Table::new();
    table.load_preset(presets::ASCII_MARKDOWN);
    let with_setting = summaries.iter().any(|s| !s.describe.is_empty());
    type Cell = (&'static str, fn(&GroupSummary, f64) -> String);
    let cells: &[Cell] = &[
        ("runs", |s, _| s.runs.to_string()),
        ("success %", |s, _| percent(s.success_rate)),
        ("settle median [s]", |s, d| {
            settle_cell(s.settle_median_s, d)
        }),
        ("settle p95 [s]", |s, d| settle_cell(s.settle_p95_s, d)),
        ("settle max [s]", |s, d| settle_cell(s.settle_max_s, d)),
        ("jumps mean", |s, _| number(s.jumps_mean, 2)),
        ("jumps max", |s, _| s.jumps_max.to_string()),
        ("jumped %", |s, _| percent(s.jumped_share)),
        ("sign changes median", |s, _| {
            number(s.sign_changes_median, 0)
        }),
        ("effort median", |s, _| number(s.effort_median, 4)),
        ("unwinding median [deg]", |s, _| {
            number(s.unwinding_median_deg, 1)
        }),
        ("unwinding p95 [deg]", |s, _| number(s.unwinding_p95_deg, 1)),
        ("long way %", |s, _| percent(s.long_way_share)),
        ("failed", |s, _| s.failed.len().to_string()),
    ];
    let mut header = vec!["controller"];
    if with_setting {
        header.push("setting");
    }
    header.extend(cells.iter().map(|(name, _)| *name));
    table.set_header(header);
    for s in summaries {
        let mut row = vec![s.controller.clone()];
        if with_setting {
            row.push(s.describe.clone());
        }
        row.extend(cells.iter().map(|(_, f)| f(s, duration)));
        table.add_row(row);
    }
    let first_number = if with_setting { 2 } else { 1 };
    for i in first_number..first_number + cells.len() {
        if let Some(col) = table.column_mut(i) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    table
}
