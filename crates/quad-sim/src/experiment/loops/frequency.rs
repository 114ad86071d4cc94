//! The frequency domain: a broken loop's frequency response on a log grid up to its Nyquist
//! frequency, and its margins (see the module docs).

use super::{Bode, LoopAnalysis, LoopKind, Margins};
use hybrid_core::nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::PI;

/// `L(e^{j omega T}) = -C (zI - Phi)^-1 Gamma`.
pub(super) struct Loop {
    phi: DMatrix<Complex<f64>>,
    gamma: DVector<Complex<f64>>,
    c: DVector<Complex<f64>>,
    period: f64,
}

impl Loop {
    pub(super) fn new(
        phi: &DMatrix<f64>,
        gamma: &DVector<f64>,
        c: &DVector<f64>,
        period: f64,
    ) -> Self {
        let cx = |v: f64| Complex::new(v, 0.0);
        Self {
            phi: phi.map(cx),
            gamma: gamma.map(cx),
            c: c.map(cx),
            period,
        }
    }

    fn at(&self, omega: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, omega * self.period);
        let n = self.phi.nrows();
        let m = DMatrix::<Complex<f64>>::identity(n, n) * z - &self.phi;
        match m.lu().solve(&self.gamma) {
            Some(v) => -self.c.dot(&v),
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }

    fn nyquist(&self) -> f64 {
        PI / self.period
    }
}

/// Bisection on `f` over `[lo, hi]` where `f(lo)`, `f(hi)` differ in sign (log frequency).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// Lowest frequency of the grids [rad/s].
pub const BODE_MIN_RAD_S: f64 = 0.01;
/// Points of the Bode grids.
pub const BODE_POINTS: usize = 1200;

pub(super) fn wrap180(deg: f64) -> f64 {
    let mut d = (deg + 180.0).rem_euclid(360.0) - 180.0;
    if d <= -180.0 {
        d += 360.0;
    }
    d
}

pub(super) fn analyse_loop(
    lp: &Loop,
    kind: LoopKind,
    rate_period: f64,
    unstable: usize,
) -> LoopAnalysis {
    let hi = lp.nyquist() * (1.0 - 1e-6);
    let lo = BODE_MIN_RAD_S.min(hi / 10.0);
    let grid: Vec<f64> = (0..BODE_POINTS)
        .map(|i| lo * (hi / lo).powf(i as f64 / (BODE_POINTS - 1) as f64))
        .collect();
    let values: Vec<Complex<f64>> = grid.iter().map(|&w| lp.at(w)).collect();
    let mut phase = Vec::with_capacity(values.len());
    let mut prev: Option<f64> = None;
    for v in &values {
        let mut p = v.arg().to_degrees();
        if let Some(q) = prev {
            p += 360.0 * ((q - p) / 360.0).round();
        }
        phase.push(p);
        prev = Some(p);
    }
    let bode = Bode {
        frequency_rad_s: grid.clone(),
        magnitude_db: values.iter().map(|v| 20.0 * v.norm().log10()).collect(),
        phase_deg: phase,
    };
    // gain crossovers
    let log_mag = |w: f64| lp.at(w).norm().ln();
    let mut crossings = Vec::new();
    for i in 1..grid.len() {
        let (a, b) = (values[i - 1].norm().ln(), values[i].norm().ln());
        if a.is_finite() && b.is_finite() && (a > 0.0) != (b > 0.0) {
            let wc = bisect(log_mag, grid[i - 1], grid[i]);
            let pm = wrap180(lp.at(wc).arg().to_degrees() + 180.0);
            crossings.push((wc, pm));
        }
    }
    let best = crossings.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
    let delay = crossings
        .iter()
        .map(|&(wc, pm)| pm.max(0.0).to_radians() / wc)
        .min_by(f64::total_cmp);
    // phase crossovers (L real and negative), the Nyquist frequency included
    let im = |w: f64| lp.at(w).im;
    let mut gms = Vec::new();
    for i in 1..grid.len() {
        let (a, b) = (values[i - 1].im, values[i].im);
        if (a > 0.0) != (b > 0.0) && a.is_finite() && b.is_finite() {
            let wp = bisect(im, grid[i - 1], grid[i]);
            let v = lp.at(wp);
            if v.re < 0.0 {
                gms.push((wp, -20.0 * v.norm().log10()));
            }
        }
    }
    let at_nyquist = lp.at(lp.nyquist());
    if at_nyquist.re < 0.0 {
        gms.push((lp.nyquist(), -20.0 * at_nyquist.norm().log10()));
    }
    let gm = gms
        .iter()
        .copied()
        .filter(|g| g.1 > 0.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .or_else(|| {
            gms.iter()
                .copied()
                .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        });
    LoopAnalysis {
        kind,
        sample_period_s: lp.period,
        margins: Margins {
            crossover_rad_s: best.map(|b| b.0),
            phase_margin_deg: best.map(|b| b.1),
            gain_margin_db: gm.map(|g| g.1),
            gain_margin_frequency_rad_s: gm.map(|g| g.0),
            delay_margin_s: delay,
            delay_margin_rate_samples: delay.map(|d| d / rate_period),
        },
        open_loop_unstable_poles: unstable,
        bode,
    }
}
