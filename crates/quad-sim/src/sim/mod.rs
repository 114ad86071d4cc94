//! Running a validated scenario: the sampled-data engine (one loop for every plant and
//! controller), parallel batches, the recorder, the on-line metrics and the report.

pub mod batch;
pub mod budget;
pub mod engine;
pub mod env;
pub mod external;
pub mod lanes;
pub mod metrics;
pub mod record;
pub mod report;
