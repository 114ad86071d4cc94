//! The full quadrotor (SPEC section 4): 6-DOF rigid body in NED with gravity, four motors
//! with first-order speed lag, `T_i = K_T Omega_i^2`, `Q_i = K_Q Omega_i^2`,
//! `Omega_i in [0, Omega_max]`, the quad X geometry of (1.20)-(1.24) (PX4 numbering), and an
//! optional linear drag. It shares the rigid-body rotation code and the RK4 integrator with
//! the attitude plants ([`crate::rigid_body`]).

use crate::plant::Inertia;
use crate::rigid_body::{
    quaternion_at, quaternion_rate, rk4, set_quaternion, set_vector, vector_at,
};
use hybrid_core::mixer::{QuadXMixer, QuadXMixerConfig};
use hybrid_core::nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion, Vector3, Vector4};
use hybrid_core::position::GRAVITY;
use hybrid_core::quat::safe_normalize;
use std::ops::{Add, Mul};

/// Physical parameters of a quadrotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadrotorParams {
    /// Mass `m` \[kg\].
    pub mass: f64,
    /// Inertia `J` \[kg m^2\].
    pub inertia: Inertia,
    /// Geometry and thrust limits: arm `b` \[m\], `T_max` per motor \[N\], `K_Q / K_T` \[m\].
    pub mixer: QuadXMixerConfig<f64>,
    /// Motor speed time constant \[s\].
    pub motor_time_constant: f64,
    /// Largest rotor speed `Omega_max` \[rad/s\]; `K_T = T_max / Omega_max^2`.
    pub rotor_speed_max: f64,
    /// Linear drag coefficients (NED x, y, z) \[kg/s\]: force `-D v`.
    pub linear_drag: Vector3<f64>,
}

impl QuadrotorParams {
    /// The ANT-X quadrotor (thesis Table 4.1 and (3.7); the rest SPEC section 4's, consistent
    /// with a 240 g quad of thrust-to-weight 2.5): `m = 0.24 kg`,
    /// `J = diag(0.00307, 0.00307, 0.00239) kg m^2`, `b = 0.08 m`, `T_max = 1.47 N`,
    /// `K_Q / K_T = 0.016 m`, motor time constant 0.03 s; `Omega_max = 2000 rad/s` is ours
    /// (only `K_T` depends on it); no drag.
    pub fn antx() -> Self {
        Self {
            mass: 0.24,
            inertia: Inertia::new(Matrix3::from_diagonal(&Vector3::new(
                0.00307, 0.00307, 0.00239,
            )))
            .unwrap_or_else(|| unreachable!("the ANT-X inertia is SPD")),
            mixer: QuadXMixerConfig::antx(),
            motor_time_constant: 0.03,
            rotor_speed_max: 2000.0,
            linear_drag: Vector3::zeros(),
        }
    }

    /// `K_T = T_max / Omega_max^2` \[N s^2\].
    pub fn thrust_coefficient(&self) -> f64 {
        self.mixer.thrust_max_n / (self.rotor_speed_max * self.rotor_speed_max)
    }

    /// The normalized collective thrust that hovers: `m g / (4 T_max)`.
    pub fn hover_thrust(&self) -> f64 {
        self.mass * GRAVITY / (4.0 * self.mixer.thrust_max_n)
    }

    /// The rotor speed that gives thrust `t` \[N\] (clipped to `[0, T_max]`).
    pub fn rotor_speed_for(&self, t: f64) -> f64 {
        (t.clamp(0.0, self.mixer.thrust_max_n) / self.thrust_coefficient()).sqrt()
    }
}

/// Full state of a quadrotor, packed for the integrator:
/// `[p (3), v (3), q (4, w x y z), omega (3), Omega (4)]`.
pub type QuadrotorVector = SVector<f64, 17>;

/// The quadrotor plant with its mixer built once.
#[derive(Debug, Clone)]
pub struct Quadrotor {
    /// Parameters.
    pub params: QuadrotorParams,
    mixer: QuadXMixer<f64>,
}

impl PartialEq for Quadrotor {
    /// Two quadrotors are equal when their parameters are (the mixer is derived from them).
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
    }
}

impl Quadrotor {
    /// A quadrotor with `params`; `None` if the mixer geometry is invalid.
    pub fn new(params: QuadrotorParams) -> Option<Self> {
        Some(Self {
            params,
            mixer: QuadXMixer::new(params.mixer).ok()?,
        })
    }

    /// The mixer of this airframe (the controllers' allocation uses the same geometry).
    pub fn mixer(&self) -> &QuadXMixer<f64> {
        &self.mixer
    }

    /// Advance `(p, v, q, omega, Omega)` by `dt` \[s\] with the motor thrust commands
    /// `thrust_cmd` \[N\] held (each turned into a rotor-speed command).
    pub fn step(&self, x: &QuadrotorVector, thrust_cmd: &[f64; 4], dt: f64) -> QuadrotorVector {
        let p = &self.params;
        let k_t = p.thrust_coefficient();
        let omega_cmd = thrust_cmd.map(|t| p.rotor_speed_for(t));
        let inv_tau = 1.0 / p.motor_time_constant;
        let start = QuadState {
            position: vector_at(x, 0),
            velocity: vector_at(x, 3),
            q: quaternion_at(x, 6),
            omega: vector_at(x, 10),
            rotor: Vector4::new(x[13], x[14], x[15], x[16]),
        };
        let omega_cmd = Vector4::from(omega_cmd);
        let next = rk4(&start, dt, |s| {
            let qu = safe_normalize(&s.q).unwrap_or(UnitQuaternion::identity());
            let thrust = s.rotor.map(|o| k_t * o.max(0.0) * o.max(0.0));
            let (total, moments) = self
                .mixer
                .wrench(&[thrust[0], thrust[1], thrust[2], thrust[3]]);
            let force = qu.transform_vector(&Vector3::new(0.0, 0.0, -total))
                - p.linear_drag.component_mul(&s.velocity);
            QuadState {
                position: s.velocity,
                velocity: force / p.mass + Vector3::new(0.0, 0.0, GRAVITY),
                q: quaternion_rate(&s.q, &s.omega),
                omega: p.inertia.angular_acceleration(&s.omega, &moments),
                rotor: (omega_cmd - s.rotor) * inv_tau,
            }
        });
        let q = safe_normalize(&next.q).unwrap_or(UnitQuaternion::identity());
        let mut out = QuadrotorVector::zeros();
        set_vector(&mut out, 0, &next.position);
        set_vector(&mut out, 3, &next.velocity);
        set_quaternion(&mut out, 6, q.quaternion());
        set_vector(&mut out, 10, &next.omega);
        for i in 0..4 {
            out[13 + i] = next.rotor[i].clamp(0.0, p.rotor_speed_max);
        }
        out
    }

    /// The thrust of each motor at rotor speeds `rotor` \[N\].
    pub fn motor_thrust(&self, rotor: &[f64; 4]) -> [f64; 4] {
        let k_t = self.params.thrust_coefficient();
        rotor.map(|o| k_t * o * o)
    }
}

/// The quadrotor's state inside one RK4 step (the quaternion as integrated).
#[derive(Debug, Clone, Copy, PartialEq)]
struct QuadState {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    q: Quaternion<f64>,
    omega: Vector3<f64>,
    rotor: Vector4<f64>,
}

impl Add for QuadState {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            position: self.position + o.position,
            velocity: self.velocity + o.velocity,
            q: self.q + o.q,
            omega: self.omega + o.omega,
            rotor: self.rotor + o.rotor,
        }
    }
}

impl Mul<f64> for QuadState {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        Self {
            position: self.position * k,
            velocity: self.velocity * k,
            q: self.q * k,
            omega: self.omega * k,
            rotor: self.rotor * k,
        }
    }
}
