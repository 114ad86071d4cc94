//! The per-seed draws: the initial attitude and rate of each run, and run `id` as a plain
//! scenario with them written in.

use super::groups::Group;
use super::{ATTITUDE_STREAM, Campaign, RATE_STREAM};
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::engine::initial_attitude_setpoint;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;

/// How the initial attitude is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum AttitudeDraw {
    /// The scenario's, fixed.
    Scenario,
    /// `q_e(0)` uniform on S^3.
    Uniform,
    /// Error angle uniform in `[min, max]` \[rad\], axis uniform.
    Band { min: f64, max: f64 },
    /// A rotation about body z by the group's yaw error.
    YawGrid,
}

impl AttitudeDraw {
    /// The initial error `q_e(0)` of seed `seed` in a group with this yaw error (`None`:
    /// the scenario's initial attitude).
    fn initial_error(self, seed: u64, yaw_error_deg: Option<f64>) -> Option<UnitQuaternion<f64>> {
        match self {
            Self::Scenario => None,
            Self::Uniform => Some(uniform_attitude(&mut stream(seed, ATTITUDE_STREAM))),
            Self::Band { min, max } => {
                let mut rng = stream(seed, ATTITUDE_STREAM);
                let angle = if max > min {
                    rng.random_range(min..=max)
                } else {
                    min
                };
                let axis = unit_vector(&mut rng);
                Some(axis_angle(&axis, angle))
            }
            Self::YawGrid => yaw_error_deg.map(|y| axis_angle(&Vector3::z(), y.to_radians())),
        }
    }
}

impl Campaign {
    /// Run `id` as a plain one-controller scenario, named `CAMPAIGN-runID`: the seed, the
    /// initial state and the setting written in, so it runs alone to the same numbers.
    pub fn scenario(&self, id: u64) -> Result<Scenario, ScenarioError> {
        let (group, seed) = self.run_key(id).ok_or_else(|| ScenarioError::Invalid {
            file: self.file.name.clone(),
            field: "run".into(),
            reason: format!("no run {id} (the campaign has {})", self.len()),
        })?;
        let g = &self.groups[group];
        let mut file = g.template.clone();
        file.name = format!("{}-run{id}", self.file.name);
        file.description = self.run_description(id, g, seed);
        file.seed = seed;
        let q_d0 = initial_attitude_setpoint(&self.base);
        if let Some(q_e) = self.attitude.initial_error(seed, g.setting.yaw_error_deg) {
            let q = q_d0.quaternion() * q_e.quaternion();
            file.initial.attitude_euler_deg = None;
            file.initial.attitude_quat_wxyz = Some([q.w, q.i, q.j, q.k]);
        }
        if let Some(norm) = g.setting.rate_norm_rad_s {
            let w = unit_vector(&mut stream(seed, RATE_STREAM)) * norm;
            file.initial.rate_rad_s = Some([w.x, w.y, w.z]);
        }
        Scenario::from_file_model(file)
    }

    /// `Run ID of campaign NAME: CONTROLLER, seed SEED, SWEPT VALUES`.
    fn run_description(&self, id: u64, g: &Group, seed: u64) -> String {
        format!(
            "Run {id} of campaign {}: {}, seed {seed}{}",
            self.file.name,
            g.controller,
            match g.describe(&self.swept) {
                d if d.is_empty() => String::new(),
                d => format!(", {d}"),
            }
        )
    }
}

/// The ChaCha8 stream `stream` of `seed`.
fn stream(seed: u64, stream: u64) -> rand_chacha::ChaCha8Rng {
    crate::model::sensors::seeded_stream(seed, stream)
}

/// A quaternion uniform on S^3: four normalized Gaussians (both signs of `eta`).
fn uniform_attitude(rng: &mut rand_chacha::ChaCha8Rng) -> UnitQuaternion<f64> {
    loop {
        let v: [f64; 4] = [
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        ];
        let q = Quaternion::new(v[0], v[1], v[2], v[3]);
        if q.norm() > 1e-6 {
            return UnitQuaternion::from_quaternion(q);
        }
    }
}

/// A unit vector uniform on the sphere: three normalized Gaussians.
fn unit_vector(rng: &mut rand_chacha::ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v: Vector3<f64> = Vector3::new(
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        );
        let n = v.norm();
        if n > 1e-6 {
            return v / n;
        }
    }
}

/// The angle of `q` as a quaternion, `2 atan2(|eps|, eta)` in `[0, 2 pi]` \[rad\]: above pi
/// when `eta < 0` (the physical rotation angle is `min(a, 2 pi - a)`).
pub fn representative_angle(q: &UnitQuaternion<f64>) -> f64 {
    2.0 * q.imag().norm().atan2(q.w)
}

/// `[cos(angle/2), sin(angle/2) axis]`: angles above pi give `eta < 0` (kept, not
/// canonicalized).
fn axis_angle(axis: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    UnitQuaternion::new_unchecked(Quaternion::new(c, s * axis.x, s * axis.y, s * axis.z))
}
