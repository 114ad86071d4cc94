//! What is done with scenarios: robustness campaigns (sweeps, draws, statistics), the loop
//! analysis (margins, poles, Bode data) and the bundled scenario and campaign files.

pub mod bundled;
pub mod campaign;
pub mod loops;
