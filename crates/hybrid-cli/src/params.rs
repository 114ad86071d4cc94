//! `hybrid params LOG.ulg`: the attitude and rate-loop gains of the vehicle in a PX4 flight
//! log as a `[[controllers]]` entry of a scenario file (keys of the `baseline` cascade, SI
//! units), ready to paste, with comments saying which PX4 version and airframe the log is
//! from, which attitude law that firmware ran and which parameters the log lacks (the
//! scenario's defaults then stand).

use crate::Failure;
use clap::Args;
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
    print!("{}", log.controller_toml());
    Ok(())
}
