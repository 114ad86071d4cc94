//! The full quadrotor: 6-DOF rigid body in NED with gravity, four motors
//! with first-order speed lag, `T_i = K_T Omega_i^2`, `Q_i = K_Q Omega_i^2`,
//! `Omega_i in [0, Omega_max]`, the quad X geometry of (1.20)-(1.24) (PX4 numbering), a
//! linear rate damping (the identified model's `M`) and optional drag on the velocity relative
//! to the air (wind): linear per NED axis, linear rotor drag in the rotor plane, quadratic body
//! drag. It shares the rigid-body rotation code and the RK4 integrator with the attitude
//! plants ([`crate::model::rigid_body`]).
//!
//! Drag force, with `v_a = v - w` the velocity relative to the air (NED, `w` the wind) and
//! `v_a,b = R(q)^T v_a` in body FRD axes:
//! `F_drag = -D v_a + R(q) (-c_r P v_a,b) - c_b |v_a| v_a`, `P = diag(1, 1, 0)`:
//! `D` the linear drag per NED axis \[kg/s\], `c_r` the linear rotor drag \[kg/s\] (induced drag
//! and blade flapping: the rotors resist air flowing through the rotor plane sideways,
//! linearly in the speed; taken constant, its value at hover), `c_b = rho C_d A / 2` the
//! quadratic body drag \[kg/m\].

use crate::model::plant::{ANTX_RATE_DAMPING, Exogenous, Inertia};
use crate::model::rigid_body::{quaternion_rate, rk4};
use hybrid_core::mixer::{QuadXMixer, QuadXMixerConfig};
use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};
use hybrid_core::position::GRAVITY;
use hybrid_core::quat::safe_normalize;
use std::ops::{Add, Mul};

/// The ANT-X quadrotor's inertia diagonal (FRD roll, pitch, yaw) \[kg m^2\], from the mass
/// breakdown of [`QuadrotorParams::antx`] (not the thesis' (3.7)).
pub const ANTX_QUADROTOR_INERTIA_DIAG: [f64; 3] = [3.58e-4, 3.76e-4, 7.25e-4];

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
    /// Linear drag coefficients (NED x, y, z) \[kg/s\]: force `-D v_a` (`v_a` the velocity
    /// relative to the air).
    pub linear_drag: Vector3<f64>,
    /// Linear rotor drag `c_r` \[kg/s\]: force `-c_r P v_a,b` in the rotor plane (body x, y).
    pub rotor_drag: f64,
    /// Quadratic body drag `c_b = rho C_d A / 2` \[kg/m\]: force `-c_b |v_a| v_a`.
    pub body_drag: f64,
    /// Angular rate damping `d` per body axis (FRD x, y, z) \[1/s\]: torque `-J (d (.) omega)`,
    /// so that on a diagonal `J` each axis has `omega_dot_i = -d_i omega_i + ...`, the
    /// identified model's `M_i = -d_i` (aerodynamic and rotor damping, linear in the rate).
    pub angular_damping: Vector3<f64>,
}

impl QuadrotorParams {
    /// The ANT-X quadrotor: thesis Table 4.1 (`m = 0.24 kg`, 16 cm motor to motor, so
    /// `b = 0.08 m`; 70 g battery) and the lab's values for the rest (`T_max = 1.47 N`,
    /// thrust-to-weight 2.5, `K_Q / K_T = 0.016 m`, motor time constant 0.03 s;
    /// `Omega_max = 2000 rad/s` is ours, only `K_T` depends on it), with an inertia and a rate
    /// damping consistent with the lab's identified axis model; no linear drag.
    ///
    /// **Inertia** `J = diag(3.58e-4, 3.76e-4, 7.25e-4) kg m^2` (body FRD axes), from this mass
    /// breakdown (ours; the total and the battery are Table 4.1's), every part centred in the
    /// rotor plane at the centre of mass:
    ///
    /// | part | mass | shape | `J_xx`, `J_yy`, `J_zz` \[1e-6 kg m^2\] |
    /// |---|---|---|---|
    /// | 4 motors with propellers | 4 x 24 g | points at `b = 0.08 m` on the diagonals (45 deg): `x = y = b / sqrt2` | 307.2, 307.2, 614.4 |
    /// | battery, LiPo 3S 950 mAh | 70 g | box 64 x 31 x 21 mm, long side along x | 8.2, 26.5, 29.5 |
    /// | central stack (plates, FCU, FCC, ESCs) | 58 g | box 70 x 70 x 20 mm | 25.6, 25.6, 47.4 |
    /// | 4 carbon arms | 4 x 4 g | rods from the centre to the motor, on the diagonals | 17.1, 17.1, 34.1 |
    /// | total | 240 g | | 358.1, 376.3, 725.4 |
    ///
    /// (point `J_xx = m y^2`, `J_zz = m b^2`; box `m (a^2 + c^2) / 12`; rod `m b^2 / 3` about
    /// z, half of it about x and y.) The lab's identified model gives roll/pitch
    /// `J = tau_max / B = 0.166 / 450.71 = 3.68e-4 kg m^2` (`tau_max` of the mixer,
    /// `sqrt2 b T_max = 0.1663 N m`: 3.69e-4): the breakdown is within 3 % on both axes
    /// (roll -3.0 %, pitch +2.0 %: `B` = 464.6 and 442.0 rad/s^2; the battery's length makes
    /// pitch the larger). Yaw departs from the assumed
    /// `B_z = 163.9` (`J_zz = 0.047 / 163.9 = 2.87e-4`): a flat quad X has `J_zz` close to
    /// `J_xx + J_yy` (perpendicular axes), 2.5 times that, so this airframe's unit yaw moment
    /// gives `0.047 / 7.25e-4 = 65 rad/s^2`. Against the thesis' (3.7),
    /// `J = diag(0.00307, 0.00307, 0.00239)`: 8.6 / 8.2 times smaller on roll/pitch, 3.3 times
    /// on yaw, and the other way round in shape ((3.7) has `J_zz < J_xx`, a tall body's ratio;
    /// it cannot come from a 4 cm tall airframe of 240 g, nor give the identified `B`). The
    /// laws keep (3.7) where the thesis uses it (the ANT-X hybrid PID's `J C_i` term: a
    /// controller parameter); the plant uses this one. `tests/quadrotor_inertia.rs` recomputes
    /// the table.
    ///
    /// **Rate damping** `d = (2.6478, 2.6478, 2.6478) 1/s`: the identified `M = -2.6478 1/s`
    /// (roll/pitch; yaw the same, our assumption), as a torque `-J (d (.) omega)`
    /// (rotor and aerodynamic damping; at hover it is 7 % of the thesis' rate P gain,
    /// `2.6478 J_yy = 1.0e-3 N m s` against `0.08 tau_max = 1.3e-2 N m s`). Kept because it is
    /// the identified model's other coefficient: with `B` matched and `M` dropped the open-loop
    /// axis would be a pure integrator where the lab measured a pole at -2.65 rad/s.
    pub fn antx() -> Self {
        Self {
            mass: 0.24,
            inertia: Inertia::new(Matrix3::from_diagonal(&Vector3::from(
                ANTX_QUADROTOR_INERTIA_DIAG,
            )))
            .unwrap_or_else(|| unreachable!("the ANT-X inertia is SPD")),
            mixer: QuadXMixerConfig::antx(),
            motor_time_constant: 0.03,
            rotor_speed_max: 2000.0,
            linear_drag: Vector3::zeros(),
            rotor_drag: 0.0,
            body_drag: 0.0,
            angular_damping: Vector3::from(ANTX_RATE_DAMPING),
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

/// The state of a quadrotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadrotorState {
    /// Position in NED \[m\].
    pub position: Vector3<f64>,
    /// Velocity in NED \[m/s\].
    pub velocity: Vector3<f64>,
    /// Attitude, body (FRD) -> NED.
    pub q: UnitQuaternion<f64>,
    /// Body rate \[rad/s\].
    pub omega: Vector3<f64>,
    /// Rotor speeds \[rad/s\], PX4's motor order.
    pub rotor_speed: [f64; 4],
}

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
    /// `thrust_cmd` \[N\] held (each turned into a rotor-speed command), no disturbance.
    pub fn step(&self, x: &QuadrotorState, thrust_cmd: &[f64; 4], dt: f64) -> QuadrotorState {
        self.step_with(x, thrust_cmd, dt, &Exogenous::default())
    }

    /// [`Self::step`] with the disturbances `exo` held: wind in the drag, external force and
    /// torque, motor efficiencies (motor `i` gives `efficiency_i K_T Omega_i^2`: the speed
    /// controller still maps commands to speeds with the nominal `K_T`), the moment channels'
    /// gains on the rotors' moments.
    pub fn step_with(
        &self,
        x: &QuadrotorState,
        thrust_cmd: &[f64; 4],
        dt: f64,
        exo: &Exogenous,
    ) -> QuadrotorState {
        let p = &self.params;
        let efficiency = Vector4::from(exo.motor_efficiency);
        let k_t = p.thrust_coefficient();
        let omega_cmd = thrust_cmd.map(|t| p.rotor_speed_for(t));
        let inv_tau = 1.0 / p.motor_time_constant;
        let start = QuadState {
            position: x.position,
            velocity: x.velocity,
            q: *x.q.quaternion(),
            omega: x.omega,
            rotor: Vector4::from(x.rotor_speed),
        };
        let omega_cmd = Vector4::from(omega_cmd);
        let next = rk4(&start, dt, |s| {
            let qu = safe_normalize(&s.q).unwrap_or(UnitQuaternion::identity());
            let thrust = s
                .rotor
                .map(|o| k_t * o.max(0.0) * o.max(0.0))
                .component_mul(&efficiency);
            let (total, moments) = self
                .mixer
                .wrench(&[thrust[0], thrust[1], thrust[2], thrust[3]]);
            let moments = moments.component_mul(&exo.moment_gain) + exo.torque_body;
            let force = qu.transform_vector(&Vector3::new(0.0, 0.0, -total))
                + self.drag(&qu, &(s.velocity - exo.wind_ned))
                + exo.force_ned;
            QuadState {
                position: s.velocity,
                velocity: force / p.mass + Vector3::new(0.0, 0.0, GRAVITY),
                q: quaternion_rate(&s.q, &s.omega),
                omega: p.inertia.angular_acceleration(&s.omega, &moments)
                    - p.angular_damping.component_mul(&s.omega),
                rotor: (omega_cmd - s.rotor) * inv_tau,
            }
        });
        let q = safe_normalize(&next.q).unwrap_or(UnitQuaternion::identity());
        QuadrotorState {
            position: next.position,
            velocity: next.velocity,
            q,
            omega: next.omega,
            rotor_speed: [0, 1, 2, 3].map(|i| next.rotor[i].clamp(0.0, p.rotor_speed_max)),
        }
    }

    /// The drag force, NED \[N\], at attitude `q` and air-relative velocity `v_air` (NED
    /// \[m/s\]): the module docs' `F_drag`.
    pub fn drag(&self, q: &UnitQuaternion<f64>, v_air: &Vector3<f64>) -> Vector3<f64> {
        let p = &self.params;
        let mut force = -p.linear_drag.component_mul(v_air);
        if p.rotor_drag != 0.0 {
            let v_b = q.inverse_transform_vector(v_air);
            force -= q.transform_vector(&Vector3::new(v_b.x, v_b.y, 0.0)) * p.rotor_drag;
        }
        if p.body_drag != 0.0 {
            force -= v_air * (p.body_drag * v_air.norm());
        }
        force
    }

    /// The thrust of each motor at rotor speeds `rotor` \[N\].
    pub fn motor_thrust(&self, rotor: &[f64; 4]) -> [f64; 4] {
        let k_t = self.params.thrust_coefficient();
        rotor.map(|o| k_t * o * o)
    }
}

/// The quadrotor's state inside one RK4 step (the quaternion as integrated, rotor speeds as
/// a vector).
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
