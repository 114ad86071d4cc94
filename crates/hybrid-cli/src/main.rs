//! The `hybrid` command. Its subcommands (run, check, list, plot) arrive with the CLI issue;
//! today it answers `--help` and `--version` only.

use clap::Parser;

/// Robust hybrid attitude control for multirotors: scenarios, logs, metrics and plots.
#[derive(Debug, Parser)]
#[command(name = "hybrid", version, about)]
struct Cli {}

fn main() {
    let Cli {} = Cli::parse();
    eprintln!("hybrid: no subcommands yet; see `hybrid --help`");
    std::process::exit(2);
}
