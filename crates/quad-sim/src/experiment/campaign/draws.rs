//! The per-seed draws: the initial attitude and rate of each run, and run `id` as a plain
//! scenario.

use super::{ATTITUDE_STREAM, Campaign, RATE_STREAM};
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::engine::initial_attitude_setpoint;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

/// How the initial attitude is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum AttitudeDraw {
    Scenario,
    Uniform,
    Band { min: f64, max: f64 },
    YawGrid,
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
        file.description = format!(
            "Run {id} of campaign {}: {}, seed {seed}{}",
            self.file.name,
            g.controller,
            match g.describe(&self.axes) {
                d if d.is_empty() => String::new(),
                d => format!(", {d}"),
            }
        );
        file.seed = seed;
        let q_d0 = initial_attitude_setpoint(&self.base);
        let q_e0 = match self.attitude {
            AttitudeDraw::Scenario => None,
            AttitudeDraw::Uniform => {
                let mut rng = stream(seed, ATTITUDE_STREAM);
                Some(loop {
                    let v: [f64; 4] = [
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                    ];
                    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
                    if q.norm() > 1e-6 {
                        break UnitQuaternion::from_quaternion(q);
                    }
                })
            }
            AttitudeDraw::Band { min, max } => {
                let mut rng = stream(seed, ATTITUDE_STREAM);
                let angle = if max > min {
                    rng.random_range(min..=max)
                } else {
                    min
                };
                let axis = unit_vector(&mut rng);
                Some(axis_angle(&axis, angle))
            }
            AttitudeDraw::YawGrid => g
                .setting
                .yaw_error_deg
                .map(|y| axis_angle(&Vector3::z(), y.to_radians())),
        };
        if let Some(q_e) = q_e0 {
            let q = q_d0.quaternion() * q_e.quaternion();
            file.initial.attitude_euler_deg = None;
            file.initial.attitude_quat_wxyz = Some([q.w, q.i, q.j, q.k]);
        }
        if let Some(norm) = g.setting.rate_norm_rad_s {
            let mut rng = stream(seed, RATE_STREAM);
            let w = unit_vector(&mut rng) * norm;
            file.initial.rate_rad_s = Some([w.x, w.y, w.z]);
        }
        Scenario::from_file_model(file)
    }
}

fn stream(seed: u64, stream: u64) -> rand_chacha::ChaCha8Rng {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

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
