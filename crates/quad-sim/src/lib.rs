//! # quad-sim
//!
//! The simulator of hybrid-attitude: plants, sensors and noise, the sampled-data engine, the
//! recorder, the metrics and the scenario model. Conventions are those of [`hybrid_core`]:
//! NED/FRD, `q = [w, x, y, z]` body -> NED, SI units; degrees only in scenario files.
//!
//! ```
//! use quad_sim::{Scenario, sim::engine};
//!
//! let scenario = Scenario::from_toml(r#"
//!     name = "yaw90"
//!     duration_s = 2.0
//!     [plant]
//!     kind = "antx_attitude"
//!     [reference]
//!     kind = "hold"
//!     attitude_euler_deg = [0, 0, 90]
//!     [[controllers]]
//!     kind = "baseline"
//!     [[controllers]]
//!     kind = "hybrid"
//!     delta = 0.11
//! "#)?;
//! for run in engine::run_all(&scenario)? {
//!     // within 5 deg for good after 1.5 s, no sign switch on the way
//!     assert!(run.metrics.settle_time_5deg_s.unwrap() < 1.5, "{}", run.label);
//!     assert_eq!(run.metrics.jumps, 0);
//!     println!("{}: {:?}", run.label, run.metrics);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use hybrid_core;

// The layers, bottom up; each uses only the ones above it in this list.
pub mod control;
pub mod experiment;
pub mod fields;
pub mod model;
pub mod scenario;
pub mod setpoint;
pub mod sim;

pub use experiment::campaign::Campaign;
pub use model::plant::{Command, Plant, PlantState};
pub use scenario::{Scenario, ScenarioError, ScenarioFile};
pub use sim::engine::{
    ExitStatus, Progress, RunOptions, RunResult, SimError, run, run_all, run_observed,
    run_selected, run_with,
};
pub use sim::metrics::Metrics;
pub use sim::record::Record;
pub use sim::report::Report;
