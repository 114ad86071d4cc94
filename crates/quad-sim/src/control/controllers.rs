//! The controllers of hybrid-core behind one interface the engine steps.

use crate::control::external::{ExternalInner, Override};
use crate::control::registry::{ControllerConfig, ControllerSetup};
use crate::control::timing::Timing;
use crate::model::plant::{Command, CommandKind, Plant};
use hybrid_core::attitude::AttitudeLawState;
use hybrid_core::cascade::CascadeState;
use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::reference::ReferenceSample;
use hybrid_core::tracking::{AntxHybridPid, HybridPidLikeLaw};
use hybrid_core::{
    AttitudeLaw, AttitudeSetpoint, Cascade, ConfigError, Controller, InputFault, LogicVar,
    MayhewLaw, MayhewState, Measurement, SamplePeriod, Saturation,
};

/// What a controller reports at a tick, whatever its law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// The command to the plant.
    pub command: Command,
    /// Body-rate setpoint [rad/s] (cascades; zero for torque laws).
    pub rate_sp: Vector3<f64>,
    /// Error quaternion `q_d^-1 (x) q_meas` the controller computed.
    pub q_e: UnitQuaternion<f64>,
    /// The sign in force.
    pub h: LogicVar,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Jumps so far.
    pub jumps: u32,
    /// Any input fault flagged.
    pub fault: bool,
}

impl Tick {
    fn new(
        command: Command,
        rate_sp: Vector3<f64>,
        q_e: UnitQuaternion<f64>,
        h: LogicVar,
        (jumped, jumps): (bool, u32),
        fault: InputFault,
    ) -> Self {
        Self {
            command,
            rate_sp,
            q_e,
            h,
            jumped,
            jumps,
            fault: fault.any(),
        }
    }
}

/// A core controller built for a plant.
#[derive(Debug, Clone)]
pub enum SimController {
    /// A cascade driving normalized moments.
    Cascade(Box<Cascade<f64>>),
    /// A cascade's attitude law alone, driving a kinematic plant with its rate setpoint.
    AttitudeOnly(AttitudeLaw<f64>),
    /// Mayhew's torque law.
    Mayhew(MayhewLaw<f64>),
    /// Su's tracking law.
    HybridPidLike(Box<HybridPidLikeLaw<f64>>),
    /// The ANT-X hybrid PID.
    AntxHybridPid(Box<AntxHybridPid<f64>>),
    /// An external controller's inner loop, stepped with its command by
    /// [`SimController::step_external`] ([`SimController::step`] holds).
    External(Box<ExternalInner>),
}

impl SimController {
    /// Build the controller of `setup` for `plant` at the scenario's rates.
    pub fn build(
        setup: &ControllerSetup,
        plant: &Plant,
        timing: &Timing,
    ) -> Result<Self, ConfigError> {
        let rate_period = SamplePeriod::new(timing.rate_dt())?;
        let attitude_period =
            SamplePeriod::new(f64::from(timing.attitude_divider) / f64::from(timing.plant_hz))?;
        Ok(match setup.config {
            ControllerConfig::Cascade(c) if setup.config.command_on(plant) == CommandKind::Rate => {
                let mut law = AttitudeLaw::new(c.attitude, attitude_period)?;
                law.reset(AttitudeLawState::new(setup.h0));
                Self::AttitudeOnly(law)
            }
            ControllerConfig::Cascade(c) => {
                let mut cascade = Cascade::new(c, rate_period)?;
                cascade.reset(CascadeState::new(setup.h0));
                Self::Cascade(Box::new(cascade))
            }
            ControllerConfig::Mayhew(c) => {
                let mut law = MayhewLaw::new(c, rate_period)?;
                law.reset(MayhewState::new(setup.h0));
                Self::Mayhew(law)
            }
            ControllerConfig::HybridPidLike(c) => {
                let mut law = HybridPidLikeLaw::new(c, rate_period)?;
                let mut s = law.state();
                s.logic.h = setup.h0;
                law.reset(s);
                Self::HybridPidLike(Box::new(law))
            }
            ControllerConfig::AntxHybridPid(c) => {
                let mut law = AntxHybridPid::new(c, rate_period)?;
                let mut s = law.state();
                s.logic.h = setup.h0;
                law.reset(s);
                Self::AntxHybridPid(Box::new(law))
            }
            ControllerConfig::External(c) => Self::External(Box::new(ExternalInner::build(
                &c,
                setup.h0,
                plant,
                timing.rate_dt(),
                attitude_period.dt(),
            )?)),
        })
    }

    /// The inner loop if this is an external controller.
    pub fn external(&self) -> Option<&ExternalInner> {
        match self {
            Self::External(e) => Some(e),
            _ => None,
        }
    }

    /// One rate-loop tick of an external controller with its (checked) `command`; `None`
    /// for a built-in law or a hold (see [`ExternalInner::step`]).
    pub fn step_external(
        &mut self,
        meas: &Measurement<f64>,
        reference: &ReferenceSample<f64>,
        attitude_tick: bool,
        command: &[f64],
    ) -> Option<(Tick, Override)> {
        match self {
            Self::External(e) => e.step(meas, &reference.q_d, attitude_tick, command),
            _ => None,
        }
    }

    /// Report a mixer's saturation after a tick (the cascades feed it to their rate PID's
    /// anti-windup, as PX4 does with the allocator's status; the other laws ignore it).
    pub fn report_mixer_saturation(&mut self, saturation: Saturation) {
        match self {
            Self::Cascade(c) => c.set_mixer_saturation(saturation),
            Self::External(e) => e.report_mixer_saturation(saturation),
            _ => {}
        }
    }

    /// One rate-loop tick. `attitude_tick` says the attitude sensor has a new sample (the
    /// kinematic attitude law only runs then and returns `None` otherwise: hold). The
    /// cascades get `q_d` as their setpoint, without feed-forward (they are regulators; the
    /// tracking laws use `omega_d` and `omega_d_dot`).
    pub fn step(
        &mut self,
        meas: &Measurement<f64>,
        reference: &ReferenceSample<f64>,
        attitude_tick: bool,
    ) -> Option<Tick> {
        match self {
            Self::Cascade(c) => {
                let sp = AttitudeSetpoint::hold(reference.q_d);
                let o = c.step(meas, &sp);
                Some(Tick::new(
                    Command::Moments(o.moments),
                    o.rate_sp_b,
                    o.q_e,
                    o.h,
                    (o.jumped, o.jumps),
                    o.fault,
                ))
            }
            Self::AttitudeOnly(law) => {
                if !attitude_tick {
                    return None;
                }
                let sp = AttitudeSetpoint::hold(reference.q_d);
                let o = law.step(&meas.q_wb, &sp);
                Some(Tick::new(
                    Command::Rate(o.rate_sp_b),
                    o.rate_sp_b,
                    o.q_e,
                    o.h,
                    (o.jumped, o.jumps),
                    o.fault,
                ))
            }
            Self::Mayhew(law) => {
                let o = law.step(meas, &reference.q_d);
                Some(Tick::new(
                    Command::Torque(o.torque_b),
                    Vector3::zeros(),
                    o.q_e,
                    o.h,
                    (o.jumped, o.jumps),
                    o.fault,
                ))
            }
            Self::HybridPidLike(law) => {
                let o = law.step(meas, reference);
                Some(Tick::new(
                    Command::Torque(o.torque_b),
                    Vector3::zeros(),
                    o.q_e,
                    o.h,
                    (o.jumped, o.jumps),
                    o.fault,
                ))
            }
            Self::AntxHybridPid(law) => {
                let o = law.step(meas, reference);
                Some(Tick::new(
                    Command::Moments(o.moments),
                    Vector3::zeros(),
                    o.q_e,
                    o.h,
                    (o.jumped, o.jumps),
                    o.fault,
                ))
            }
            Self::External(_) => None,
        }
    }
}
