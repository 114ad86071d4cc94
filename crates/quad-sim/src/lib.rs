//! # quad-sim
//!
//! The simulator of hybrid-attitude: plants, sensors and noise, the sampled-data engine, the
//! recorder, the metrics and the scenario model. Conventions are those of [`hybrid_core`]:
//! NED/FRD, `q = [w, x, y, z]` body -> NED, SI units; degrees only in scenario files.
//!
//! ```
//! use quad_sim::{Scenario, engine};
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

pub mod batch;
pub mod bundled;
pub mod campaign;
pub mod controllers;
pub mod engine;
pub mod loops;
pub mod metrics;
pub mod plant;
pub mod quadrotor;
pub mod record;
pub mod reference;
pub mod report;
pub mod rigid_body;
pub mod scenario;
pub mod sensors;
pub mod trajectory;

pub use campaign::Campaign;
pub use engine::{
    ExitStatus, Progress, RunOptions, RunResult, SimError, run, run_all, run_observed,
    run_selected, run_with,
};
pub use metrics::Metrics;
pub use plant::{Command, Plant, PlantState};
pub use record::Record;
pub use report::Report;
pub use scenario::{Scenario, ScenarioError, ScenarioFile};
