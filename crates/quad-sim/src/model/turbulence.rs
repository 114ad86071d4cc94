//! Atmospheric turbulence: the Dryden continuous model (MIL-F-8785C), sampled exactly.
//!
//! **Model.** The turbulence velocity `(u, v, w)` [m/s] along the turbulence axes (u along
//! the mean-wind heading, v horizontal to its right, w down) is three independent zero-mean
//! Gaussian processes with the one-sided power spectral densities [(m/s)^2 per rad/s], `omega`
//! [rad/s] the temporal angular frequency:
//!
//! ```text
//! Phi_u(omega) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u omega / V)^2)
//! Phi_v(omega) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v omega / V)^2) / (1 + (L_v omega / V)^2)^2
//! Phi_w(omega) = the same as Phi_v with L_w, sigma_w
//! ```
//!
//! each integrating to `sigma^2` over `omega` in `[0, inf)`. `sigma` [m/s] are the
//! intensities, `L` \[m\] the length scales, `V` [m/s] the speed of the air past the vehicle
//! (its airspeed; for a hovering vehicle, the mean wind speed): the spatial field is frozen
//! and carried past the vehicle at `V` (Taylor's hypothesis), so a length `L` becomes the
//! time scale `L / V` \[s\] and the knee of each spectrum sits near `omega = V / L`. The model
//! needs `V > 0`; it says nothing sensible about a vehicle at rest in still air.
//!
//! **Shaping filters**, driven by white noise of one-sided PSD 1 per rad/s (intensity `pi`,
//! `E[n(t) n(t + tau)] = pi delta(tau)`):
//!
//! ```text
//! H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
//! H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2
//! H_w(s) = the same as H_v with L_w, sigma_w
//! ```
//!
//! realized with `T = L / V` as `x' = (n - x) / T` (u), and the cascade
//! `x1' = (n - x1) / T`, `x2' = (x1 - x2) / T`, output `k (sqrt(3) x1 + (1 - sqrt(3)) x2)`
//! (v, w); all are strictly proper, so the output is `C x` with no feed-through, and
//! `sigma` enters only `C` (a `sigma` of 0 gives exactly 0 on that axis).
//!
//! **Low-altitude parameters** (MIL-F-8785C, valid below 1000 ft = 304.8 m), with `h` the
//! height above ground and `W20` the wind speed at 20 ft ([`TurbulenceLevel`]), lengths in ft
//! inside the formula: `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`,
//! `sigma_w = 0.1 W20`, `sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`. The model's
//! lower limit is 10 ft: `h` is clamped up to [`LOW_ALTITUDE_MIN_M`] (a vehicle at 1.5 m sees
//! the 10 ft turbulence); it is not clamped above 1000 ft, where the medium/high-altitude
//! forms (not implemented) apply. `L_w = h` is MIL-F-8785C's; MIL-HDBK-1797 states
//! `L_w = h / 2` and `L_v = L_u / 2` with the v and w spectra written in `2 L`, the same
//! spectra: the lengths here are always MIL-F-8785C's.
//!
//! **Exact discretization.** Each filter `x' = A x + B n` is discretized for the step `dt`
//! by Van Loan's method: the matrix exponential of `[[-A, B B^T pi], [0, A^T]] dt` gives the
//! transition `Phi = e^{A dt}` and the covariance `Qd` of the noise integrated over a step,
//! and `x_{k+1} = Phi x_k + chol(Qd) z_k`, `z_k` standard normal. The sequence is the
//! continuous process sampled every `dt`, with no discretization error: its PSD is the
//! continuous one folded at the Nyquist frequency `pi / dt`, which is what sampling does.
//! The states start at a draw from their stationary covariance (the solution of
//! `A P + P A^T + B B^T pi = 0`), so the statistics hold from `t = 0`.
//!
//! **Randomness.** Five standard-normal draws per step (one for u, two each for v and w, in
//! that order) from the run's RNG, five more at construction: same seed, same sequence, bit
//! for bit.

use crate::model::sensors::SimRng;
use hybrid_core::nalgebra::{DMatrix, SMatrix, SVector, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

/// One foot \[m\].
const FOOT_M: f64 = 0.3048;

/// One knot [m/s].
const KNOT_M_S: f64 = 1852.0 / 3600.0;

/// The lower limit of the low-altitude model, 10 ft \[m\]: lower altitudes are clamped to it.
pub const LOW_ALTITUDE_MIN_M: f64 = 10.0 * FOOT_M;

/// Turbulence severity: the wind speed at 20 ft, W20 (MIL-F-8785C): light 15 kt, moderate
/// 30 kt, severe 45 kt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceLevel {
    /// W20 = 15 kt.
    Light,
    /// W20 = 30 kt.
    Moderate,
    /// W20 = 45 kt.
    Severe,
}

impl TurbulenceLevel {
    /// Every level, mildest first.
    pub const ALL: [Self; 3] = [Self::Light, Self::Moderate, Self::Severe];

    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Light => "light",
            Self::Moderate => "moderate",
            Self::Severe => "severe",
        }
    }

    /// The wind speed at 20 ft, W20 [m/s].
    pub fn wind_speed_20ft_m_s(&self) -> f64 {
        let knots = match self {
            Self::Light => 15.0,
            Self::Moderate => 30.0,
            Self::Severe => 45.0,
        };
        knots * KNOT_M_S
    }
}

/// Dryden parameters in force: intensities `sigma_u, sigma_v, sigma_w` [m/s] and length
/// scales `L_u, L_v, L_w` \[m\], the airspeed `V` [m/s] that turns lengths into time (frozen
/// turbulence), and the mean wind direction (heading of the mean wind in the horizontal
/// plane, rad from north toward east, the u axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenParams {
    /// `(sigma_u, sigma_v, sigma_w)` [m/s], each `>= 0`.
    pub sigma_m_s: Vector3<f64>,
    /// `(L_u, L_v, L_w)` \[m\], each `> 0`.
    pub length_m: Vector3<f64>,
    /// `V` [m/s], `> 0`.
    pub airspeed_m_s: f64,
    /// Heading of the u axis \[rad\] from north toward east.
    pub heading_rad: f64,
}

impl DrydenParams {
    /// Low-altitude MIL-F-8785C parameters at height `altitude_m` above ground \[m\] (clamped
    /// up to [`LOW_ALTITUDE_MIN_M`], 10 ft; valid below 1000 ft) for the wind speed at 20 ft
    /// `wind_speed_20ft_m_s` [m/s], airspeed `airspeed_m_s` [m/s] and mean-wind heading
    /// `heading_rad` \[rad\]. The formulas are in the module docs.
    pub fn low_altitude(
        altitude_m: f64,
        wind_speed_20ft_m_s: f64,
        airspeed_m_s: f64,
        heading_rad: f64,
    ) -> Self {
        let h_m = altitude_m.max(LOW_ALTITUDE_MIN_M);
        let d = 0.177 + 0.000823 * (h_m / FOOT_M);
        // L_u [ft] = h [ft] / d^1.2: linear in h, so the same in metres.
        let l_uv = h_m / d.powf(1.2);
        let sigma_w = 0.1 * wind_speed_20ft_m_s;
        let sigma_uv = sigma_w / d.powf(0.4);
        Self {
            sigma_m_s: Vector3::new(sigma_uv, sigma_uv, sigma_w),
            length_m: Vector3::new(l_uv, l_uv, h_m),
            airspeed_m_s,
            heading_rad,
        }
    }

    /// The model's one-sided PSD of each axis `(Phi_u, Phi_v, Phi_w)` at angular frequency
    /// `omega_rad_s` [rad/s], in (m/s)^2 per rad/s, normalized so that its integral over
    /// `omega` from 0 to infinity is `sigma^2` (the formulas are in the module docs).
    pub fn psd(&self, omega_rad_s: f64) -> Vector3<f64> {
        let v = self.airspeed_m_s;
        let s2 = self.sigma_m_s.component_mul(&self.sigma_m_s);
        let l = &self.length_m;
        let first = |s2: f64, l: f64| {
            let x = l * omega_rad_s / v;
            s2 * (2.0 * l / (PI * v)) / (1.0 + x * x)
        };
        let second = |s2: f64, l: f64| {
            let x2 = (l * omega_rad_s / v).powi(2);
            s2 * (l / (PI * v)) * (1.0 + 3.0 * x2) / (1.0 + x2).powi(2)
        };
        Vector3::new(first(s2.x, l.x), second(s2.y, l.y), second(s2.z, l.z))
    }
}

/// White-noise intensity of the shaping filters' input: one-sided PSD 1 per rad/s.
const NOISE_INTENSITY: f64 = PI;

/// One shaping filter `x' = A x + B n`, `y = C x`, discretized exactly for one step.
#[derive(Debug, Clone)]
struct Shaping<const N: usize> {
    /// `e^{A dt}`.
    phi: SMatrix<f64, N, N>,
    /// A lower factor of the step's noise covariance `Qd`.
    noise: SMatrix<f64, N, N>,
    /// The output row `C`, as a column.
    c: SVector<f64, N>,
    /// The state.
    x: SVector<f64, N>,
}

impl<const N: usize> Shaping<N> {
    fn new(
        a: SMatrix<f64, N, N>,
        b: SVector<f64, N>,
        c: SVector<f64, N>,
        dt: f64,
        rng: &mut SimRng,
    ) -> Self {
        let a = DMatrix::from_column_slice(N, N, a.as_slice());
        let bqb = {
            let b = DMatrix::from_column_slice(N, 1, b.as_slice());
            &b * b.transpose() * NOISE_INTENSITY
        };
        let p = stationary_covariance(&a, &bqb);
        let (phi, qd) = match van_loan(&a, &bqb, dt) {
            Some(pq) => pq,
            // The block exponential overflows only for dt far beyond L/V; then the
            // stationary identity Qd = P - Phi P Phi^T, exact too, is well conditioned.
            None => {
                let phi = (&a * dt).exp();
                let qd = symmetric(&(&p - &phi * &p * phi.transpose()));
                (phi, qd)
            }
        };
        let x = to_fixed::<N>(&lower_factor(&p)) * normals::<N>(rng);
        Self {
            phi: to_fixed(&phi),
            noise: to_fixed(&lower_factor(&qd)),
            c,
            x,
        }
    }

    #[inline]
    fn step(&mut self, rng: &mut SimRng) {
        self.x = self.phi * self.x + self.noise * normals::<N>(rng);
    }

    #[inline]
    fn output(&self) -> f64 {
        self.c.dot(&self.x)
    }
}

/// `N` standard-normal draws, in index order.
#[inline]
fn normals<const N: usize>(rng: &mut SimRng) -> SVector<f64, N> {
    SVector::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal))
}

/// Van Loan: `e^{[[-A, BQB^T], [0, A^T]] dt} = [[., F12], [0, F22]]`, `Phi = F22^T`,
/// `Qd = F22^T F12`. `None` if the exponential is not finite.
fn van_loan(a: &DMatrix<f64>, bqb: &DMatrix<f64>, dt: f64) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a * dt));
    m.view_mut((0, n), (n, n)).copy_from(&(bqb * dt));
    m.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * dt));
    let e = m.exp();
    let phi = e.view((n, n), (n, n)).transpose();
    let qd = symmetric(&(&phi * e.view((0, n), (n, n))));
    phi.iter()
        .chain(qd.iter())
        .all(|v| v.is_finite())
        .then_some((phi, qd))
}

/// The stationary covariance `P` of `x' = A x + B n`: `A P + P A^T + BQB^T = 0`, solved
/// as `(I (x) A + A (x) I) vec(P) = -vec(BQB^T)`. Zero (the filter starts at rest) if the
/// system cannot be solved, which a stable `A` rules out.
fn stationary_covariance(a: &DMatrix<f64>, bqb: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let k = eye.kronecker(a) + a.kronecker(&eye);
    let rhs = DMatrix::from_column_slice(n * n, 1, (-bqb).as_slice());
    match k.lu().solve(&rhs) {
        Some(vec_p) if vec_p.iter().all(|v| v.is_finite()) => {
            symmetric(&DMatrix::from_column_slice(n, n, vec_p.as_slice()))
        }
        _ => DMatrix::zeros(n, n),
    }
}

/// `(M + M^T) / 2`.
fn symmetric(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// A lower factor `L` of a covariance, `L L^T = M`: the Cholesky factor, or (should it fail)
/// the square root of the diagonal, negative or non-finite entries taken as 0.
fn lower_factor(m: &DMatrix<f64>) -> DMatrix<f64> {
    match m.clone().cholesky() {
        Some(ch) if ch.l_dirty().iter().all(|v| v.is_finite()) => ch.l(),
        _ => DMatrix::from_diagonal(&m.diagonal().map(|v| {
            if v.is_finite() && v > 0.0 {
                v.sqrt()
            } else {
                0.0
            }
        })),
    }
}

/// A dynamic `N x N` matrix as a fixed one.
fn to_fixed<const N: usize>(m: &DMatrix<f64>) -> SMatrix<f64, N, N> {
    SMatrix::from_fn(|i, j| m[(i, j)])
}

/// The turbulence generator of one run: the three shaping filters of the module docs driven
/// by white noise, each discretized exactly for the plant step, so the sequence is the
/// continuous Dryden process sampled every step.
#[derive(Debug, Clone)]
pub struct Dryden {
    params: DrydenParams,
    u: Shaping<1>,
    v: Shaping<2>,
    w: Shaping<2>,
    /// `(cos, sin)` of the heading.
    heading_cos_sin: (f64, f64),
}

impl Dryden {
    /// Built for plant step `dt` \[s\]; the filter states start at a draw from their
    /// stationary distribution (so statistics hold from `t = 0`), drawn from `rng` (five
    /// standard-normal draws).
    pub fn new(params: DrydenParams, dt: f64, rng: &mut SimRng) -> Self {
        debug_assert!(dt > 0.0, "dt {dt}");
        debug_assert!(params.airspeed_m_s > 0.0, "V {}", params.airspeed_m_s);
        debug_assert!(
            params.length_m.iter().all(|&l| l > 0.0),
            "L {}",
            params.length_m
        );
        debug_assert!(
            params.sigma_m_s.iter().all(|&s| s >= 0.0),
            "sigma {}",
            params.sigma_m_s
        );
        let vel = params.airspeed_m_s;
        let (s, l) = (&params.sigma_m_s, &params.length_m);
        let u = {
            let t = l.x / vel;
            let k = s.x * (2.0 * l.x / (PI * vel)).sqrt();
            Shaping::new(
                SMatrix::<f64, 1, 1>::new(-1.0 / t),
                SVector::<f64, 1>::new(1.0 / t),
                SVector::<f64, 1>::new(k),
                dt,
                rng,
            )
        };
        let second = |sigma: f64, l: f64, rng: &mut SimRng| {
            let t = l / vel;
            let k = sigma * (l / (PI * vel)).sqrt();
            let r3 = 3f64.sqrt();
            Shaping::new(
                SMatrix::<f64, 2, 2>::new(-1.0 / t, 0.0, 1.0 / t, -1.0 / t),
                SVector::<f64, 2>::new(1.0 / t, 0.0),
                SVector::<f64, 2>::new(k * r3, k * (1.0 - r3)),
                dt,
                rng,
            )
        };
        let v = second(s.y, l.y, rng);
        let w = second(s.z, l.z, rng);
        Self {
            params,
            u,
            v,
            w,
            heading_cos_sin: (params.heading_rad.cos(), params.heading_rad.sin()),
        }
    }

    /// Advance one step (five standard-normal draws) and return the turbulence velocity in
    /// NED [m/s] after the step: `(u, v, w)` rotated by the heading about down
    /// (north = `u cos(psi) - v sin(psi)`, east = `u sin(psi) + v cos(psi)`, down = `w`).
    pub fn step(&mut self, rng: &mut SimRng) -> Vector3<f64> {
        self.u.step(rng);
        self.v.step(rng);
        self.w.step(rng);
        self.velocity_ned()
    }

    /// The current turbulence velocity in NED [m/s] without advancing.
    pub fn velocity_ned(&self) -> Vector3<f64> {
        let uvw = self.velocity_uvw();
        let (c, s) = self.heading_cos_sin;
        Vector3::new(c * uvw.x - s * uvw.y, s * uvw.x + c * uvw.y, uvw.z)
    }

    /// The `(u, v, w)` velocity along the turbulence axes [m/s] (u along the mean-wind
    /// heading, v horizontal to its right, w down).
    pub fn velocity_uvw(&self) -> Vector3<f64> {
        Vector3::new(self.u.output(), self.v.output(), self.w.output())
    }

    /// The parameters in force.
    pub fn params(&self) -> &DrydenParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sensors::seeded_rng;

    /// The realistic case: 1.5 m above ground (clamped to 10 ft), moderate, V = 5 m/s.
    fn low_moderate() -> DrydenParams {
        DrydenParams::low_altitude(
            1.5,
            TurbulenceLevel::Moderate.wind_speed_20ft_m_s(),
            5.0,
            30f64.to_radians(),
        )
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn levels_are_15_30_45_knots_in_m_s() {
        let w20 = TurbulenceLevel::ALL.map(|l| l.wind_speed_20ft_m_s());
        for (got, want) in w20.iter().zip([7.716_666_666_7, 15.433_333_333_3, 23.15]) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        let names = TurbulenceLevel::ALL.map(|l| l.name());
        assert_eq!(names, ["light", "moderate", "severe"]);
    }

    #[test]
    fn low_altitude_parameters_match_the_hand_computed_ones() {
        // 1.5 m is clamped to 10 ft: d = 0.177 + 0.000823 * 10 = 0.18523,
        // L_u = 3.048 / d^1.2, sigma_u = 1.54333 / d^0.4.
        let p = low_moderate();
        let want_l = [23.054_800_611_6, 23.054_800_611_6, 3.048];
        let want_s = [3.029_529_638_2, 3.029_529_638_2, 1.543_333_333_3];
        for i in 0..3 {
            assert!(close(p.length_m[i], want_l[i], 1e-9), "L {}", p.length_m);
            assert!(
                close(p.sigma_m_s[i], want_s[i], 1e-9),
                "sigma {}",
                p.sigma_m_s
            );
        }
        assert_eq!(p.airspeed_m_s, 5.0);
        // 100 m: h = 328.084 ft, d = 0.447013.
        let p = DrydenParams::low_altitude(100.0, 15.433_333_333_333_334, 5.0, 0.0);
        assert!(close(p.length_m.x, 262.794_137_166, 1e-9), "{}", p.length_m);
        assert!(close(p.length_m.z, 100.0, 1e-12), "{}", p.length_m);
        assert!(
            close(p.sigma_m_s.x, 2.129_764_712_17, 1e-9),
            "{}",
            p.sigma_m_s
        );
    }

    #[test]
    fn the_psd_integrates_to_sigma_squared() {
        for p in [
            low_moderate(),
            DrydenParams::low_altitude(200.0, 23.15, 12.0, 0.0),
        ] {
            // omega = (V / L) tan(theta) maps [0, inf) onto [0, pi/2): the midpoint rule
            // in theta has no truncated tail.
            let n = 20_000;
            let mut sum = Vector3::zeros();
            for i in 0..3 {
                let k = p.airspeed_m_s / p.length_m[i];
                for j in 0..n {
                    let th = (j as f64 + 0.5) / n as f64 * (PI / 2.0);
                    let dw = k / th.cos().powi(2) * (PI / 2.0) / n as f64;
                    sum[i] += p.psd(k * th.tan())[i] * dw;
                }
            }
            for i in 0..3 {
                let s2 = p.sigma_m_s[i].powi(2);
                assert!(close(sum[i], s2, 0.005), "axis {i}: {} vs {s2}", sum[i]);
            }
        }
    }

    /// Sample variances (and the N-E covariance) over a run of `n` steps of `dt`.
    fn moments(p: DrydenParams, dt: f64, n: usize, seed: u64) -> (Vector3<f64>, Vector3<f64>, f64) {
        let mut rng = seeded_rng(seed);
        let mut d = Dryden::new(p, dt, &mut rng);
        let (mut uvw, mut ned, mut ne) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        for _ in 0..n {
            let v = d.step(&mut rng);
            let t = d.velocity_uvw();
            uvw += t.component_mul(&t);
            ned += v.component_mul(&v);
            ne += v.x * v.y;
        }
        let n = n as f64;
        (uvw / n, ned / n, ne / n)
    }

    #[test]
    fn the_stationary_variance_is_sigma_squared() {
        // T_u = L_u / V = 4.6 s: relative standard error of the variance about
        // sqrt(2 T_u / T) = 0.5 % over T = 400 000 s.
        let p = low_moderate();
        let (uvw, _, _) = moments(p, 0.1, 4_000_000, 7);
        for i in 0..3 {
            let s2 = p.sigma_m_s[i].powi(2);
            assert!(close(uvw[i], s2, 0.03), "axis {i}: {} vs {s2}", uvw[i]);
        }
    }

    #[test]
    fn the_ned_velocity_is_uvw_rotated_by_the_heading() {
        let psi = 30f64.to_radians();
        let p = DrydenParams {
            sigma_m_s: Vector3::new(3.0, 1.0, 0.5),
            length_m: Vector3::new(10.0, 10.0, 5.0),
            airspeed_m_s: 10.0,
            heading_rad: psi,
        };
        // Exactly: the projection on the heading is u, on its right v, down is w.
        let mut rng = seeded_rng(3);
        let mut d = Dryden::new(p, 0.05, &mut rng);
        let (along, right) = (
            Vector3::new(psi.cos(), psi.sin(), 0.0),
            Vector3::new(-psi.sin(), psi.cos(), 0.0),
        );
        for _ in 0..100 {
            let (ned, uvw) = (d.step(&mut rng), d.velocity_uvw());
            assert_eq!(ned, d.velocity_ned());
            assert!((ned.dot(&along) - uvw.x).abs() < 1e-12);
            assert!((ned.dot(&right) - uvw.y).abs() < 1e-12);
            assert_eq!(ned.z, uvw.z);
        }
        // Statistically: var along the heading sigma_u^2, var north
        // cos^2 sigma_u^2 + sin^2 sigma_v^2 = 7, east 3, cov(N, E) = sin cos (9 - 1).
        let (uvw, ned, ne) = moments(p, 0.05, 1_000_000, 11);
        for (got, want) in [
            (uvw.x, 9.0),
            (uvw.y, 1.0),
            (uvw.z, 0.25),
            (ned.x, 7.0),
            (ned.y, 3.0),
            (ned.z, 0.25),
            (ne, psi.sin() * psi.cos() * 8.0),
        ] {
            assert!(close(got, want, 0.04), "{got} vs {want}");
        }
    }

    #[test]
    fn same_seed_same_sequence_five_draws_a_step_and_zero_sigma_gives_zero() {
        let mut p = low_moderate();
        p.sigma_m_s.z = 0.0;
        let (mut r1, mut r2) = (seeded_rng(42), seeded_rng(42));
        let (mut d1, mut d2) = (Dryden::new(p, 0.01, &mut r1), Dryden::new(p, 0.01, &mut r2));
        let steps = 1000;
        for _ in 0..steps {
            let (a, b) = (d1.step(&mut r1), d2.step(&mut r2));
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
            assert_eq!(a.z, 0.0);
            assert!(a.iter().all(|v| v.is_finite()));
        }
        // The stream consumed is 5 normals at construction and 5 per step.
        let mut r3 = seeded_rng(42);
        for _ in 0..5 * (steps + 1) {
            let _: f64 = r3.sample(StandardNormal);
        }
        assert_eq!(r1.random::<u64>(), r3.random::<u64>());
    }

    #[test]
    fn the_discretization_is_exact_for_any_step() {
        // First order (u), r = dt / T: Phi = e^{-r}, Qd = P (1 - e^{-2r}), P = pi / (2 T).
        // The cascade (w): Phi = e^{-r} [[1, 0], [r, 1]], P = (pi / (2 T)) [[1, 1/2], [1/2, 1/2]],
        // Qd = P - Phi P Phi^T = (pi / (2 T)) [[1 - e, 1/2 - e (r + 1/2)],
        // [., 1/2 - e (r^2 + r + 1/2)]], e = e^{-2r} (written with expm1: no cancellation).
        // dt = 1e4 is far beyond L/V: the block exponential overflows and the fallback runs.
        let p = low_moderate();
        for dt in [1e-4, 0.01, 1.0, 50.0, 1e4] {
            let d = Dryden::new(p, dt, &mut seeded_rng(1));
            let t = p.length_m.x / p.airspeed_m_s;
            let (r, p11) = (dt / t, PI / (2.0 * t));
            let phi = (-r).exp();
            assert!(close(d.u.phi[(0, 0)], phi, 1e-10), "dt {dt}: {}", d.u.phi);
            let qd = -p11 * (-2.0 * r).exp_m1();
            let got = d.u.noise[(0, 0)].powi(2);
            assert!(close(got, qd, 1e-8), "dt {dt}: {got} vs {qd}");

            let t = p.length_m.z / p.airspeed_m_s;
            let (r, p11) = (dt / t, PI / (2.0 * t));
            let e = (-r).exp();
            let phi = SMatrix::<f64, 2, 2>::new(e, 0.0, r * e, e);
            let em = (-2.0 * r).exp_m1();
            let q12 = -r - em * (r + 0.5);
            let q22 = -(r * r + r) - em * (r * r + r + 0.5);
            let qd = SMatrix::<f64, 2, 2>::new(-em, q12, q12, q22) * p11;
            let got = d.w.noise * d.w.noise.transpose();
            for i in 0..4 {
                let tol = 1e-12 * phi.amax();
                assert!(
                    (d.w.phi[i] - phi[i]).abs() <= tol,
                    "dt {dt}: {} vs {phi}",
                    d.w.phi
                );
                assert!(close(got[i], qd[i], 1e-6), "dt {dt}: {got} vs {qd}");
            }
        }
        let mut rng = seeded_rng(2);
        let mut d = Dryden::new(p, 1e4, &mut rng);
        assert!(d.step(&mut rng).iter().all(|v| v.is_finite()));
    }
}
