//! `hybrid campaign`: run a robustness campaign (`quad_sim::experiment::campaign`), print one summary
//! row per group, and write into the output directory (default `campaigns/NAME/`):
//!
//! | file | what |
//! |---|---|
//! | `runs.csv` or `runs.parquet` | one row per run: `quad_sim::experiment::campaign::columns`, in order (CSV: undefined values empty; Parquet: null) |
//! | `summary.csv` | one row per group: every `GroupSummary` field, the setting flattened, `failed` as `failed_runs` (a count) and `failed_seeds` (the first 20) |
//! | `campaign.toml` | the campaign, self-contained (scenario inline): rerunning it gives the same numbers |
//! | `failed/run-ID.toml` | up to 10 failed runs per group as plain scenarios (`hybrid run` replays one) |
//! | `plots/` | [`crate::campaign_plot`]'s figures |
//!
//! Every file is written atomically (a temporary file beside it, renamed into place), and
//! only after every run has finished: bad input or Ctrl-C leave nothing. `--replay RUN`
//! runs one run with its full record instead, prints it like `hybrid run` and logs it.

use crate::plot::PlotFormat;
use crate::{
    Failure, Loaded, RunOutput, check_log_path, interrupted, keep_going, progress_bar_with,
    run_and_report, table,
};
use clap::Args;
use parquet::basic::Compression;
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use quad_sim::experiment::campaign::CampaignError;
use quad_sim::experiment::campaign::{
    Column, ColumnValues, GroupSummary, RunRow, columns, summary_columns,
};
use quad_sim::{Campaign, ScenarioError};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Failed runs written as scenario files, per group.
pub const FAILED_FILES_PER_GROUP: usize = 10;
/// Failed runs named on the terminal, per group.
const FAILED_SHOWN_PER_GROUP: usize = 3;
/// Rows per Parquet row group.
const PARQUET_ROW_GROUP: usize = 65_536;

/// Format of the per-run table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DataFormat {
    /// `runs.csv`.
    Csv,
    /// `runs.parquet` (zstd).
    Parquet,
}

#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// A campaign file (.toml) or a bundled campaign name (see `hybrid list`).
    #[arg(value_name = "CAMPAIGN")]
    campaign: String,
    /// Output directory (default: campaigns/NAME, NAME the campaign's name).
    #[arg(long, short = 'o', value_name = "DIR", conflicts_with = "replay")]
    output: Option<PathBuf>,
    /// Format of the per-run table.
    #[arg(long, value_enum, value_name = "FORMAT", default_value = "csv")]
    format: DataFormat,
    /// Seeds per group instead of the campaign's (run ids follow: give the same to --replay).
    #[arg(long, value_name = "N")]
    seeds: Option<u64>,
    /// Worker threads (default: one per core); the numbers do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=4096))]
    threads: Option<u64>,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
    /// Image format of the plots.
    #[arg(long, value_enum, value_name = "FORMAT", default_value = "png")]
    plot_format: PlotFormat,
    /// No progress bar (it is shown on stderr only when stderr is a terminal).
    #[arg(long, short = 'q')]
    quiet: bool,
    /// Run only this run, with its full record: print its metrics like `hybrid run` and
    /// write its MCAP log.
    #[arg(long, value_name = "RUN")]
    replay: Option<u64>,
    /// With --replay: where to write the log (default: runs/NAME-runRUN.mcap).
    #[arg(long, value_name = "FILE", requires = "replay")]
    log: Option<PathBuf>,
    /// With --replay: do not write a log.
    #[arg(long, requires = "replay", conflicts_with = "log")]
    no_log: bool,
    /// With --replay: print the metrics as JSON, like `hybrid run --json`.
    #[arg(long, requires = "replay")]
    json: bool,
}

fn input(e: &dyn std::fmt::Display) -> Failure {
    Failure::Input(e.to_string())
}

/// The campaign named on the command line, with `--seeds` applied; and how it was named
/// (a path or `bundled:NAME`).
pub fn load(arg: &str, seeds: Option<u64>) -> Result<(Campaign, String), Failure> {
    let (campaign, source) = Campaign::resolve(arg).map_err(|e| input(&e))?;
    let Some(seeds) = seeds else {
        return Ok((campaign, source));
    };
    let campaign = campaign.with_seeds(seeds).map_err(|e| match e {
        ScenarioError::Invalid {
            file,
            field,
            reason,
        } if field == "seeds" => {
            Failure::Input(format!("{file}: seeds (--seeds {seeds}): {reason}"))
        }
        other => input(&other),
    })?;
    Ok((campaign, source))
}

/// `hybrid campaign`.
pub fn command(args: &CampaignArgs) -> Result<(), Failure> {
    let (campaign, source) = load(&args.campaign, args.seeds)?;
    if let Some(id) = args.replay {
        return replay(args, &campaign, &source, id);
    }
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| Path::new("campaigns").join(campaign.name()));
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::Input(format!(
            "-o {}: is a file; give a directory",
            dir.display()
        )));
    }
    let threads = args
        .threads
        .map_or_else(quad_sim::sim::batch::default_threads, |n| n as usize);
    println!("{}", heading(&campaign, &source, threads));

    let started = Instant::now();
    let rows = run_all(&campaign, threads, args.quiet)?;
    let wall = started.elapsed().as_secs_f64();
    let summaries = campaign.summarize(&rows);
    let outputs = Outputs::new(&campaign, &rows, &summaries, args)?;
    if interrupted() {
        return Err(Failure::Interrupted);
    }
    let duration = campaign.base.file.duration_s;
    println!("{}", table::campaign(&summaries, duration));
    println!(
        "{} runs in {wall:.2} s: {:.0} runs/s on {threads} threads",
        rows.len(),
        rows.len() as f64 / wall.max(1e-9)
    );
    for line in failure_lines(&campaign, &summaries, &replay_command(args), &dir) {
        println!("{line}");
    }
    let written = outputs.write(&dir)?;
    println!("wrote {}: {}", dir.display(), written.join(", "));
    Ok(())
}

/// The line above the table.
fn heading(campaign: &Campaign, source: &str, threads: usize) -> String {
    let first = campaign.file.first_seed;
    format!(
        "{} ({source}; scenario {}): {} runs = {} groups x {} seeds ({first}..{}), {threads} threads; success: {}",
        campaign.name(),
        campaign.scenario_source,
        campaign.len(),
        campaign.groups.len(),
        campaign.seeds(),
        first + campaign.seeds() - 1,
        campaign.success.describe()
    )
}

/// How to replay a run of this campaign, less the run id.
fn replay_command(args: &CampaignArgs) -> String {
    let seeds = args
        .seeds
        .map(|n| format!(" --seeds {n}"))
        .unwrap_or_default();
    format!("hybrid campaign {}{seeds} --replay", args.campaign)
}

/// Every run, with progress and Ctrl-C.
fn run_all(campaign: &Campaign, threads: usize, quiet: bool) -> Result<Vec<RunRow>, Failure> {
    let bar = progress_bar_with(
        campaign.len(),
        quiet,
        "{spinner} {msg} [{bar:30}] {pos}/{len} runs, {rate} runs/s, {elapsed} (eta {eta})",
    );
    bar.set_message(campaign.name().to_string());
    let started = Instant::now();
    let rows = campaign.run(0..campaign.len(), threads, &|_| {
        bar.inc(1);
        keep_going(&bar, started, quiet)
    });
    bar.finish_and_clear();
    if interrupted() {
        return Err(Failure::Interrupted);
    }
    rows.map_err(|e| failure(campaign, e))
}

/// A campaign's error (or Ctrl-C) as the command's failure: a run's scenario or start is an
/// input error, a cancelled campaign an interruption.
pub fn failure(campaign: &Campaign, e: CampaignError) -> Failure {
    match e {
        CampaignError::Cancelled => Failure::Interrupted,
        e @ (CampaignError::Scenario { .. }
        | CampaignError::Sim { .. }
        | CampaignError::TooLarge(_)) => Failure::Input(format!("{}: {e}", campaign.name())),
        e => Failure::Run(format!("{}: {e}", campaign.name())),
    }
}

/// Per group with failures: how many, the first few (run, seed), how to replay one.
fn failure_lines(
    campaign: &Campaign,
    summaries: &[GroupSummary],
    replay: &str,
    dir: &Path,
) -> Vec<String> {
    let mut lines = Vec::new();
    let mut first = None;
    for s in summaries.iter().filter(|s| !s.failed.is_empty()) {
        let shown: Vec<String> = s
            .failed
            .iter()
            .take(FAILED_SHOWN_PER_GROUP)
            .map(|(run, seed)| format!("run {run} (seed {seed})"))
            .collect();
        let more = s.failed.len().saturating_sub(FAILED_SHOWN_PER_GROUP);
        lines.push(format!(
            "failed: {}: {} of {}: {}{}",
            group_name(s),
            s.failed.len(),
            s.runs,
            shown.join(", "),
            if more > 0 {
                format!(", +{more} more")
            } else {
                String::new()
            }
        ));
        first = first.or(s.failed.first().map(|(run, _)| *run));
    }
    if let Some(run) = first {
        let file = dir.join("failed").join(format!("run-{run}.toml"));
        lines.push(format!(
            "replay one: {replay} {run}   (or: hybrid run {})",
            file.display()
        ));
    } else {
        lines.push(format!(
            "every run met the criterion ({})",
            campaign.success.describe()
        ));
    }
    lines
}

/// `controller` or `controller, setting`.
pub fn group_name(s: &GroupSummary) -> String {
    if s.describe.is_empty() {
        s.controller.clone()
    } else {
        format!("{}, {}", s.controller, s.describe)
    }
}

/// `--replay RUN`: the run alone, full record, printed and logged like `hybrid run`.
fn replay(args: &CampaignArgs, campaign: &Campaign, source: &str, id: u64) -> Result<(), Failure> {
    if id >= campaign.len() {
        return Err(Failure::Input(format!(
            "{}: --replay {id}: no such run (runs 0..{} with {} seeds per group)",
            args.campaign,
            campaign.len() - 1,
            campaign.seeds()
        )));
    }
    let scenario = campaign.scenario(id).map_err(|e| input(&e))?;
    check_log_path(args.log.as_deref(), "--log")?;
    let output = RunOutput {
        log: crate::log_path(&scenario, args.log.as_deref(), args.no_log),
        log_options: hybrid_mcap::LogOptions::default(),
        json: args.json,
        quiet: args.quiet,
        way_out: "run with --no-log, or --log on another disk",
    };
    let loaded = Loaded {
        scenario,
        source: format!("{source} run {id}"),
        controllers: Vec::new(),
    };
    run_and_report(loaded, &[0], &output)
}

// ---------------------------------------------------------------------------------------
// Outputs

/// Everything the command writes, encoded before the first file is written.
struct Outputs {
    /// `(path relative to the output directory, bytes)`.
    files: Vec<(PathBuf, Vec<u8>)>,
    /// Failed runs written as scenarios.
    failed_files: usize,
    rows: usize,
    plots: Option<(crate::campaign_plot::Figures, PlotFormat)>,
}

impl Outputs {
    fn new(
        campaign: &Campaign,
        rows: &[RunRow],
        summaries: &[GroupSummary],
        args: &CampaignArgs,
    ) -> Result<Self, Failure> {
        let encode =
            |what: &str, e: &dyn std::fmt::Display| Failure::Run(format!("encoding {what}: {e}"));
        let cols = columns(rows);
        let mut files = Vec::new();
        match args.format {
            DataFormat::Csv => files.push((
                PathBuf::from("runs.csv"),
                runs_csv(&cols).map_err(|e| encode("runs.csv", &e))?,
            )),
            DataFormat::Parquet => files.push((
                PathBuf::from("runs.parquet"),
                runs_parquet(&cols, &campaign.to_toml()).map_err(|e| encode("runs.parquet", &e))?,
            )),
        }
        files.push((
            PathBuf::from("summary.csv"),
            summary_csv(summaries).map_err(|e| encode("summary.csv", &e))?,
        ));
        files.push((
            PathBuf::from("campaign.toml"),
            campaign.to_toml().into_bytes(),
        ));
        let mut failed_files = 0;
        for s in summaries {
            for &(run, _) in s.failed.iter().take(FAILED_FILES_PER_GROUP) {
                let scenario = campaign
                    .scenario(run)
                    .map_err(|e| Failure::Run(format!("run {run}: {e}")))?;
                files.push((
                    Path::new("failed").join(format!("run-{run}.toml")),
                    scenario.to_toml().into_bytes(),
                ));
                failed_files += 1;
            }
        }
        let plots = (!args.no_plots).then(|| {
            (
                crate::campaign_plot::Figures::new(campaign, rows, summaries),
                args.plot_format,
            )
        });
        Ok(Self {
            files,
            failed_files,
            rows: rows.len(),
            plots,
        })
    }

    /// Write into `dir`; returns what was written, for the terminal.
    fn write(&self, dir: &Path) -> Result<Vec<String>, Failure> {
        let fail = |e: anyhow::Error| Failure::Run(format!("{e:#}"));
        let mut written = Vec::new();
        for (name, bytes) in &self.files {
            write_atomic(&dir.join(name), bytes).map_err(fail)?;
        }
        for (name, _) in self.files.iter().filter(|(n, _)| !n.starts_with("failed")) {
            let what = name.display().to_string();
            written.push(if what.starts_with("runs.") {
                format!("{what} ({} rows)", self.rows)
            } else {
                what
            });
        }
        // results of an earlier campaign run into the same directory would mislead
        for name in ["runs.csv", "runs.parquet"] {
            let path = Path::new(name);
            if !self.files.iter().any(|(n, _)| n == path) && dir.join(path).is_file() {
                let _ = std::fs::remove_file(dir.join(path));
            }
        }
        if self.plots.is_none() {
            crate::campaign_plot::remove_stale(&dir.join("plots"), &[]);
        }
        let failed_dir = dir.join("failed");
        let keep: Vec<&PathBuf> = self.files.iter().map(|(n, _)| n).collect();
        if let Ok(entries) = std::fs::read_dir(&failed_dir) {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let stale = name.starts_with("run-")
                    && name.ends_with(".toml")
                    && !keep.contains(&&Path::new("failed").join(&name));
                if stale {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
        if self.failed_files > 0 {
            written.push(format!("failed/ ({} scenarios)", self.failed_files));
        }
        if let Some((figures, format)) = &self.plots {
            let plots = dir.join("plots");
            let paths = figures
                .draw(&plots, *format)
                .map_err(|e| Failure::Run(format!("plotting into {}: {e:#}", plots.display())))?;
            let names: Vec<String> = paths
                .iter()
                .filter_map(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned())
                .collect();
            written.push(format!("plots/ ({})", names.join(", ")));
        }
        Ok(written)
    }
}

/// Write `bytes` to `path` atomically: a temporary file in the same directory (created
/// when missing), renamed over `path` once complete.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    use anyhow::Context;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the directory {}", dir.display()))?;
    let mut temp = hybrid_mcap::part_file_beside(path)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    temp.write_all(bytes)
        .and_then(|()| temp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", temp.path().display()))?;
    temp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// A float as CSV text: shortest round-trip form, NaN empty (`inf` stays `inf`).
fn float_cell(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        x.to_string()
    }
}

/// The per-run table as CSV: a header of the column names, one line per row.
pub fn runs_csv(cols: &[Column]) -> Result<Vec<u8>, csv::Error> {
    let mut out = csv::Writer::from_writer(Vec::new());
    out.write_record(cols.iter().map(|c| c.name.as_str()))?;
    let n = cols.first().map_or(0, column_len);
    let mut record = Vec::with_capacity(cols.len());
    for i in 0..n {
        record.clear();
        for c in cols {
            record.push(match &c.values {
                ColumnValues::U64(v) => v[i].to_string(),
                ColumnValues::F64(v) => float_cell(v[i]),
                ColumnValues::Bool(v) => v[i].to_string(),
                ColumnValues::Str(v) => v[i].clone(),
            });
        }
        out.write_record(&record)?;
    }
    out.into_inner().map_err(|e| e.into_error().into())
}

fn column_len(c: &Column) -> usize {
    match &c.values {
        ColumnValues::U64(v) => v.len(),
        ColumnValues::F64(v) => v.len(),
        ColumnValues::Bool(v) => v.len(),
        ColumnValues::Str(v) => v.len(),
    }
}

/// The Parquet schema of the per-run table: integers `INT64` (unsigned), floats optional
/// `DOUBLE` (null: undefined), booleans, UTF-8 strings.
fn parquet_schema(cols: &[Column]) -> String {
    let fields: Vec<String> = cols
        .iter()
        .map(|c| {
            let name = &c.name;
            match c.values {
                ColumnValues::U64(_) => format!("  REQUIRED INT64 {name} (INTEGER(64,false));"),
                ColumnValues::F64(_) => format!("  OPTIONAL DOUBLE {name};"),
                ColumnValues::Bool(_) => format!("  REQUIRED BOOLEAN {name};"),
                ColumnValues::Str(_) => format!("  REQUIRED BYTE_ARRAY {name} (STRING);"),
            }
        })
        .collect();
    format!("message campaign_runs {{\n{}\n}}", fields.join("\n"))
}

/// The per-run table as Parquet (zstd), with the campaign's TOML in the file's key-value
/// metadata (`hybrid_attitude.campaign`).
pub fn runs_parquet(cols: &[Column], campaign_toml: &str) -> parquet::errors::Result<Vec<u8>> {
    let schema = Arc::new(parquet::schema::parser::parse_message_type(
        &parquet_schema(cols),
    )?);
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(Default::default()))
        .set_created_by(format!("hybrid-cli {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(vec![KeyValue::new(
            "hybrid_attitude.campaign".to_string(),
            campaign_toml.to_string(),
        )]))
        .build();
    let mut writer = SerializedFileWriter::new(Vec::new(), schema, Arc::new(props))?;
    let n = cols.first().map_or(0, column_len);
    let mut start = 0;
    while start < n || (n == 0 && start == 0) {
        let end = (start + PARQUET_ROW_GROUP).min(n);
        let mut group = writer.next_row_group()?;
        for c in cols {
            let mut col = group.next_column()?.ok_or_else(|| {
                parquet::errors::ParquetError::General(format!("no column for {}", c.name))
            })?;
            match &c.values {
                ColumnValues::U64(v) => {
                    let ints: Vec<i64> = v[start..end]
                        .iter()
                        .map(|&x| i64::from_ne_bytes(x.to_ne_bytes()))
                        .collect();
                    col.typed::<Int64Type>().write_batch(&ints, None, None)?;
                }
                ColumnValues::F64(v) => {
                    let slice = &v[start..end];
                    let values: Vec<f64> = slice.iter().copied().filter(|x| !x.is_nan()).collect();
                    let defined: Vec<i16> = slice.iter().map(|x| i16::from(!x.is_nan())).collect();
                    col.typed::<DoubleType>()
                        .write_batch(&values, Some(&defined), None)?;
                }
                ColumnValues::Bool(v) => {
                    col.typed::<BoolType>()
                        .write_batch(&v[start..end], None, None)?;
                }
                ColumnValues::Str(v) => {
                    let bytes: Vec<ByteArray> = v[start..end]
                        .iter()
                        .map(|s| ByteArray::from(s.as_str()))
                        .collect();
                    col.typed::<ByteArrayType>()
                        .write_batch(&bytes, None, None)?;
                }
            }
            col.close()?;
        }
        group.close()?;
        if end == n {
            break;
        }
        start = end;
    }
    writer.into_inner()
}

/// One row per group: [`quad_sim::experiment::campaign::summary_columns`].
pub fn summary_csv(summaries: &[GroupSummary]) -> Result<Vec<u8>, csv::Error> {
    runs_csv(&summary_columns(summaries))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// `summary.csv` has every field `GroupSummary` serializes (the setting flattened,
    /// `failed` split in two), in declaration order.
    #[test]
    fn summary_columns_cover_every_group_summary_field() {
        let (campaign, _) = load("yaw180_seeds", Some(2)).unwrap();
        let rows = campaign
            .run(0..campaign.len(), 1, &|_| {
                std::ops::ControlFlow::Continue(())
            })
            .unwrap();
        let summaries = campaign.summarize(&rows);
        let value = serde_json::to_value(&summaries[0]).unwrap();
        let mut expected: Vec<String> = Vec::new();
        for (k, v) in value.as_object().unwrap() {
            match k.as_str() {
                "setting" => expected.extend(v.as_object().unwrap().keys().cloned()),
                "failed" => expected.extend(["failed_runs".into(), "failed_seeds".into()]),
                _ => expected.push(k.clone()),
            }
        }
        let mut got: Vec<String> = summary_columns(&summaries)
            .into_iter()
            .map(|c| c.name)
            .collect();
        expected.sort();
        got.sort();
        assert_eq!(got, expected);
        let text = String::from_utf8(summary_csv(&summaries).unwrap()).unwrap();
        assert_eq!(text.lines().count(), 1 + summaries.len());
    }

    #[test]
    fn csv_cells_round_trip_and_leave_nan_empty() {
        assert_eq!(float_cell(f64::NAN), "");
        assert_eq!(float_cell(0.1), "0.1");
        assert_eq!(float_cell(f64::INFINITY), "inf");
        let x = 1.0 / 3.0;
        assert_eq!(float_cell(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
    }
}
