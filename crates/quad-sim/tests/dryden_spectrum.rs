//! The Dryden generator's spectrum is the model's: over a long seeded run, the one-sided PSD
//! of each turbulence axis estimated by Welch's method (Hann window, 50 % overlap) matches
//! `DrydenParams::psd` within 10 %, band by band, from well below the knee `V / L` to a
//! quarter of the Nyquist frequency.
//!
//! The discretization is exact, so the sampled sequence's PSD is the continuous one folded
//! at Nyquist (`sum_k Phi(|omega + k omega_s|)`, `omega_s = 2 pi / dt`): the estimate is
//! compared with that (in the top band, up to a quarter of Nyquist, the folded `1/omega^2`
//! tails add about 2 %); the unfolded ratio is printed too. A model with the length scales 25 %
//! off must fail the same comparison (the test can fail).

use quad_sim::hybrid_core::nalgebra::Vector3;
use quad_sim::model::sensors::seeded_rng;
use quad_sim::model::turbulence::{Dryden, DrydenParams, TurbulenceLevel};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// Step [s]: Nyquist 157 rad/s, a quarter of it 24 times the w knee (1.64 rad/s). The
/// discretization is exact, so the step changes nothing but the band covered.
const DT: f64 = 0.02;
/// Welch segment [samples]: 655 s, bins of 0.0096 rad/s, 1/23 of the u and v knee
/// (0.217 rad/s).
const SEGMENT: usize = 1 << 15;
/// Run length [steps]: 200 000 s, about 610 segments with the overlap (the lowest u and v
/// bands then have a relative standard error of about 2.5 %).
const STEPS: usize = 10_000_000;
/// Bands per axis, log-spaced from knee / 8 to Nyquist / 4.
const BANDS: usize = 6;
/// Tolerance on each band's ratio.
const TOLERANCE: f64 = 0.10;

/// Welch's averaged periodogram, streaming, three axes.
struct Welch {
    window: Vec<f64>,
    buf: [Vec<f64>; 3],
    acc: [Vec<f64>; 3],
    segments: usize,
    fft: Arc<dyn Fft<f64>>,
    work: Vec<Complex<f64>>,
}

impl Welch {
    fn new(m: usize) -> Self {
        // Periodic Hann.
        let window = (0..m)
            .map(|n| 0.5 - 0.5 * (2.0 * PI * n as f64 / m as f64).cos())
            .collect();
        Self {
            window,
            buf: std::array::from_fn(|_| Vec::with_capacity(m)),
            acc: std::array::from_fn(|_| vec![0.0; m / 2 + 1]),
            segments: 0,
            fft: FftPlanner::new().plan_fft_forward(m),
            work: vec![Complex::new(0.0, 0.0); m],
        }
    }

    fn push(&mut self, x: Vector3<f64>) {
        let m = self.window.len();
        for (b, v) in self.buf.iter_mut().zip(x.iter()) {
            b.push(*v);
        }
        if self.buf[0].len() == m {
            for (b, acc) in self.buf.iter_mut().zip(self.acc.iter_mut()) {
                for ((c, x), w) in self.work.iter_mut().zip(b.iter()).zip(&self.window) {
                    *c = Complex::new(x * w, 0.0);
                }
                self.fft.process(&mut self.work);
                for (a, c) in acc.iter_mut().zip(&self.work) {
                    *a += c.norm_sqr();
                }
                b.drain(..m / 2);
            }
            self.segments += 1;
        }
    }

    /// One-sided PSD [(m/s)^2 per rad/s] at bins `omega_k = k 2 pi / (m dt)`, `k` in
    /// `0..=m/2` (bins 0 and m/2 are not doubled, and unused): `|X_k|^2` of the windowed
    /// segment times `dt / (pi sum w^2)` (2 for one-sided, `dt / sum w^2` the window's power
    /// correction to a PSD per Hz, `1 / (2 pi)` per rad/s).
    fn psd(&self, dt: f64) -> [Vec<f64>; 3] {
        let w2: f64 = self.window.iter().map(|w| w * w).sum();
        let scale = dt / (PI * w2 * self.segments as f64);
        self.acc
            .clone()
            .map(|a| a.into_iter().map(|v| v * scale).collect())
    }
}

/// The model's PSD of axis `i`, folded at the sampling rate (`sum_k Phi(|omega + k omega_s|)`),
/// the tail beyond `K` folds taken as the `C / omega^2` asymptote.
fn folded_psd(p: &DrydenParams, i: usize, omega: f64, dt: f64) -> f64 {
    const K: i32 = 200;
    let ws = 2.0 * PI / dt;
    let mut sum: f64 = (-K..=K)
        .map(|k| p.psd((omega + k as f64 * ws).abs())[i])
        .sum();
    // lim omega^2 Phi: 2 sigma^2 V / (pi L) first order, 3 sigma^2 V / (pi L) second.
    let c = if i == 0 { 2.0 } else { 3.0 } * p.sigma_m_s[i].powi(2) * p.airspeed_m_s
        / (PI * p.length_m[i]);
    sum += 2.0 * c / (ws * ws * (K as f64 + 0.5));
    sum
}

/// `(lo, hi, estimate / folded model, estimate / unfolded model)` of each band of axis `i`
/// against the model `p`.
fn band_ratios(est: &[f64], p: &DrydenParams, i: usize) -> Vec<(f64, f64, f64, f64)> {
    let dw = 2.0 * PI / (SEGMENT as f64 * DT);
    let knee = p.airspeed_m_s / p.length_m[i];
    let (lo, hi) = (knee / 8.0, PI / DT / 4.0);
    (0..BANDS)
        .map(|b| {
            let edge = |b: usize| lo * (hi / lo).powf(b as f64 / BANDS as f64);
            let (k0, k1) = (
                (edge(b) / dw).ceil() as usize,
                (edge(b + 1) / dw).ceil() as usize,
            );
            let (mut e, mut f, mut u) = (0.0, 0.0, 0.0);
            for (k, est_k) in est.iter().enumerate().take(k1).skip(k0) {
                let w = k as f64 * dw;
                e += est_k;
                f += folded_psd(p, i, w, DT);
                u += p.psd(w)[i];
            }
            (k0 as f64 * dw, k1 as f64 * dw, e / f, e / u)
        })
        .collect()
}

#[test]
fn welch_psd_of_the_generated_turbulence_matches_the_dryden_psd() {
    let start = std::time::Instant::now();
    let p = DrydenParams::low_altitude(
        1.5,
        TurbulenceLevel::Moderate.wind_speed_20ft_m_s(),
        5.0,
        30f64.to_radians(),
    );
    let mut rng = seeded_rng(2024);
    let mut dryden = Dryden::new(p, DT, &mut rng);
    let mut welch = Welch::new(SEGMENT);
    let mut var = Vector3::zeros();
    for _ in 0..STEPS {
        dryden.step(&mut rng);
        let uvw = dryden.velocity_uvw();
        var += uvw.component_mul(&uvw);
        welch.push(uvw);
    }
    let est = welch.psd(DT);
    println!(
        "{STEPS} steps of {DT} s, {} segments of {SEGMENT}, sigma {:.4?} m/s, L {:.4?} m, V {} m/s",
        welch.segments,
        p.sigma_m_s.as_slice(),
        p.length_m.as_slice(),
        p.airspeed_m_s
    );
    let mut worst: f64 = 0.0;
    for (i, axis) in ["u", "v", "w"].iter().enumerate() {
        println!(
            "{axis}: variance / sigma^2 = {:.4}, knee V/L = {:.4} rad/s",
            var[i] / STEPS as f64 / p.sigma_m_s[i].powi(2),
            p.airspeed_m_s / p.length_m[i]
        );
        for (lo, hi, folded, unfolded) in band_ratios(&est[i], &p, i) {
            println!(
                "  [{lo:8.4}, {hi:8.4}) rad/s: estimate/model {folded:.4} (unfolded {unfolded:.4})"
            );
            worst = worst.max((folded - 1.0).abs());
        }
    }
    // The same estimate against a model with the lengths 25 % off must fail somewhere.
    let mut wrong = p;
    wrong.length_m *= 1.25;
    let wrong_worst = (0..3)
        .flat_map(|i| band_ratios(&est[i], &wrong, i))
        .map(|(_, _, r, _)| (r - 1.0).abs())
        .fold(0.0, f64::max);
    println!(
        "worst |ratio - 1| {worst:.4}; with L 25 % off {wrong_worst:.4}; {:.2} s",
        start.elapsed().as_secs_f64()
    );
    assert!(worst <= TOLERANCE, "a band is off by {worst:.4}");
    assert!(
        wrong_worst > TOLERANCE,
        "the comparison cannot tell L from 1.25 L"
    );
}
