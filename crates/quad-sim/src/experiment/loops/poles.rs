//! Eigenvalues (bounded real Schur form) and the closed-loop poles they give.

use super::Pole;
use hybrid_core::nalgebra::{Complex, DMatrix, DVector, Schur};

/// The eigenvalues of `m` (nalgebra's real Schur form, its iteration bounded).
///
/// nalgebra's unbounded `complex_eigenvalues()` ran for minutes on a lifted matrix of the
/// identified plant (see the module docs); when the bounded iteration does not converge,
/// the same decomposition is run on `P^-1 m P` with a fixed well-conditioned `P` (a
/// similarity: the eigenvalues are the same); if that fails too the eigenvalues are NaN,
/// which [`Pole::is_unstable`] reports as unstable (undecided is not stable).
pub(super) fn eigenvalues(m: &DMatrix<f64>) -> DVector<Complex<f64>> {
    let n = m.nrows();
    let limit = 1000 * n.max(1);
    if let Some(schur) = Schur::try_new(m.clone(), f64::EPSILON, limit) {
        return schur.complex_eigenvalues();
    }
    // P = I + 0.5 N, N a fixed pseudo-random matrix with entries in [-1/n, 1/n]
    let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let p = DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.5 * next() / n as f64);
    let similar = p
        .clone()
        .try_inverse()
        .map(|p_inv| p_inv * m * &p)
        .unwrap_or_else(|| m.clone());
    match Schur::try_new(similar, f64::EPSILON, 100 * limit) {
        Some(schur) => schur.complex_eigenvalues(),
        None => DVector::from_element(n, Complex::new(f64::NAN, f64::NAN)),
    }
}

pub(super) fn eigen_poles(m: &DMatrix<f64>, period: f64) -> Vec<Pole> {
    let mut poles: Vec<Pole> = eigenvalues(m)
        .iter()
        .filter(|z| z.norm().is_nan() || z.norm() > 1e-9)
        .map(|&z| Pole::new(z, period))
        .collect();
    poles.sort_by(|a, b| {
        a.natural_frequency_rad_s
            .total_cmp(&b.natural_frequency_rad_s)
            .then(a.s.im.total_cmp(&b.s.im))
    });
    poles
}

pub(super) fn unstable_count(m: &DMatrix<f64>) -> usize {
    eigenvalues(m)
        .iter()
        .filter(|z| z.norm() > 1.0 + 1e-7)
        .count()
}
