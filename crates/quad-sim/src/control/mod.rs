//! The controllers of `hybrid_core` as the simulator runs them: which laws exist, their
//! validated configurations, and the adapter that steps any of them and reports one `Tick`.

pub mod controllers;
pub mod external;
pub mod registry;
pub mod timing;
