//! Plants: the attitude of a rigid body under three kinds of input.
//!
//! | plant | input | model |
//! |---|---|---|
//! | [`Plant::Kinematic`] | body rate [rad/s] | `q_dot = 1/2 q (x) [0, omega]` (1.18), the (2.14) case |
//! | [`Plant::RigidBody`] | torque [N m] | (1.18)-(1.19) with any SPD `J` |
//! | [`Plant::AntxIdentified`] | normalized moments in `[-1, 1]` | the lab's identified axis model: per body axis `omega_dot = M omega + B u(t - d)`, exact kinematics |
//! | [`Plant::AntxPhysical`] | normalized moments in `[-1, 1]` | our earlier stand-in: first-order actuator lag `tau_m`, then `tau = diag(tau_max) u`, then (1.19) |
//! | [`Plant::Quadrotor`] | motor thrusts | the full 6-DOF quadrotor ([`crate::model::quadrotor`]) |
//!
//! **The ANT-X attitude plant**. The thesis simulates the lab's PBSID
//! "identified dynamics" (3.1.2, 3.2.2) without publishing them. Our default,
//! [`Plant::AntxIdentified`], is the lab's own identified axis model from a public
//! model-identification exercise of the same lab (single-axis ANT-X simulator, input the
//! normalized pitching moment): `M = -2.6478 1/s`, `B = 450.71 rad/s^2` per unit moment for
//! roll and pitch, and an input delay of one rate-loop sample (the exercise delays the mixer
//! by one sample). **Yaw is not published**: `B_z = 450.71 (0.047 / 0.166)
//! (0.00307 / 0.00239) = 163.9 rad/s^2` (the ratio of yaw to roll torque authority and of
//! the (3.7) inertias) and `M_z = M` are *our assumption* ([`Plant::assumption`] says so
//! beside any figure computed on it).
//! The axes are decoupled (no gyroscopic term: the identified model has none), and the
//! moments saturate at `+-1` before the delay.
//!
//! [`Plant::AntxPhysical`] is the stand-in we used before: a first-order actuator lag into
//! `tau = diag(tau_max) u` on the rigid body with `J` of (3.7). A unit moment gives it only
//! `0.166 / 0.00307 = 54 rad/s^2`, 8.3 times less than the identified `B`: a fair model of a
//! heavier airframe, kept so the two can be compared (`model = "physical"` in a scenario).
//!
//! Integration: the kinematic plant with its rate held over a step is integrated exactly by
//! the exponential map; the others by classical RK4 on `(q, omega, actuator)` with the
//! quaternion components integrated and renormalized after the step (the attitude stays on
//! the unit sphere to rounding).

use crate::model::quadrotor::{Quadrotor, QuadrotorState};
use crate::model::rigid_body::{self, rk4_attitude};
use hybrid_core::nalgebra::{Matrix3, UnitQuaternion, Vector3};
use hybrid_core::quat::exp_map_step;

/// ANT-X inertia, thesis (3.7) [kg m^2].
pub const ANTX_INERTIA_DIAG: [f64; 3] = [0.00307, 0.00307, 0.00239];
/// ANT-X torque for a normalized moment of 1 (half of `T_max` differential per motor)
/// [N m].
pub const ANTX_TORQUE_MAX: [f64; 3] = [0.166, 0.166, 0.047];
/// ANT-X physical attitude plant: actuator time constant \[s\].
pub const ANTX_ACTUATOR_TIME_CONSTANT: f64 = 0.02;
/// ANT-X identified axis model: rate damping `d = -M` per axis (roll, pitch, yaw) \[1/s\]
/// (`M = -2.6478 1/s`; yaw assumed equal to roll and pitch). The full
/// quadrotor preset uses it too.
pub const ANTX_RATE_DAMPING: [f64; 3] = [2.6478, 2.6478, 2.6478];
/// ANT-X identified axis model: moment effectiveness `B` per axis (roll, pitch, yaw)
/// [rad/s^2 per unit normalized moment] (yaw
/// `450.71 (0.047 / 0.166) (0.00307 / 0.00239)`, our assumption).
pub const ANTX_MOMENT_GAIN: [f64; 3] = [450.71, 450.71, ANTX_YAW_MOMENT_GAIN];
/// ANT-X identified axis model: input delay [rate-loop samples].
pub const ANTX_INPUT_DELAY_SAMPLES: u32 = 1;
const ANTX_YAW_MOMENT_GAIN: f64 = 450.71 * (0.047 / 0.166) * (0.00307 / 0.00239);

/// What acts on a plant besides its command over one step (held constant over it): the
/// disturbances of [`crate::model::disturbance`] evaluated at the step's start. Zero (the
/// [`Default`]) leaves every plant as without it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exogenous {
    /// External force, NED \[N\] (quadrotor).
    pub force_ned: Vector3<f64>,
    /// External torque, body FRD \[N m\] (every plant with dynamics; on the identified ANT-X
    /// model through the inertia its authority implies, `J_i = tau_max_i / B_i`).
    pub torque_body: Vector3<f64>,
    /// Wind velocity, NED \[m/s\]: the quadrotor's drag acts on its velocity relative to it.
    pub wind_ned: Vector3<f64>,
    /// Thrust (and drag torque) of each motor as a fraction of nominal, PX4 numbering
    /// (quadrotor; a motor fault, or the motor constant's mismatch).
    pub motor_efficiency: [f64; 4],
    /// What each moment channel (roll, pitch, yaw) actually delivers as a fraction of what
    /// the actuators were commanded: after the saturation of moment plants, on the torque of
    /// the rigid body, on the mixer's moments of the quadrotor.
    pub moment_gain: Vector3<f64>,
}

impl Default for Exogenous {
    fn default() -> Self {
        Self {
            force_ned: Vector3::zeros(),
            torque_body: Vector3::zeros(),
            wind_ned: Vector3::zeros(),
            motor_efficiency: [1.0; 4],
            moment_gain: Vector3::repeat(1.0),
        }
    }
}

/// What drives a plant for one step (held constant over it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Body rate [rad/s] (kinematic plant).
    Rate(Vector3<f64>),
    /// Body torque [N m] (rigid body).
    Torque(Vector3<f64>),
    /// Normalized moments in `[-1, 1]` (ANT-X attitude plant).
    Moments(Vector3<f64>),
    /// Thrust command per motor \[N\] (full quadrotor, after the mixer).
    MotorThrusts([f64; 4]),
}

impl Command {
    /// The vector, whatever its kind.
    pub fn vector(&self) -> Vector3<f64> {
        match self {
            Self::Rate(v) | Self::Torque(v) | Self::Moments(v) => *v,
            Self::MotorThrusts(_) => Vector3::zeros(),
        }
    }

    /// The kind of input as a word, for messages.
    pub fn kind(&self) -> CommandKind {
        match self {
            Self::Rate(_) => CommandKind::Rate,
            Self::Torque(_) => CommandKind::Torque,
            Self::Moments(_) => CommandKind::Moments,
            Self::MotorThrusts(_) => CommandKind::MotorThrusts,
        }
    }
}

/// The kinds of [`Command`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// Body rate.
    Rate,
    /// Torque.
    Torque,
    /// Normalized moments.
    Moments,
    /// Motor thrusts.
    MotorThrusts,
}

impl CommandKind {
    /// The snake_case name logs and Python use: `rate`, `torque`, `moments`,
    /// `motor_thrusts`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Rate => "rate",
            Self::Torque => "torque",
            Self::Moments => "moments",
            Self::MotorThrusts => "motor_thrusts",
        }
    }
}

impl core::fmt::Display for CommandKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Rate => "body rates",
            Self::Torque => "torques",
            Self::Moments => "normalized moments",
            Self::MotorThrusts => "motor thrusts",
        })
    }
}

/// The state of a plant (attitude plants leave the translational and rotor parts at zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Attitude, body -> NED.
    pub q: UnitQuaternion<f64>,
    /// Body rate [rad/s].
    pub omega: Vector3<f64>,
    /// ANT-X physical attitude plant only: the lagged normalized moments the rotors
    /// actually produce.
    pub actuator: Vector3<f64>,
    /// Quadrotor only: position, NED \[m\].
    pub position: Vector3<f64>,
    /// Quadrotor only: velocity, NED \[m/s\].
    pub velocity: Vector3<f64>,
    /// Quadrotor only: rotor speeds `Omega_i` \[rad/s\], PX4 numbering.
    pub rotor_speed: [f64; 4],
}

impl PlantState {
    /// At `q`, turning at `omega`, everything else at rest at the origin.
    pub fn new(q: UnitQuaternion<f64>, omega: Vector3<f64>) -> Self {
        Self {
            q,
            omega,
            actuator: Vector3::zeros(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            rotor_speed: [0.0; 4],
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        // Plain loops: this runs once per plant step.
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        finite(self.q.coords.as_slice())
            && finite(self.omega.as_slice())
            && finite(self.position.as_slice())
            && finite(self.velocity.as_slice())
            && finite(&self.rotor_speed)
    }
}

/// Inertia and its inverse, checked once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    j: Matrix3<f64>,
    j_inv: Matrix3<f64>,
    /// `(diag J, diag J^-1)` when `J` is diagonal (the products then skip the zeros and give
    /// the same numbers).
    diagonal: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl Inertia {
    /// `None` unless `j` is symmetric positive-definite.
    pub fn new(j: Matrix3<f64>) -> Option<Self> {
        if !hybrid_core::mayhew::is_symmetric_positive_definite(&j) {
            return None;
        }
        let j_inv = j.try_inverse()?;
        let off_diagonal_zero = (0..3).all(|r| (0..3).all(|c| r == c || j[(r, c)] == 0.0));
        let diagonal = off_diagonal_zero.then(|| (j.diagonal(), j_inv.diagonal()));
        Some(Self { j, j_inv, diagonal })
    }

    /// `omega_dot = J^-1 ((J omega) x omega + tau)` (1.19) [rad/s^2], body frame.
    #[inline]
    pub fn angular_acceleration(
        &self,
        omega_b: &Vector3<f64>,
        torque_b: &Vector3<f64>,
    ) -> Vector3<f64> {
        match &self.diagonal {
            Some((j, j_inv)) => {
                (j.component_mul(omega_b).cross(omega_b) + torque_b).component_mul(j_inv)
            }
            None => rigid_body::angular_acceleration(&self.j, &self.j_inv, omega_b, torque_b),
        }
    }

    /// `J` [kg m^2].
    pub fn matrix(&self) -> &Matrix3<f64> {
        &self.j
    }

    /// `J^-1`.
    pub fn inverse(&self) -> &Matrix3<f64> {
        &self.j_inv
    }
}

/// The identified ANT-X axis model: per body axis `i`,
/// `omega_dot_i = M_i omega_i + B_i u_i(t - d T_rate)` with `M_i = -damping_i`, `u` the
/// normalized moments clamped to `+-1`, `T_rate` the rate-loop period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifiedAxes {
    /// Rate damping `-M` per axis (roll, pitch, yaw) \[1/s\], each >= 0 (the identified
    /// 2.6478).
    pub damping: Vector3<f64>,
    /// `B` per axis (roll, pitch, yaw) [rad/s^2 per unit normalized moment], each > 0.
    pub moment_gain: Vector3<f64>,
    /// `d`: the command reaches the rotors this many rate-loop samples after the controller
    /// computed it (the engine keeps the delay line; 0 is no delay).
    pub input_delay_samples: u32,
    /// The inertia through which an external torque acts \[kg m^2\]: the one the identified
    /// authority implies, `J_i = tau_max_i / B_i` (`tau_max` of [`ANTX_TORQUE_MAX`]; SPEC 4's
    /// inertia note), see [`Self::with_authority`].
    pub torque_inertia: Vector3<f64>,
}

impl IdentifiedAxes {
    /// The lab's identified ANT-X model (yaw: our assumption; see the module docs).
    pub fn antx() -> Self {
        Self::with_authority(
            Vector3::from(ANTX_RATE_DAMPING),
            Vector3::from(ANTX_MOMENT_GAIN),
            ANTX_INPUT_DELAY_SAMPLES,
        )
    }

    /// The model with these coefficients, its torque inertia the one `B` implies,
    /// `J_i = tau_max_i / B_i`.
    pub fn with_authority(
        damping: Vector3<f64>,
        moment_gain: Vector3<f64>,
        input_delay_samples: u32,
    ) -> Self {
        Self {
            damping,
            moment_gain,
            input_delay_samples,
            torque_inertia: Vector3::from(ANTX_TORQUE_MAX).component_div(&moment_gain),
        }
    }

    /// `omega_dot = M omega + B u = -damping omega + B u` [rad/s^2] for moments `u` already
    /// clamped.
    #[inline]
    pub fn angular_acceleration(&self, omega: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
        self.moment_gain.component_mul(u) - self.damping.component_mul(omega)
    }
}

/// A plant; see the module docs.
// One per scenario, read on every step: the quadrotor's parameters inline, not boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Plant {
    /// Attitude driven by a commanded body rate.
    Kinematic,
    /// Rigid body driven by torque.
    RigidBody {
        /// Inertia.
        inertia: Inertia,
    },
    /// The ANT-X identified attitude dynamics driven by normalized moments (the default
    /// `antx_attitude` plant).
    AntxIdentified(IdentifiedAxes),
    /// The ANT-X physical stand-in driven by normalized moments (`model = "physical"`).
    AntxPhysical {
        /// Inertia.
        inertia: Inertia,
        /// Torque per unit normalized moment [N m].
        torque_max: Vector3<f64>,
        /// Actuator time constant `tau_m` \[s\], > 0.
        actuator_time_constant: f64,
    },
    /// The full quadrotor: the controller's normalized moments and the position loop's
    /// collective thrust go through the mixer; the plant takes motor thrusts.
    Quadrotor(Quadrotor),
}

impl Plant {
    /// The ANT-X attitude plant: the identified model.
    pub fn antx() -> Self {
        Self::AntxIdentified(IdentifiedAxes::antx())
    }

    /// The ANT-X physical stand-in: `J` of (3.7), `tau_max`, a 20 ms actuator lag.
    pub fn antx_physical() -> Self {
        Self::AntxPhysical {
            inertia: Inertia::new(Matrix3::from_diagonal(&Vector3::from(ANTX_INERTIA_DIAG)))
                .unwrap_or_else(|| unreachable!("the ANT-X inertia is SPD")),
            torque_max: Vector3::from(ANTX_TORQUE_MAX),
            actuator_time_constant: ANTX_ACTUATOR_TIME_CONSTANT,
        }
    }

    /// What the attitude controller must give this plant (for the quadrotor: normalized
    /// moments, which the engine mixes into motor thrusts).
    pub fn input(&self) -> CommandKind {
        match self {
            Self::Kinematic => CommandKind::Rate,
            Self::RigidBody { .. } => CommandKind::Torque,
            Self::AntxIdentified(_) | Self::AntxPhysical { .. } | Self::Quadrotor(_) => {
                CommandKind::Moments
            }
        }
    }

    /// What in this plant's parameters is our assumption, not the lab's identification, in
    /// one line (the identified model's yaw axis; the quadrotor's yaw damping), or `None`.
    pub fn assumption(&self) -> Option<String> {
        match self {
            Self::AntxIdentified(axes) => Some(format!(
                "the identified ANT-X model's yaw axis (B_z = {:.1} rad/s^2, M_z = {:.4} 1/s) \
                 is our assumption, not the lab's identification",
                axes.moment_gain.z, -axes.damping.z
            )),
            Self::Quadrotor(quad) if quad.params.angular_damping.z != 0.0 => Some(format!(
                "the quadrotor's yaw rate damping ({:.4} 1/s) is assumed equal to the \
                 identified roll/pitch value",
                quad.params.angular_damping.z
            )),
            _ => None,
        }
    }

    /// Rate-loop samples between a command and the plant acting on it (the identified ANT-X
    /// model's `d`; 0 for the others).
    pub fn input_delay_samples(&self) -> u32 {
        match self {
            Self::AntxIdentified(axes) => axes.input_delay_samples,
            _ => 0,
        }
    }

    /// The inertia, when the plant has one (the identified ANT-X model has none).
    pub fn inertia(&self) -> Option<&Inertia> {
        match self {
            Self::Kinematic | Self::AntxIdentified(_) => None,
            Self::RigidBody { inertia } | Self::AntxPhysical { inertia, .. } => Some(inertia),
            Self::Quadrotor(quad) => Some(&quad.params.inertia),
        }
    }

    /// This plant with its parameters scaled by `m` (the plant as it is against the one the
    /// controllers assume): the inertia `J -> S J S`, `S = diag(sqrt s)` (`diag(s) J` for a
    /// diagonal `J`), on the identified model as `B -> B / s` (the same acceleration per
    /// torque); the motor constant on the moment effectiveness (`B`, `tau_max`; the
    /// quadrotor's is a motor efficiency, [`crate::model::disturbance::DisturbanceRun`]);
    /// the quadrotor's mass.
    pub fn with_mismatch(&self, m: &crate::model::disturbance::Mismatch) -> Self {
        let scale_inertia = |inertia: &Inertia| {
            let s = Matrix3::from_diagonal(&m.inertia.map(f64::sqrt));
            Inertia::new(s * inertia.matrix() * s).unwrap_or(*inertia)
        };
        if *m == crate::model::disturbance::Mismatch::default() {
            return self.clone();
        }
        match self {
            Self::Kinematic => Self::Kinematic,
            Self::RigidBody { inertia } => Self::RigidBody {
                inertia: scale_inertia(inertia),
            },
            Self::AntxIdentified(axes) => Self::AntxIdentified(IdentifiedAxes {
                moment_gain: axes.moment_gain.component_div(&m.inertia) * m.motor_constant,
                torque_inertia: axes.torque_inertia.component_mul(&m.inertia),
                ..*axes
            }),
            Self::AntxPhysical {
                inertia,
                torque_max,
                actuator_time_constant,
            } => Self::AntxPhysical {
                inertia: scale_inertia(inertia),
                torque_max: torque_max * m.motor_constant,
                actuator_time_constant: *actuator_time_constant,
            },
            Self::Quadrotor(quad) => {
                let mut params = quad.params;
                params.mass *= m.mass;
                params.inertia = scale_inertia(&params.inertia);
                Self::Quadrotor(Quadrotor::new(params).unwrap_or_else(|| quad.clone()))
            }
        }
    }

    /// Advance `state` by `dt` \[s\] with `command` held and no disturbance. A command of the
    /// wrong kind (a caller bug the engine rules out at validation) acts as zero input.
    pub fn step(&self, state: &PlantState, command: &Command, dt: f64) -> PlantState {
        self.advance(state, command, dt, None)
    }

    /// Advance `state` by `dt` \[s\] with `command` and the disturbances `exo` held (the
    /// kinematic plant has no dynamics for them to act on: it ignores them). With
    /// `Exogenous::default()` it gives [`Self::step`]'s state.
    pub fn step_with(
        &self,
        state: &PlantState,
        command: &Command,
        dt: f64,
        exo: &Exogenous,
    ) -> PlantState {
        self.advance(state, command, dt, Some(exo))
    }

    /// The one step of every plant; `exo: None` (no disturbance) compiles to the plain
    /// step, without the disturbance terms.
    #[inline(always)]
    fn advance(
        &self,
        state: &PlantState,
        command: &Command,
        dt: f64,
        exo: Option<&Exogenous>,
    ) -> PlantState {
        if let Self::Quadrotor(quad) = self {
            let thrust = match command {
                Command::MotorThrusts(t) => *t,
                _ => [0.0; 4],
            };
            return quad_step(quad, state, &thrust, dt, exo);
        }
        let u = if command.kind() == self.input() {
            command.vector()
        } else {
            Vector3::zeros()
        };
        match self {
            Self::Quadrotor(_) => *state,
            Self::Kinematic => PlantState::new(exp_map_step(&state.q, &u, dt), u),
            Self::RigidBody { inertia } => {
                let torque = match exo {
                    Some(e) => u.component_mul(&e.moment_gain) + e.torque_body,
                    None => u,
                };
                let (q, omega, _) =
                    rk4_attitude(&state.q, &state.omega, &Vector3::zeros(), dt, |_, w, _| {
                        let accel = inertia.angular_acceleration(w, &torque);
                        (accel, Vector3::zeros())
                    });
                PlantState::new(q, omega)
            }
            Self::AntxIdentified(axes) => {
                let u = u.map(|x| x.clamp(-1.0, 1.0));
                let (q, omega, _) = match exo {
                    None => {
                        rk4_attitude(&state.q, &state.omega, &Vector3::zeros(), dt, |_, w, _| {
                            (axes.angular_acceleration(w, &u), Vector3::zeros())
                        })
                    }
                    Some(e) => {
                        let u = u.component_mul(&e.moment_gain);
                        let extra = e.torque_body.component_div(&axes.torque_inertia);
                        rk4_attitude(&state.q, &state.omega, &Vector3::zeros(), dt, |_, w, _| {
                            (axes.angular_acceleration(w, &u) + extra, Vector3::zeros())
                        })
                    }
                };
                PlantState::new(q, omega)
            }
            Self::AntxPhysical {
                inertia,
                torque_max,
                actuator_time_constant,
            } => {
                let u = u.map(|x| x.clamp(-1.0, 1.0));
                let inv_tau = 1.0 / actuator_time_constant;
                let (scale, torque_d) = match exo {
                    Some(e) => (torque_max.component_mul(&e.moment_gain), e.torque_body),
                    None => (*torque_max, Vector3::zeros()),
                };
                let (q, omega, actuator) = match exo {
                    None => rk4_attitude(&state.q, &state.omega, &state.actuator, dt, |_, w, a| {
                        let torque = a.component_mul(&scale);
                        (inertia.angular_acceleration(w, &torque), (u - a) * inv_tau)
                    }),
                    Some(_) => {
                        rk4_attitude(&state.q, &state.omega, &state.actuator, dt, |_, w, a| {
                            let torque = a.component_mul(&scale) + torque_d;
                            (inertia.angular_acceleration(w, &torque), (u - a) * inv_tau)
                        })
                    }
                };
                PlantState {
                    actuator,
                    ..PlantState::new(q, omega)
                }
            }
        }
    }
}

fn quad_step(
    quad: &Quadrotor,
    s: &PlantState,
    thrust: &[f64; 4],
    dt: f64,
    exo: Option<&Exogenous>,
) -> PlantState {
    let start = QuadrotorState {
        position: s.position,
        velocity: s.velocity,
        q: s.q,
        omega: s.omega,
        rotor_speed: s.rotor_speed,
    };
    let n = match exo {
        Some(e) => quad.step_with(&start, thrust, dt, e),
        None => quad.step(&start, thrust, dt),
    };
    PlantState {
        q: n.q,
        omega: n.omega,
        actuator: Vector3::zeros(),
        position: n.position,
        velocity: n.velocity,
        rotor_speed: n.rotor_speed,
    }
}
