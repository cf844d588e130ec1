//! The stance mass matrix's factorisation, four times per 1 kHz tick in RK4: a fixed-size 5x5
//! `L D Lᵀ` (Golub & Van Loan, algorithm 4.1.2).
//!
//! Why not nalgebra's `Cholesky`, which the rest of the crate uses: for a 5x5 matrix its generic
//! column loops and its square roots put about 50 ns on the factorisation and 45 ns on each
//! solve here (perf, a sweep of 441 runs), half of a forward-dynamics call. This unrolled,
//! square-root free version took the forward-dynamics row of `walker bench` from 208 to 144 ns,
//! and a disturbance campaign of millions of runs spends its time there. It agrees with
//! nalgebra to rounding (tested below).

use crate::state::Mat5;
use nalgebra::SVector;

type Vec5 = SVector<f64, 5>;

/// `A = L D Lᵀ` (unit lower-triangular `L`, diagonal `D > 0`) of a symmetric positive-definite
/// 5x5 matrix; its lower triangle is read. Square-root free: the factorisation is a chain of
/// dependent operations, and a square root on it costs more than the division it replaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cholesky5 {
    /// Row-major strict lower triangle of `L`.
    l: [[f64; 5]; 5],
    /// `1 / D_ii`.
    inv_d: [f64; 5],
}

impl Cholesky5 {
    /// Factors `a`; `None` unless it is (numerically) positive definite.
    pub fn new(a: &Mat5) -> Option<Cholesky5> {
        let mut l = [[0.0; 5]; 5];
        let mut d = [0.0; 5];
        let mut inv_d = [0.0; 5];
        for j in 0..5 {
            // w_k = L_jk D_k
            let mut w = [0.0; 5];
            let mut dj = a[(j, j)];
            for k in 0..j {
                w[k] = l[j][k] * d[k];
                dj -= l[j][k] * w[k];
            }
            if dj.is_nan() || dj <= 0.0 {
                return None;
            }
            d[j] = dj;
            inv_d[j] = 1.0 / dj;
            for i in j + 1..5 {
                let mut s = a[(i, j)];
                for k in 0..j {
                    s -= l[i][k] * w[k];
                }
                l[i][j] = s * inv_d[j];
            }
        }
        Some(Cholesky5 { l, inv_d })
    }

    /// `A^-1 b`: forward substitution with `L`, the diagonal, back substitution with `Lᵀ`.
    pub fn solve(&self, b: &Vec5) -> Vec5 {
        let l = &self.l;
        let mut y = [0.0; 5];
        for i in 0..5 {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s;
        }
        let mut x = [0.0; 5];
        for i in (0..5).rev() {
            let mut s = y[i] * self.inv_d[i];
            for k in i + 1..5 {
                s -= l[k][i] * x[k];
            }
            x[i] = s;
        }
        Vec5::from(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_matrix(rng: &mut rand_chacha::ChaCha8Rng) -> Mat5 {
        Mat5::from_fn(|_, _| rng.random_range(-1.0..1.0))
    }

    fn close(a: &Vec5, b: &Vec5) -> f64 {
        (a - b).norm() / b.norm().max(1e-300)
    }

    /// Against nalgebra on 1000 random SPD matrices of condition up to ~1e6 (`A = R Rᵀ + εI`).
    #[test]
    fn cholesky_agrees_with_nalgebra() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in 0..1000 {
            let r = random_matrix(&mut rng);
            let eps = 10f64.powi(-(n % 7));
            let a = r * r.transpose() + Mat5::identity() * eps;
            let b = Vec5::from_fn(|_, _| rng.random_range(-10.0..10.0));
            let ours = Cholesky5::new(&a).expect("SPD").solve(&b);
            let theirs = a.cholesky().expect("SPD").solve(&b);
            assert!(close(&ours, &theirs) < 1e-9, "{n}: {ours} vs {theirs}");
            assert!((a * ours - b).norm() < 1e-9 * b.norm() / eps);
        }
    }

    #[test]
    fn cholesky_refuses_what_is_not_positive_definite() {
        assert!(Cholesky5::new(&-Mat5::identity()).is_none());
        assert!(Cholesky5::new(&Mat5::zeros()).is_none());
        let mut a = Mat5::identity();
        a[(3, 3)] = f64::NAN;
        assert!(Cholesky5::new(&a).is_none());
        // Indefinite: eigenvalues 3 and -1 in the leading 2x2.
        a = Mat5::identity();
        a[(0, 1)] = 2.0;
        a[(1, 0)] = 2.0;
        assert!(Cholesky5::new(&a).is_none());
    }
}
