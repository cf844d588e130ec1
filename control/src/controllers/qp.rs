//! The quadratic programs of the predictive controllers, thesis (4.11):
//! `min 1/2 U^T H U + g^T U` subject to `lower <= U <= upper` and, optionally, `A U <= b`.
//!
//! Two solvers. [`solve_box`] is a primal active-set method for the box-only problem (Nocedal &
//! Wright, *Numerical Optimization*, §16.5, specialised to bounds): with a strictly convex `H`
//! it terminates at the exact minimiser in finitely many steps, and a warm start from the
//! previous tick's solution usually needs one or two Newton solves on the free variables.
//! [`solve_clarabel`] hands the general problem (bounds and rows) to Clarabel's interior-point
//! method; the tests check the two against each other.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

/// One QP in the form above. `H` must be symmetric positive definite.
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    pub h: DMatrix<f64>,
    pub g: DVector<f64>,
    pub lower: DVector<f64>,
    pub upper: DVector<f64>,
    /// General inequality rows `A U <= b`, if any.
    pub rows: Option<(DMatrix<f64>, DVector<f64>)>,
}

/// Why a QP has no usable solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    #[error("the QP data is not finite")]
    NotFinite,
    #[error("the QP Hessian is not positive definite")]
    NotConvex,
    #[error("the bounds are empty (a lower bound above its upper bound)")]
    EmptyBox,
    #[error("the active-set method did not converge in {0} iterations")]
    MaxIterations(usize),
    #[error("Clarabel: {0}")]
    Clarabel(String),
    #[error("the box solver does not take general constraint rows")]
    HasRows,
}

/// A solution and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    pub u: DVector<f64>,
    /// Active-set changes, or interior-point iterations.
    pub iterations: usize,
}

impl Qp {
    /// The objective at `u`.
    pub fn objective(&self, u: &DVector<f64>) -> f64 {
        0.5 * u.dot(&(&self.h * u)) + self.g.dot(u)
    }

    fn check(&self) -> Result<(), QpError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(self.h.as_slice()) && finite(self.g.as_slice()))
            || self
                .lower
                .iter()
                .chain(self.upper.iter())
                .any(|v| v.is_nan())
        {
            return Err(QpError::NotFinite);
        }
        if self.lower.iter().zip(self.upper.iter()).any(|(l, u)| l > u) {
            return Err(QpError::EmptyBox);
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Bound {
    Free,
    Lower,
    Upper,
}

/// Solves the box-constrained QP by the primal active-set method, starting from `start`
/// projected onto the box (any vector; the previous solution makes it fast).
///
/// Each iteration solves the Newton system on the free variables with the others fixed at
/// their bounds. A step that would leave the box stops at the first bound it meets, which
/// joins the working set; at a stationary point, a bound whose multiplier has the wrong sign
/// (the gradient pulls the variable into the box) leaves it. Terminates when every multiplier
/// has the right sign: that point satisfies the KKT conditions, so it is the minimiser.
pub fn solve_box(qp: &Qp, start: &DVector<f64>) -> Result<QpSolution, QpError> {
    qp.check()?;
    if qp.rows.is_some() {
        return Err(QpError::HasRows);
    }
    let n = qp.g.len();
    let max_iterations = 10 * n + 20;
    let mut x = DVector::from_fn(n, |i, _| {
        let s = if start[i].is_finite() { start[i] } else { 0.0 };
        s.clamp(qp.lower[i], qp.upper[i])
    });
    let mut set: Vec<Bound> = (0..n)
        .map(|i| {
            if x[i] == qp.lower[i] {
                Bound::Lower
            } else if x[i] == qp.upper[i] {
                Bound::Upper
            } else {
                Bound::Free
            }
        })
        .collect();
    let scale = 1.0 + qp.g.amax() + qp.h.amax() * x.amax().max(1.0);
    let tol = 1e-12 * scale;
    for iteration in 0..max_iterations {
        let grad = &qp.h * &x + &qp.g;
        let free: Vec<usize> = (0..n).filter(|&i| set[i] == Bound::Free).collect();
        let step = newton_step(&qp.h, &grad, &free)?;
        let step_norm = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if step_norm <= 1e-12 * (1.0 + x.amax()) {
            // Stationary on the working set: check the multipliers of the fixed variables.
            let worst = (0..n)
                .filter_map(|i| {
                    let wrong = match set[i] {
                        Bound::Free => return None,
                        Bound::Lower => -grad[i],
                        Bound::Upper => grad[i],
                    };
                    // A variable whose bounds coincide stays fixed.
                    (wrong > tol && qp.lower[i] < qp.upper[i]).then_some((i, wrong))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match worst {
                None => {
                    return Ok(QpSolution {
                        u: x,
                        iterations: iteration,
                    });
                }
                Some((i, _)) => set[i] = Bound::Free,
            }
            continue;
        }
        // Longest feasible fraction of the step.
        let mut alpha = 1.0;
        let mut blocking = None;
        for (k, &i) in free.iter().enumerate() {
            let p = step[k];
            let (room, bound) = if p < 0.0 {
                ((qp.lower[i] - x[i]) / p, Bound::Lower)
            } else if p > 0.0 {
                ((qp.upper[i] - x[i]) / p, Bound::Upper)
            } else {
                continue;
            };
            if room < alpha {
                alpha = room.max(0.0);
                blocking = Some((i, bound));
            }
        }
        for (k, &i) in free.iter().enumerate() {
            x[i] += alpha * step[k];
        }
        if let Some((i, bound)) = blocking {
            x[i] = if bound == Bound::Lower {
                qp.lower[i]
            } else {
                qp.upper[i]
            };
            set[i] = bound;
        }
    }
    Err(QpError::MaxIterations(max_iterations))
}

/// `H_FF p = -grad_F` on the free variables `free`.
fn newton_step(
    h: &DMatrix<f64>,
    grad: &DVector<f64>,
    free: &[usize],
) -> Result<DVector<f64>, QpError> {
    let m = free.len();
    if m == 0 {
        return Ok(DVector::zeros(0));
    }
    let hff = DMatrix::from_fn(m, m, |r, c| h[(free[r], free[c])]);
    let rhs = DVector::from_fn(m, |r, _| -grad[free[r]]);
    let chol = hff.cholesky().ok_or(QpError::NotConvex)?;
    Ok(chol.solve(&rhs))
}

/// Solves the QP exactly and fast in the common case: the box problem first by
/// [`solve_box`]; if its minimiser also satisfies the rows, it is the minimiser of the whole
/// problem (the rows only shrink the feasible set, and it is in it); otherwise Clarabel solves
/// the whole problem.
pub fn solve(qp: &Qp, start: &DVector<f64>) -> Result<QpSolution, QpError> {
    let Some((a, b)) = &qp.rows else {
        return solve_box(qp, start);
    };
    let relaxed = Qp {
        rows: None,
        ..qp.clone()
    };
    let sol = solve_box(&relaxed, start)?;
    let slack = b - a * &sol.u;
    let tol = 1e-9 * (1.0 + b.amax());
    if slack.iter().all(|s| *s >= -tol) {
        return Ok(sol);
    }
    solve_clarabel(qp)
}

/// Solves the QP (bounds and rows) with Clarabel. Infinite bounds are left out.
pub fn solve_clarabel(qp: &Qp) -> Result<QpSolution, QpError> {
    qp.check()?;
    let n = qp.g.len();
    // Rows of A U <= b: the general rows, then U <= upper, then -U <= -lower.
    let mut a_rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    if let Some((a, b)) = &qp.rows {
        for r in 0..a.nrows() {
            let entries = (0..n)
                .filter(|&c| a[(r, c)] != 0.0)
                .map(|c| (c, a[(r, c)]))
                .collect();
            a_rows.push((entries, b[r]));
        }
    }
    for i in 0..n {
        if qp.upper[i].is_finite() {
            a_rows.push((vec![(i, 1.0)], qp.upper[i]));
        }
        if qp.lower[i].is_finite() {
            a_rows.push((vec![(i, -1.0)], -qp.lower[i]));
        }
    }
    let m = a_rows.len();
    let mut a = DMatrix::<f64>::zeros(m, n);
    let mut b = DVector::<f64>::zeros(m);
    for (r, (entries, rhs)) in a_rows.iter().enumerate() {
        for &(c, v) in entries {
            a[(r, c)] = v;
        }
        b[r] = *rhs;
    }
    let sol = solve_general(&qp.h, &qp.g, None, Some((&a, &b)))?;
    Ok(QpSolution {
        u: sol.x,
        iterations: sol.iterations,
    })
}

/// A solution of [`solve_general`] with its multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralSolution {
    pub x: DVector<f64>,
    /// Multipliers of the equality rows: `H x + g + A_eqᵀ y + A_inᵀ z = 0`.
    pub y: DVector<f64>,
    /// Multipliers of the inequality rows, `z >= 0`.
    pub z: DVector<f64>,
    pub iterations: usize,
}

/// Why [`solve_general`] failed: the problem is infeasible, or another solver failure.
pub fn is_infeasible(e: &QpError) -> bool {
    matches!(e, QpError::Clarabel(s) if s.contains("Infeasible"))
}

/// `min 1/2 xᵀ H x + gᵀ x` subject to `A_eq x = b_eq` and `A_in x <= b_in`, by Clarabel's
/// interior-point method, with the multipliers (the subproblem of the gait optimiser's SQP).
pub fn solve_general(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    eq: Option<(&DMatrix<f64>, &DVector<f64>)>,
    ineq: Option<(&DMatrix<f64>, &DVector<f64>)>,
) -> Result<GeneralSolution, QpError> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let rows_finite = |r: Option<(&DMatrix<f64>, &DVector<f64>)>| {
        r.is_none_or(|(a, b)| finite(a.as_slice()) && finite(b.as_slice()))
    };
    if !(finite(h.as_slice()) && finite(g.as_slice()) && rows_finite(eq) && rows_finite(ineq)) {
        return Err(QpError::NotFinite);
    }
    let n = g.len();
    let m_eq = eq.map_or(0, |(a, _)| a.nrows());
    let m_in = ineq.map_or(0, |(a, _)| a.nrows());
    // Upper triangle of H, column by column (Clarabel's convention).
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..n {
        for r in 0..=c {
            if h[(r, c)] != 0.0 || r == c {
                rowval.push(r);
                nzval.push(h[(r, c)]);
            }
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);
    let m = m_eq + m_in;
    let entry = |r: usize, c: usize| -> f64 {
        if r < m_eq {
            eq.map_or(0.0, |(a, _)| a[(r, c)])
        } else {
            ineq.map_or(0.0, |(a, _)| a[(r - m_eq, c)])
        }
    };
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..n {
        for r in 0..m {
            let v = entry(r, c);
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, n, colptr, rowval, nzval);
    let mut b = Vec::with_capacity(m);
    if let Some((_, be)) = eq {
        b.extend(be.iter());
    }
    if let Some((_, bi)) = ineq {
        b.extend(bi.iter());
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_iter(100)
        .build()
        .map_err(|e| QpError::Clarabel(e.to_string()))?;
    let mut cones = Vec::new();
    if m_eq > 0 {
        cones.push(ZeroConeT(m_eq));
    }
    if m_in > 0 {
        cones.push(NonnegativeConeT(m_in));
    }
    let mut solver = DefaultSolver::new(&p, g.as_slice(), &a, &b, &cones, settings)
        .map_err(|e| QpError::Clarabel(e.to_string()))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let z = &solver.solution.z;
            Ok(GeneralSolution {
                x: DVector::from_vec(solver.solution.x.clone()),
                y: DVector::from_fn(m_eq, |i, _| z[i]),
                z: DVector::from_fn(m_in, |i, _| z[m_eq + i]),
                iterations: solver.solution.iterations as usize,
            })
        }
        status => Err(QpError::Clarabel(format!("{status:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible random SPD problem with active and inactive bounds.
    fn random_qp(n: usize, seed: u64) -> Qp {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        let mut rand = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let l = DMatrix::from_fn(n, n, |_, _| rand());
        let h = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
        let g = DVector::from_fn(n, |_, _| 5.0 * rand());
        Qp {
            h,
            g,
            lower: DVector::repeat(n, -1.0),
            upper: DVector::repeat(n, 0.7),
            rows: None,
        }
    }

    #[test]
    fn active_set_and_clarabel_agree_on_random_box_qps() {
        for seed in 0..50 {
            let qp = random_qp(20, seed);
            let a = solve_box(&qp, &DVector::zeros(20)).unwrap();
            let c = solve_clarabel(&qp).unwrap();
            let (ja, jc) = (qp.objective(&a.u), qp.objective(&c.u));
            assert!(
                (a.u.clone() - &c.u).amax() < 1e-6,
                "seed {seed}: {} vs {}",
                a.u,
                c.u
            );
            // The active-set answer is exact: never worse than the interior point's.
            assert!(ja <= jc + 1e-9 * jc.abs().max(1.0), "{ja} vs {jc}");
            let active = a.u.iter().filter(|v| **v == -1.0 || **v == 0.7).count();
            assert!(active > 0 || seed > 0, "seed 0 has active bounds");
        }
    }

    #[test]
    fn warm_start_from_the_solution_takes_no_step() {
        let qp = random_qp(20, 7);
        let cold = solve_box(&qp, &DVector::zeros(20)).unwrap();
        let warm = solve_box(&qp, &cold.u).unwrap();
        assert_eq!(warm.iterations, 0);
        assert!((warm.u - cold.u).amax() < 1e-12);
    }

    #[test]
    fn unconstrained_minimiser_inside_the_box_is_the_newton_point() {
        let mut qp = random_qp(6, 3);
        qp.lower = DVector::repeat(6, -1e6);
        qp.upper = DVector::repeat(6, 1e6);
        let a = solve_box(&qp, &DVector::zeros(6)).unwrap();
        let newton = -qp.h.clone().cholesky().unwrap().solve(&qp.g);
        assert!((a.u - newton).amax() < 1e-9);
    }

    #[test]
    fn bad_problems_are_errors_not_panics() {
        let mut qp = random_qp(4, 1);
        qp.g[2] = f64::NAN;
        assert_eq!(solve_box(&qp, &DVector::zeros(4)), Err(QpError::NotFinite));
        assert_eq!(solve_clarabel(&qp), Err(QpError::NotFinite));
        let mut qp = random_qp(4, 1);
        qp.lower[1] = 2.0;
        assert_eq!(solve_box(&qp, &DVector::zeros(4)), Err(QpError::EmptyBox));
        let mut qp = random_qp(4, 1);
        qp.h = -qp.h;
        assert_eq!(solve_box(&qp, &DVector::zeros(4)), Err(QpError::NotConvex));
    }

    #[test]
    fn clarabel_honours_general_rows() {
        let mut qp = random_qp(8, 11);
        // sum(U) <= -2 binds (the box alone gives a larger sum).
        let a = DMatrix::from_element(1, 8, 1.0);
        qp.rows = Some((a, DVector::from_element(1, -2.0)));
        let c = solve_clarabel(&qp).unwrap();
        assert!(c.u.sum() <= -2.0 + 1e-7, "{}", c.u.sum());
        assert!(c.u.iter().all(|v| (-1.0 - 1e-7..=0.7 + 1e-7).contains(v)));
        // The combined method agrees when the row binds, and takes the box answer when not.
        let auto = solve(&qp, &DVector::zeros(8)).unwrap();
        assert!((auto.u - &c.u).amax() < 1e-6);
        qp.rows = Some((
            DMatrix::from_element(1, 8, 1.0),
            DVector::from_element(1, 100.0),
        ));
        let loose = solve(&qp, &DVector::zeros(8)).unwrap();
        let boxed = solve_box(
            &Qp {
                rows: None,
                ..qp.clone()
            },
            &DVector::zeros(8),
        )
        .unwrap();
        assert_eq!(loose.u, boxed.u);
    }
}
