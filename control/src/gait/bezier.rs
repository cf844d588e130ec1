//! Bézier polynomials of degree M = 6 for the virtual constraints, thesis (3.30)–(3.32),
//! book (6.8). `b(s) = sum_k alpha_k C(M, k) s^k (1 - s)^(M - k)`, `s in [0, 1]`.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// Degree of the thesis' polynomials.
pub const DEGREE: usize = 6;

/// Coefficients: rows q1..q4, columns alpha_0..alpha_6 (thesis Table 3.1).
pub type Alpha = SMatrix<f64, 4, 7>;

/// Value and first two derivatives of the four polynomials at one `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BezierEval {
    pub value: SVector<f64, 4>,
    /// d/ds
    pub d1: SVector<f64, 4>,
    /// d²/ds²
    pub d2: SVector<f64, 4>,
}

/// Binomial coefficients C(n, k) for n <= 6.
const BINOMIAL: [[f64; 7]; 7] = [
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 3.0, 3.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 4.0, 6.0, 4.0, 1.0, 0.0, 0.0],
    [1.0, 5.0, 10.0, 10.0, 5.0, 1.0, 0.0],
    [1.0, 6.0, 15.0, 20.0, 15.0, 6.0, 1.0],
];

/// Bernstein basis of degree `n = N1 - 1` at `s`, `B_k = C(n, k) s^k (1 - s)^(n - k)`, from
/// the powers of `s` and `1 - s`.
fn bernstein<const N1: usize>(sp: &[f64; 7], tp: &[f64; 7]) -> [f64; N1] {
    let n = N1 - 1;
    std::array::from_fn(|k| BINOMIAL[n][k] * sp[k] * tp[n - k])
}

/// Evaluates `b(s)`, `b'(s)`, `b''(s)` (thesis 3.30; derivative rules of 3.32 in general form).
pub fn evaluate(alpha: &Alpha, s: f64) -> BezierEval {
    let m = DEGREE as f64;
    let mut sp = [1.0; 7];
    let mut tp = [1.0; 7];
    for k in 1..7 {
        sp[k] = sp[k - 1] * s;
        tp[k] = tp[k - 1] * (1.0 - s);
    }
    let b6 = bernstein::<7>(&sp, &tp);
    let b5 = bernstein::<6>(&sp, &tp);
    let b4 = bernstein::<5>(&sp, &tp);
    let mut value = SVector::<f64, 4>::zeros();
    let mut d1 = SVector::<f64, 4>::zeros();
    let mut d2 = SVector::<f64, 4>::zeros();
    for (k, b) in b6.iter().enumerate() {
        value += alpha.column(k) * *b;
    }
    for (k, b) in b5.iter().enumerate() {
        d1 += (alpha.column(k + 1) - alpha.column(k)) * (m * b);
    }
    for (k, b) in b4.iter().enumerate() {
        d2 += (alpha.column(k + 2) - alpha.column(k + 1) * 2.0 + alpha.column(k))
            * (m * (m - 1.0) * b);
    }
    BezierEval { value, d1, d2 }
}

/// The Bernstein basis of degree `n` at `s`: `C(n, k) s^k (1 - s)^(n - k)`, `k = 0..=n`.
pub fn basis(n: usize, s: f64) -> Vec<f64> {
    let mut b = vec![0.0; n + 1];
    let mut c = 1.0;
    for (k, bk) in b.iter_mut().enumerate() {
        *bk = c * s.powi(k as i32) * (1.0 - s).powi((n - k) as i32);
        c = c * (n - k) as f64 / (k + 1) as f64;
    }
    b
}

/// A Bézier curve of any degree and number of rows (book (10.92), (10.98)): each row of
/// `coefficients` is one polynomial's `alpha_0 .. alpha_M`. Returns `b(s)`, `b'(s)`, `b''(s)`.
pub fn curve(coefficients: &DMatrix<f64>, s: f64) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let (rows, cols) = coefficients.shape();
    let m = cols - 1;
    let basis = |n: usize| basis(n, s);
    let mut value = DVector::zeros(rows);
    let mut d1 = DVector::zeros(rows);
    let mut d2 = DVector::zeros(rows);
    let a = |k: usize| coefficients.column(k);
    for (k, b) in basis(m).iter().enumerate() {
        value += a(k) * *b;
    }
    let mf = m as f64;
    if m >= 1 {
        for (k, b) in basis(m - 1).iter().enumerate() {
            d1 += (a(k + 1) - a(k)) * (mf * b);
        }
    }
    if m >= 2 {
        for (k, b) in basis(m - 2).iter().enumerate() {
            d2 += (a(k + 2) - a(k + 1) * 2.0 + a(k)) * (mf * (mf - 1.0) * b);
        }
    }
    (value, d1, d2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alpha() -> Alpha {
        Alpha::from_fn(|i, k| ((i + 1) as f64 * 0.7 + k as f64 * 0.3).sin())
    }

    /// thesis (3.31)–(3.32): endpoint values and slopes are set by the end coefficients.
    #[test]
    fn endpoint_properties() {
        let a = alpha();
        let m = DEGREE as f64;
        let e0 = evaluate(&a, 0.0);
        let e1 = evaluate(&a, 1.0);
        assert!((e0.value - a.column(0)).norm() < 1e-14);
        assert!((e1.value - a.column(6)).norm() < 1e-14);
        assert!((e0.d1 - (a.column(1) - a.column(0)) * m).norm() < 1e-13);
        assert!((e1.d1 - (a.column(6) - a.column(5)) * m).norm() < 1e-13);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let a = alpha();
        for s in [0.1, 0.37, 0.8] {
            let h = 1e-5;
            let (p, m0, c) = (evaluate(&a, s + h), evaluate(&a, s - h), evaluate(&a, s));
            assert!(((p.value - m0.value) / (2.0 * h) - c.d1).norm() < 1e-8);
            assert!(((p.d1 - m0.d1) / (2.0 * h) - c.d2).norm() < 1e-7);
        }
    }

    /// The general curve is the thesis' degree-6 polynomial where both apply.
    #[test]
    fn the_general_curve_is_the_degree_six_one() {
        let a = alpha();
        let d = DMatrix::from_fn(4, 7, |i, k| a[(i, k)]);
        for s in [0.0, 0.13, 0.5, 0.91, 1.0] {
            let e = evaluate(&a, s);
            let (v, d1, d2) = curve(&d, s);
            for i in 0..4 {
                assert!((v[i] - e.value[i]).abs() < 1e-14);
                assert!((d1[i] - e.d1[i]).abs() < 1e-12);
                assert!((d2[i] - e.d2[i]).abs() < 1e-11);
            }
        }
    }
}
