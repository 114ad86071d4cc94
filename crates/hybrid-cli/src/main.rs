//! The `hybrid` command: run scenario files, write Foxglove-ready MCAP logs, print metric
//! tables, draw figures, run robustness campaigns. A thin layer: scenarios, runs and
//! campaigns are `quad_sim`'s, logs are `hybrid_mcap`'s, figures are [`plot`]'s and
//! [`campaign_plot`]'s, campaign outputs [`campaign`]'s.
//!
//! Exit codes: 0 success; 1 a run failed (the plant state diverged) or an output could not
//! be written; 2 bad usage or bad input (nothing is written then); 130 interrupted (Ctrl-C;
//! no partial output is left at the output paths).

mod campaign;
mod campaign_plot;
mod loops;
mod margins;
mod params;
mod plot;
mod replay;
mod table;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use quad_sim::experiment::bundled;
use quad_sim::sim::batch::{BatchJob, default_threads, run_batch};
use quad_sim::{ExitStatus, Report, RunOptions, RunResult, Scenario};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Robust hybrid attitude control for multirotors: run scenarios, write MCAP logs for
/// Foxglove, print metrics, draw figures.
#[derive(Debug, Parser)]
#[command(name = "hybrid", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario's controllers, write one MCAP log, print their metrics side by side.
    Run(RunArgs),
    /// Validate scenario and campaign files (or stored logs) without running them.
    Check {
        /// Scenario or campaign files, bundled names, or MCAP logs written by `hybrid run`.
        #[arg(required = true, value_name = "SCENARIO")]
        scenarios: Vec<String>,
    },
    /// List the bundled scenarios and campaigns.
    List,
    /// Run a scenario and draw its figures (PNG and SVG), controllers overlaid.
    Plot(PlotArgs),
    /// Run a robustness campaign: statistics per controller and setting, tables, plots.
    ///
    /// A campaign runs a scenario over seeds, initial attitudes, initial rates, noise and
    /// delta; it prints one row per group and writes the runs (CSV or Parquet), a summary,
    /// the self-contained campaign, failed runs as scenario files and plots.
    Campaign(campaign::CampaignArgs),
    /// Linearize each controller's loop about its setpoint on the scenario's plant: rate-
    /// and attitude-loop crossover, phase, gain and delay margins, closed-loop poles per
    /// axis, and Bode plots (`--plot`).
    Loops(loops::LoopsArgs),
    /// Search each controller's margins: for each `[[margins]]` family of a campaign (a
    /// disturbance or fault level), the harshest level it survives, per seed by bisection;
    /// prints the median and spread per controller and writes tables and plots.
    Margins(margins::MarginsArgs),
    /// Print the attitude and rate-loop gains of the vehicle in a PX4 flight log (ULog) as a
    /// `[[controllers]]` entry of a scenario file, ready to paste.
    Params(params::ParamsArgs),
    /// Replay a PX4 flight log's attitude loop (open loop) through the law its firmware ran
    /// and compare with the rate setpoints PX4 logged; then through the hybrid law. Prints
    /// the agreement table, writes an MCAP overlay for Foxglove, draws it (`--plot`).
    Replay(replay::ReplayArgs),
}

/// Which scenario, seed and controllers.
#[derive(Debug, Args)]
struct Selection {
    /// A scenario file (.toml), a bundled scenario name (see `hybrid list`), or an MCAP log
    /// written by `hybrid run` (its stored scenario and controllers are run again).
    #[arg(value_name = "SCENARIO")]
    scenario: String,
    /// Seed of the noise (default: the scenario's `seed`).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Run only this controller (by label); repeat for several (default: all).
    #[arg(long = "controller", short = 'c', value_name = "NAME")]
    controllers: Vec<String>,
    /// No progress bar (it is shown on stderr only when stderr is a terminal).
    #[arg(long, short = 'q')]
    quiet: bool,
}

#[derive(Debug, Args)]
struct RunArgs {
    #[command(flatten)]
    selection: Selection,
    /// Where to write the MCAP log (default: runs/NAME.mcap, NAME the scenario's name).
    #[arg(long, short = 'o', value_name = "PATH")]
    output: Option<PathBuf>,
    /// Do not write a log.
    #[arg(long, conflicts_with = "output")]
    no_log: bool,
    /// Print the metrics as JSON on stdout instead of a table (the shape is documented in
    /// `quad_sim::sim::report`; a `log` field gives the log path or null).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    log: LogArgs,
}

/// What the log holds and how it is encoded.
#[derive(Debug, Args)]
struct LogArgs {
    /// Highest rate of the true state (topic L/truth), in Hz; the plant rate or more logs
    /// every plant step. The controller's ticks and the sensor samples are logged at their
    /// own rates.
    #[arg(long, value_name = "HZ", default_value_t = hybrid_mcap::DEFAULT_TRUTH_HZ)]
    truth_hz: f64,
    /// Highest rate of the 3D topics (tf, setpoint), in Hz.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    scene_hz: f64,
    /// Removed in issue 27 (every topic now has its own rate): refused with a pointer to
    /// --truth-hz.
    #[arg(long, value_name = "N", hide = true)]
    log_every: Option<String>,
    /// Message encoding: protobuf (descriptor sets in the file) or json (JSON Schema).
    #[arg(long, value_enum, value_name = "FORMAT", default_value = "protobuf")]
    log_format: LogFormatArg,
    /// Chunk compression.
    #[arg(long, value_enum, value_name = "NAME", default_value = "zstd")]
    compression: CompressionArg,
    /// Compression level (0 = the compressor's default: zstd 3, lz4 fast); zstd 1 to 22,
    /// lz4 1 to 12.
    #[arg(long, value_name = "N", default_value_t = 1)]
    compression_level: u32,
    /// Uncompressed size at which a chunk is closed and compressed, in bytes.
    #[arg(long, value_name = "BYTES", default_value_t = hybrid_mcap::DEFAULT_CHUNK_SIZE)]
    chunk_size: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum LogFormatArg {
    Protobuf,
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CompressionArg {
    Zstd,
    Lz4,
    None,
}

impl LogArgs {
    /// The writer's options; a bad combination is a usage error naming the flag.
    fn options(&self) -> Result<hybrid_mcap::LogOptions, Failure> {
        if self.log_every.is_some() {
            return Err(Failure::Input(
                "--log-every: no longer exists: each topic is logged at its own rate; \
                 --truth-hz HZ sets the true state's (default 100 Hz)"
                    .into(),
            ));
        }
        let options = hybrid_mcap::LogOptions {
            truth_hz: self.truth_hz,
            scene_hz: self.scene_hz,
            format: match self.log_format {
                LogFormatArg::Protobuf => hybrid_mcap::LogFormat::Protobuf,
                LogFormatArg::Json => hybrid_mcap::LogFormat::Json,
            },
            compression: match self.compression {
                CompressionArg::Zstd => Some(hybrid_mcap::Compression::Zstd),
                CompressionArg::Lz4 => Some(hybrid_mcap::Compression::Lz4),
                CompressionArg::None => None,
            },
            compression_level: self.compression_level,
            chunk_size: self.chunk_size,
            ..hybrid_mcap::LogOptions::default()
        };
        options.check().map_err(|e| match &e {
            hybrid_mcap::LogError::BadOption { option, .. } => {
                let flag = match option {
                    hybrid_mcap::LogOption::TruthHz => "--truth-hz",
                    hybrid_mcap::LogOption::SceneHz => "--scene-hz",
                    hybrid_mcap::LogOption::Format => "--log-format",
                    hybrid_mcap::LogOption::Compression => "--compression",
                    hybrid_mcap::LogOption::CompressionLevel => "--compression-level",
                    hybrid_mcap::LogOption::ChunkSize => "--chunk-size",
                };
                Failure::Input(format!("{flag}: {e}"))
            }
            _ => Failure::Input(e.to_string()),
        })?;
        Ok(options)
    }
}

#[derive(Debug, Args)]
struct PlotArgs {
    #[command(flatten)]
    selection: Selection,
    /// Directory of the figures (created if missing).
    #[arg(long, short = 'o', value_name = "DIR", default_value = "plots")]
    output: PathBuf,
    /// Image format; repeat for several (default: png and svg).
    #[arg(long, value_enum, value_name = "FORMAT")]
    format: Vec<plot::PlotFormat>,
}

/// Why the command stopped.
#[derive(Debug)]
pub(crate) enum Failure {
    /// Bad usage or input: exit 2.
    Input(String),
    /// A run or an output failed: exit 1.
    Run(String),
    /// Ctrl-C: exit 130.
    Interrupted,
}

impl Failure {
    fn code(&self) -> u8 {
        match self {
            Self::Run(_) => 1,
            Self::Input(_) => 2,
            Self::Interrupted => 130,
        }
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C was pressed.
pub(crate) fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A malformed ULog record makes the parser panic; the reader turns that into an error
    // naming the file, so the panic's own message would only be noise.
    hybrid_ulog::quiet_parser_panics();
    // The first Ctrl-C stops the runs and removes partial files; a second one exits at once.
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Check { scenarios } => check(&scenarios),
        Command::List => {
            list();
            Ok(())
        }
        Command::Plot(args) => plot_cmd(&args),
        Command::Campaign(args) => campaign::command(&args),
        Command::Margins(args) => margins::command(&args),
        Command::Params(args) => params::command(&args),
        Command::Replay(args) => replay::command(&args),
        Command::Loops(args) => loops::command(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            match &f {
                Failure::Input(m) | Failure::Run(m) => eprintln!("error: {m}"),
                Failure::Interrupted => eprintln!("interrupted: nothing written"),
            }
            ExitCode::from(f.code())
        }
    }
}

/// A scenario resolved from the command line.
pub(crate) struct Loaded {
    pub(crate) scenario: Scenario,
    /// How the user named it (a path or `bundled:NAME`).
    pub(crate) source: String,
    /// Controllers a log asks to rerun (empty: all).
    pub(crate) controllers: Vec<String>,
}

pub(crate) fn load(arg: &str) -> Result<Loaded, Failure> {
    let path = Path::new(arg);
    let input = |e: &dyn std::fmt::Display| Failure::Input(e.to_string());
    if path.is_file() && path.extension().is_some_and(|e| e == "mcap") {
        let budget = quad_sim::sim::budget::budget_bytes().map_err(|e| input(&e))?;
        let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        if size > budget {
            return Err(Failure::Input(format!(
                "{arg}: reading a {} log would exceed the memory budget of {} (set {} to raise it)",
                quad_sim::sim::budget::human(size),
                quad_sim::sim::budget::human(budget),
                quad_sim::sim::budget::BUDGET_ENV
            )));
        }
        let bytes = std::fs::read(path).map_err(|e| Failure::Input(format!("{arg}: {e}")))?;
        let stored = hybrid_mcap::read_stored_run(&bytes)
            .map_err(|e| Failure::Input(format!("{arg}: not a hybrid log: {e}")))?;
        let name = format!("{arg} (stored scenario.toml)");
        let scenario =
            Scenario::from_toml_named(&stored.scenario_toml, &name).map_err(|e| input(&e))?;
        return Ok(Loaded {
            scenario,
            source: arg.to_string(),
            controllers: stored.controllers,
        });
    }
    let (scenario, source) = bundled::resolve(arg).map_err(|e| input(&e))?;
    Ok(Loaded {
        scenario,
        source,
        controllers: Vec::new(),
    })
}

/// Load, apply the seed, check the controller names, run (in parallel, with progress),
/// keeping the full records (for figures).
fn simulate(sel: &Selection) -> Result<(Loaded, Vec<RunResult>), Failure> {
    let (mut loaded, indices) = select(sel)?;
    let runs = run_parallel(&loaded.scenario, &indices, sel.quiet, RunOptions::default())?;
    loaded.controllers = runs.iter().map(|r| r.label.clone()).collect();
    Ok((loaded, runs))
}

/// The selected scenario (seed applied) and the indices of its selected controllers.
fn select(sel: &Selection) -> Result<(Loaded, Vec<usize>), Failure> {
    let mut loaded = load(&sel.scenario)?;
    if let Some(seed) = sel.seed {
        loaded.scenario = loaded.scenario.with_seed(seed);
    }
    let wanted: Vec<String> = if sel.controllers.is_empty() {
        loaded.controllers.clone()
    } else {
        sel.controllers.clone()
    };
    let indices = quad_sim::sim::engine::select_controllers(&loaded.scenario, &wanted)
        .map_err(|e| Failure::Input(format!("{}: --controller {e}", loaded.scenario.file.name)))?;
    Ok((loaded, indices))
}

/// Delay before a progress bar appears (short runs stay quiet).
const PROGRESS_DELAY: Duration = Duration::from_millis(300);

/// The progress line of runs and logs.
const PROGRESS_TEMPLATE: &str = "{spinner} {msg} [{bar:30}] {percent:>3}% {elapsed} (eta {eta})";

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    progress_bar_with(total, quiet, PROGRESS_TEMPLATE)
}

/// A hidden progress bar of `total` steps drawn with `template` (see [`keep_going`]); besides
/// indicatif's keys, `{rate}` is the steps per second, rounded.
pub(crate) fn progress_bar_with(total: u64, quiet: bool, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    if let (false, Ok(style)) = (quiet, ProgressStyle::with_template(template)) {
        let style = style.with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0}", state.per_sec());
            },
        );
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Called from a progress callback: shows `bar` on stderr once the work has taken a moment
/// (unless quiet; indicatif stays hidden when stderr is not a terminal), and asks to stop
/// on Ctrl-C.
pub(crate) fn keep_going(bar: &ProgressBar, started: Instant, quiet: bool) -> ControlFlow<()> {
    if !quiet && bar.is_hidden() && started.elapsed() > PROGRESS_DELAY {
        bar.set_draw_target(ProgressDrawTarget::stderr());
    }
    if interrupted() {
        ControlFlow::Break(())
    } else {
        ControlFlow::Continue(())
    }
}

/// The selected controllers in parallel (one per core), with progress and Ctrl-C.
pub(crate) fn run_parallel(
    scenario: &Scenario,
    indices: &[usize],
    quiet: bool,
    options: RunOptions,
) -> Result<Vec<RunResult>, Failure> {
    if options.record {
        quad_sim::sim::budget::check_records(scenario, indices.len())
            .map_err(|e| Failure::Input(format!("{}: {e}", scenario.file.name)))?;
    }
    let total = scenario.timing.steps * indices.len() as u64;
    let bar = progress_bar(total, quiet);
    bar.set_message(format!("simulating {}", scenario.file.name));
    let started = Instant::now();
    let jobs: Vec<BatchJob<'_>> = indices
        .iter()
        .map(|&controller| BatchJob {
            scenario,
            seed: scenario.seed(),
            controller,
        })
        .collect();
    let results = run_batch(&jobs, options, default_threads(), &|steps| {
        bar.inc(steps);
        keep_going(&bar, started, quiet)
    });
    bar.finish_and_clear();
    if interrupted() {
        return Err(Failure::Interrupted);
    }
    results
        .into_iter()
        .map(|r| r.map_err(|e| Failure::Input(format!("{}: {e}", scenario.file.name))))
        .collect()
}

fn run(args: &RunArgs) -> Result<(), Failure> {
    let log_options = args.log.options()?;
    check_log_path(args.output.as_deref(), "-o")?;
    let (loaded, indices) = select(&args.selection)?;
    let output = RunOutput {
        log: log_path(&loaded.scenario, args.output.as_deref(), args.no_log),
        log_options,
        json: args.json,
        quiet: args.selection.quiet,
        way_out: "run with --no-log, a lower --truth-hz, or a shorter duration_s",
    };
    run_and_report(loaded, &indices, &output)
}

/// A log path given with `flag` must not be a directory.
pub(crate) fn check_log_path(path: Option<&Path>, flag: &str) -> Result<(), Failure> {
    match path.filter(|p| p.is_dir()) {
        Some(p) => Err(Failure::Input(format!(
            "{flag} {}: is a directory; give a file path such as {}/run.mcap",
            p.display(),
            p.display()
        ))),
        None => Ok(()),
    }
}

/// The log of `scenario`: `given`, else `runs/NAME.mcap`; `None` without a log.
pub(crate) fn log_path(scenario: &Scenario, given: Option<&Path>, no_log: bool) -> Option<PathBuf> {
    if no_log {
        return None;
    }
    Some(given.map_or_else(
        || Path::new("runs").join(format!("{}.mcap", scenario.file.name)),
        Path::to_path_buf,
    ))
}

/// What to do with finished runs: log, print.
pub(crate) struct RunOutput {
    /// The MCAP log (`None`: no log).
    pub(crate) log: Option<PathBuf>,
    /// How to write the log.
    pub(crate) log_options: hybrid_mcap::LogOptions,
    /// Print JSON instead of the table.
    pub(crate) json: bool,
    /// No progress bar.
    pub(crate) quiet: bool,
    /// What to do when the log would not fit on its disk (the options that make it
    /// smaller, in the command's words).
    pub(crate) way_out: &'static str,
}

/// Run controllers `indices` of `loaded`, logging them as they run when `output` has a
/// log (the runs then keep no record: memory stays bounded), print their metrics (table or
/// JSON); a diverged run fails (exit 1) after that.
pub(crate) fn run_and_report(
    mut loaded: Loaded,
    indices: &[usize],
    output: &RunOutput,
) -> Result<(), Failure> {
    let scenario = &loaded.scenario;
    let (runs, log_line) = match &output.log {
        None => {
            let options = RunOptions { record: false };
            let runs = run_parallel(scenario, indices, output.quiet, options)?;
            (runs, None)
        }
        Some(path) => {
            let total = scenario.timing.steps * indices.len() as u64;
            let bar = progress_bar(total, output.quiet);
            bar.set_message(format!(
                "simulating {} into {}",
                scenario.file.name,
                path.display()
            ));
            let started = Instant::now();
            let written = hybrid_mcap::run_and_write_file(
                path,
                scenario,
                &loaded.source,
                indices,
                &output.log_options,
                &mut |done, _| {
                    bar.set_position(done);
                    keep_going(&bar, started, output.quiet)
                },
            );
            bar.finish_and_clear();
            let (runs, stats) = match written {
                Ok(w) => w,
                Err(hybrid_mcap::LogError::Cancelled) => return Err(Failure::Interrupted),
                // a controller that cannot start is the scenario's fault, as without a log
                Err(hybrid_mcap::LogError::Sim(e)) => {
                    return Err(Failure::Input(format!("{}: {e}", scenario.file.name)));
                }
                // too large for its disk: refused before the run, a usage error
                Err(e @ hybrid_mcap::LogError::NoRoom { .. }) => {
                    return Err(Failure::Input(format!("{e}; {}", output.way_out)));
                }
                Err(
                    e @ (hybrid_mcap::LogError::Io { .. } | hybrid_mcap::LogError::NoSpace { .. }),
                ) => {
                    return Err(Failure::Run(e.to_string()));
                }
                Err(e) => return Err(Failure::Run(format!("writing {}: {e}", path.display()))),
            };
            let line = format!(
                "log: {} ({} messages on {} topics, {:.1} MiB); open it in Foxglove",
                path.display(),
                stats.messages,
                stats.channels,
                stats.bytes as f64 / (1024.0 * 1024.0)
            );
            (runs, Some(line))
        }
    };
    loaded.controllers = runs.iter().map(|r| r.label.clone()).collect();
    report_runs(
        &loaded,
        &runs,
        output.log.as_deref(),
        log_line.as_deref(),
        output.json,
    )
}

/// Print the metrics of `runs` (table or JSON, `log` the log written if any, `log_line` what
/// to say of it); a diverged run fails (exit 1) after that.
fn report_runs(
    loaded: &Loaded,
    runs: &[RunResult],
    log: Option<&Path>,
    log_line: Option<&str>,
    json: bool,
) -> Result<(), Failure> {
    let mut report = Report::new(&loaded.scenario, &loaded.source, runs);
    report.log = log.map(|p| p.display().to_string());
    if json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Failure::Run(format!("encoding the report: {e}")))?;
        println!("{text}");
        if let Some(line) = log_line {
            eprintln!("{line}");
        }
    } else {
        println!("{}", table::heading(&loaded.scenario, &loaded.source));
        println!("{}", table::metrics(runs));
        if let Some(line) = log_line {
            println!("{line}");
        }
    }
    failed_runs(runs)
}

/// A diverged run is a failed run (exit 1), after its table and log are out.
fn failed_runs(runs: &[RunResult]) -> Result<(), Failure> {
    let failed: Vec<String> = runs
        .iter()
        .filter_map(|r| match r.status {
            ExitStatus::NonFinite { t } => Some(format!(
                "{}: the plant state diverged at t = {t} s",
                r.label
            )),
            _ => None,
        })
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::Run(failed.join("; ")))
    }
}

/// Whether `arg` names a campaign rather than a scenario: a bundled campaign's name (and no
/// bundled scenario's), or a TOML file with a top-level `scenario` key (a campaign's
/// scenario reference; no scenario file has one).
fn names_a_campaign(arg: &str) -> bool {
    let path = Path::new(arg);
    if !path.is_file() {
        return bundled::scenario(arg).is_none() && bundled::campaign(arg).is_some();
    }
    // A file too large to be either is left to the scenario loader's error.
    if std::fs::metadata(path).map_or(true, |m| m.len() > 64 << 20) {
        return false;
    }
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| text.parse::<toml::Table>().ok())
        .is_some_and(|table| table.contains_key("scenario"))
}

/// One `hybrid check` argument: its `ok` line, or the error.
fn check_one(arg: &str) -> Result<String, Failure> {
    if names_a_campaign(arg) {
        let (c, _) = campaign::load(arg, None)?;
        let margins = match c.margins.len() {
            0 => String::new(),
            n => format!(", {n} margin famil{}", if n == 1 { "y" } else { "ies" }),
        };
        return Ok(format!(
            "{arg}: ok: campaign `{}` (scenario {}): {} runs = {} groups x {} seeds{margins}",
            c.name(),
            c.scenario_source,
            c.len(),
            c.groups.len(),
            c.seeds(),
        ));
    }
    let l = load(arg)?;
    let s = &l.scenario;
    Ok(format!(
        "{arg}: ok: `{}`, {} s at {} Hz, controllers: {}",
        s.file.name,
        s.file.duration_s,
        s.timing.plant_hz,
        quad_sim::sim::engine::labels(s).join(", ")
    ))
}

/// `hybrid check`: every argument validated (scenarios, campaigns, stored logs), an `ok`
/// line each on stdout; an invalid one's error on stderr, exit 2. One argument: its error
/// is the one line; several: each error, then how many were not valid.
fn check(args: &[String]) -> Result<(), Failure> {
    if let [only] = args {
        println!("{}", check_one(only)?);
        return Ok(());
    }
    let mut invalid = 0;
    for arg in args {
        match check_one(arg) {
            Ok(line) => println!("{line}"),
            Err(Failure::Input(m)) => {
                eprintln!("error: {m}");
                invalid += 1;
            }
            Err(other) => return Err(other),
        }
    }
    match invalid {
        0 => Ok(()),
        n => Err(Failure::Input(format!(
            "{n} of {} files are not valid",
            args.len()
        ))),
    }
}

/// The bundled scenarios, one line each; a blank line; the bundled campaigns.
fn list() {
    let width = bundled::SCENARIOS
        .iter()
        .chain(bundled::CAMPAIGNS)
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(0);
    for (name, text) in bundled::SCENARIOS {
        let description = Scenario::from_toml(text)
            .map(|s| s.file.description)
            .unwrap_or_else(|e| format!("(invalid: {e})"));
        println!("{name:<width$}  {description}");
    }
    println!();
    println!("campaigns (hybrid campaign NAME):");
    for (name, _) in bundled::CAMPAIGNS {
        let description = quad_sim::Campaign::resolve(name)
            .map(|(c, _)| format!("{} ({} runs)", c.file.description, c.len()))
            .unwrap_or_else(|e| format!("(invalid: {e})"));
        println!("{name:<width$}  {description}");
    }
}

fn plot_cmd(args: &PlotArgs) -> Result<(), Failure> {
    if args.output.is_file() {
        return Err(Failure::Input(format!(
            "-o {}: is a file; give a directory",
            args.output.display()
        )));
    }
    let (loaded, runs) = simulate(&args.selection)?;
    let formats = if args.format.is_empty() {
        vec![plot::PlotFormat::Png, plot::PlotFormat::Svg]
    } else {
        args.format.clone()
    };
    let name = &loaded.scenario.file.name;
    let title = format!("{name} (seed {})", loaded.scenario.seed());
    let written = plot::draw_all(&runs, &title, &args.output, name, &formats)
        .map_err(|e| Failure::Run(format!("plotting into {}: {e:#}", args.output.display())))?;
    for path in written {
        println!("{}", path.display());
    }
    failed_runs(&runs)
}
