//! The one stepping interface every controller offers.

use crate::real::Real;

/// A discrete-time controller stepped at the fixed [`SamplePeriod`](crate::SamplePeriod) it
/// was built with.
///
/// `step` allocates nothing, cannot fail and never panics; bad inputs are handled as
/// [`InputFault`](crate::InputFault) documents. `state`/`reset` snapshot and restore the
/// whole internal state (for logging, for tests that force `h = -1`, for a re-arm).
pub trait Controller<T: Real> {
    /// What the controller reads each tick.
    type Measurement;
    /// What it is asked to achieve.
    type Setpoint;
    /// What it gives: the command plus what a log needs.
    type Output;
    /// Its complete internal state.
    type State: Copy;

    /// One tick.
    fn step(&mut self, measurement: &Self::Measurement, setpoint: &Self::Setpoint) -> Self::Output;
    /// A snapshot of the internal state.
    fn state(&self) -> Self::State;
    /// Replace the internal state.
    fn reset(&mut self, state: Self::State);
}
