//! Controllers from outside the engine: a Rust trait object (or, through `hybrid-py`, a
//! Python object) that commands many vehicles at once.
//!
//! A scenario names an external controller with a `[[controllers]]` entry `kind =
//! "external"` and its `level` (what it commands, [`crate::control::external`]); the
//! controller itself is bound when the scenario is run ([`crate::sim::lanes`]). Each
//! rate-loop tick it gets the observations of every vehicle of the batch as one row-major
//! array (`n x Observation::WIDTH`, [`Observation::FIELDS`]) and gives back one
//! (`n x level.width()`) array of commands: one call per tick for the whole batch, never
//! one per vehicle.

use crate::control::registry::ExternalLevel;
use crate::sim::engine::Observation;

/// What an external controller is told at the start of a batch.
#[derive(Debug, Clone, Copy)]
pub struct LaneInfo<'a> {
    /// The controller's label in the scenario.
    pub label: &'a str,
    /// What it commands.
    pub level: ExternalLevel,
    /// The seed of each vehicle (lane) of the batch; `seeds.len()` is the batch size.
    pub seeds: &'a [u64],
    /// The rate-loop period of each lane \[s\].
    pub rate_dt: &'a [f64],
}

impl LaneInfo<'_> {
    /// The number of vehicles.
    pub fn len(&self) -> usize {
        self.seeds.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty()
    }
}

/// The observations of a batch at one tick.
#[derive(Debug, Clone, Copy)]
pub struct Observations<'a> {
    /// `n x Observation::WIDTH` values, row-major: lane `i`'s row is
    /// `values[i * WIDTH..(i + 1) * WIDTH]`.
    pub values: &'a [f64],
    /// Whether lane `i` is at a tick and waits for a command (a lane whose run has ended
    /// keeps its last row; its command is ignored).
    pub active: &'a [bool],
    /// The tick count of this call (0 at the first).
    pub tick: u64,
}

impl Observations<'_> {
    /// Lane `i`'s row.
    pub fn lane(&self, i: usize) -> &[f64] {
        &self.values[i * Observation::WIDTH..(i + 1) * Observation::WIDTH]
    }

    /// The number of lanes.
    pub fn len(&self) -> usize {
        self.active.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.active.is_empty()
    }
}

/// A controller outside the engine: every vehicle of a batch in one call per tick.
pub trait ExternalController: Send {
    /// A batch starts (every lane at t = 0).
    fn reset(&mut self, lanes: &LaneInfo<'_>) -> Result<(), ExternalError>;

    /// The commands for this tick: `n x level.width()` values, row-major (the rows of
    /// inactive lanes are read but ignored). The slice may borrow from the controller.
    fn step(&mut self, observations: &Observations<'_>) -> Result<&[f64], ExternalError>;
}

/// Why an external controller's run could not go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExternalError {
    /// The controller's own code failed (Python: the exception is kept by the binding and
    /// re-raised; this is its one-line summary).
    #[error("controller `{label}`: {message}")]
    Failed {
        /// The controller's label.
        label: String,
        /// What failed.
        message: String,
    },
    /// A command of the wrong size, non-finite or out of range.
    #[error("controller `{label}`, vehicle {lane}, tick {tick} (t = {t_s} s): {field} {reason}")]
    Command {
        /// The controller's label.
        label: String,
        /// The lane (vehicle) index in the batch.
        lane: usize,
        /// The tick count of the call.
        tick: u64,
        /// The tick's time \[s\].
        t_s: f64,
        /// The value's name.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The commands array has the wrong number of values.
    #[error(
        "controller `{label}`, tick {tick}: the commands have {got} values, expected {expected} \
         ({lanes} vehicles x {width} for level `{level}`)"
    )]
    Shape {
        /// The controller's label.
        label: String,
        /// The tick count.
        tick: u64,
        /// Values given.
        got: usize,
        /// Values expected.
        expected: usize,
        /// Lanes.
        lanes: usize,
        /// Values per lane.
        width: usize,
        /// The level.
        level: ExternalLevel,
    },
    /// The batch cannot be run as one: lanes of different controllers or levels.
    #[error("{0}")]
    Batch(String),
}

/// An external controller written as a closure over one vehicle: called once per lane per
/// tick with the lane's observation row, it writes that lane's command. For Rust users who
/// do not need the batch (the engine still runs the lanes in lockstep).
pub struct PerVehicle<F> {
    width: usize,
    commands: Vec<f64>,
    law: F,
}

impl<F> PerVehicle<F>
where
    F: FnMut(usize, &Observation, &mut [f64]) + Send,
{
    /// `law(lane, observation, command)` fills `command` (`level.width()` values).
    pub fn new(law: F) -> Self {
        Self {
            width: 0,
            commands: Vec::new(),
            law,
        }
    }
}

impl<F> ExternalController for PerVehicle<F>
where
    F: FnMut(usize, &Observation, &mut [f64]) + Send,
{
    fn reset(&mut self, lanes: &LaneInfo<'_>) -> Result<(), ExternalError> {
        self.width = lanes.level.width();
        self.commands = vec![0.0; lanes.len() * self.width];
        Ok(())
    }

    fn step(&mut self, observations: &Observations<'_>) -> Result<&[f64], ExternalError> {
        for (i, cmd) in self.commands.chunks_mut(self.width).enumerate() {
            if observations.active[i] {
                (self.law)(i, &Observation::read(observations.lane(i)), cmd);
            }
        }
        Ok(&self.commands)
    }
}

/// The controllers bound to a scenario's or a campaign's external entries, found by label.
pub trait Binder: Sync {
    /// A controller for a batch of lanes of the entry labelled `label` (`None`: nothing is
    /// bound to it). Called once per batch; the controller is reset for each.
    fn bind(&self, label: &str) -> Option<Box<dyn ExternalController + '_>>;
}

/// No controller bound to anything: external entries are refused ([`SimError::Unbound`]).
///
/// [`SimError::Unbound`]: crate::sim::engine::SimError::Unbound
#[derive(Debug, Clone, Copy, Default)]
pub struct Unbound;

impl Binder for Unbound {
    fn bind(&self, _label: &str) -> Option<Box<dyn ExternalController + '_>> {
        None
    }
}

/// A binder from a function of the label, for Rust callers:
/// `FnBinder(|label| (label == "mine").then(|| Box::new(MyLaw::new()) as _))`.
pub struct FnBinder<F>(pub F);

impl<F> Binder for FnBinder<F>
where
    F: Fn(&str) -> Option<Box<dyn ExternalController>> + Sync,
{
    fn bind(&self, label: &str) -> Option<Box<dyn ExternalController + '_>> {
        (self.0)(label)
    }
}
