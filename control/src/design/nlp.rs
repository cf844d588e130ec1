//! A sequential quadratic programming method for small, dense, smooth constrained problems:
//! `min f(z)` subject to `c_E(z) = 0` and `c_I(z) <= 0` (the gait design of thesis 3.66).
//!
//! Line-search SQP with an exact ℓ∞ penalty merit function (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., Alg. 18.3 with the Sℓ∞QP subproblem of §18.5 \[Fletcher\]):
//! - each iteration solves, with Clarabel, the QP
//!   `min 1/2 dᵀ B d + ∇fᵀ d + ν t` s.t. `|c_E + J_E d| <= t`, `c_I + J_I d <= t`, `t >= 0`,
//!   `|d_i| <= Δ`: it is always feasible, and `t = 0` whenever the linearised constraints can
//!   be met with multipliers no larger than the penalty `ν`;
//! - `B` is the Lagrangian's Hessian by second differences, made positive definite by
//!   flipping negative eigenvalues (N&W §3.4; with 22 variables this costs ~1000 evaluations
//!   per iteration, far less than the iterations a quasi-Newton update needs here);
//! - the step is accepted by backtracking on `φ = f + ν max(|c_E|, c_I⁺)`, with a second-order
//!   correction against the Maratos effect (N&W §18.3);
//! - derivatives are central finite differences, column by column in parallel.
//!
//! The method is deterministic: the parallel columns are independent and collected in order.

use crate::controllers::qp::{self, QpError};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// The values of a problem at one point: cost, equality residuals (`= 0`) and inequality
/// residuals (`<= 0`), all scaled to comparable units by the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub cost: f64,
    pub eq: DVector<f64>,
    pub ineq: DVector<f64>,
}

impl Evaluation {
    /// The largest constraint violation, `max(|c_E|, c_I⁺)`.
    pub fn violation(&self) -> f64 {
        let e = self.eq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.ineq.iter().fold(e, |m, v| m.max(*v))
    }

    /// Index of the worst constraint: `(true, i)` for `eq[i]`, `(false, i)` for `ineq[i]`.
    pub fn worst(&self) -> Option<(bool, usize)> {
        let e = self
            .eq
            .iter()
            .enumerate()
            .map(|(i, v)| ((true, i), v.abs()));
        let n = self.ineq.iter().enumerate().map(|(i, v)| ((false, i), *v));
        e.chain(n)
            .filter(|(_, v)| *v > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    }

    fn finite(&self) -> bool {
        self.cost.is_finite()
            && self.eq.iter().all(|v| v.is_finite())
            && self.ineq.iter().all(|v| v.is_finite())
    }
}

/// A smooth constrained problem. `evaluate` returns `None` where the problem is undefined
/// (the line search then shortens the step).
pub trait Problem: Sync {
    fn evaluate(&self, z: &DVector<f64>) -> Option<Evaluation>;
}

/// Settings of [`minimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpSettings {
    pub max_iterations: usize,
    /// Converged when the violation is at most this...
    pub violation_tolerance: f64,
    /// ...and the predicted merit decrease is at most this times `1 + |f|`.
    pub optimality_tolerance: f64,
    /// Central-difference step of the first derivatives.
    pub fd_step: f64,
    /// Second-difference step of the Lagrangian's Hessian.
    pub hessian_step: f64,
    /// Largest change of one variable per iteration, `Δ`.
    pub max_step: f64,
    /// How `B` is kept after the first iteration.
    pub hessian: Hessian,
}

/// How the Lagrangian's Hessian `B` of the subproblem is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hessian {
    /// By second differences at every iterate (`2 n²` evaluations each; right for a few tens
    /// of variables).
    SecondDifferences,
    /// By second differences at the start, then the damped BFGS update of Powell (N&W
    /// Procedure 18.2) from the change of the Lagrangian's gradient, which the iteration has
    /// anyway: for problems of many variables.
    DampedBfgs,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iterations: 200,
            violation_tolerance: 1e-9,
            optimality_tolerance: 1e-9,
            fd_step: 1e-6,
            hessian_step: 1e-4,
            max_step: 0.2,
            hessian: Hessian::SecondDifferences,
        }
    }
}

/// One iteration's report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub iteration: usize,
    pub cost: f64,
    pub violation: f64,
    /// Largest |d_i| of the accepted step.
    pub step: f64,
    /// Line-search fraction of the step taken.
    pub alpha: f64,
    pub penalty: f64,
}

/// How a run of [`minimize`] ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Feasible to the tolerance, and no descent direction left.
    Converged,
    /// The linearised constraints cannot be met even with the largest penalty, and the
    /// violation stopped decreasing: the constraints are (locally) infeasible.
    Infeasible,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The line search could not make progress (e.g. the problem is undefined around `z`).
    Stalled(String),
}

/// The result of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub z: DVector<f64>,
    pub evaluation: Evaluation,
    pub status: Status,
    pub iterations: usize,
    /// Function evaluations, the finite differences included.
    pub evaluations: usize,
}

/// Why [`minimize`] could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SqpError {
    #[error("the problem is undefined (or not finite) at the initial guess")]
    Start,
}

const PENALTY_MAX: f64 = 1e9;

struct Point {
    z: DVector<f64>,
    e: Evaluation,
}

impl Point {
    fn merit(&self, nu: f64) -> f64 {
        self.e.cost + nu * self.e.violation()
    }
}

fn evaluate(problem: &dyn Problem, z: &DVector<f64>) -> Option<Evaluation> {
    problem.evaluate(z).filter(Evaluation::finite)
}

/// Gradient of the cost and Jacobians of the constraints by central differences (one-sided
/// where one side is undefined).
fn derivatives(
    problem: &dyn Problem,
    at: &Point,
    h: f64,
) -> (DVector<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = at.z.len();
    let columns: Vec<(f64, DVector<f64>, DVector<f64>)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let shifted = |s: f64| {
                let mut z = at.z.clone();
                z[i] += s;
                evaluate(problem, &z)
            };
            let (p, m) = (shifted(h), shifted(-h));
            let (hi, lo, width) = match (p, m) {
                (Some(p), Some(m)) => (p, m, 2.0 * h),
                (Some(p), None) => (p, at.e.clone(), h),
                (None, Some(m)) => (at.e.clone(), m, h),
                (None, None) => (at.e.clone(), at.e.clone(), h),
            };
            (
                (hi.cost - lo.cost) / width,
                (hi.eq - lo.eq) / width,
                (hi.ineq - lo.ineq) / width,
            )
        })
        .collect();
    let (me, mi) = (at.e.eq.len(), at.e.ineq.len());
    let grad = DVector::from_fn(n, |i, _| columns[i].0);
    let je = DMatrix::from_fn(me, n, |r, c| columns[c].1[r]);
    let ji = DMatrix::from_fn(mi, n, |r, c| columns[c].2[r]);
    (grad, je, ji)
}

/// The step of one Sℓ∞QP subproblem: `d`, the elastic `t`, multipliers `λ_E`, `λ_I`.
struct Step {
    d: DVector<f64>,
    t: f64,
    lambda_e: DVector<f64>,
    lambda_i: DVector<f64>,
}

#[allow(clippy::too_many_arguments)]
fn subproblem(
    b: &DMatrix<f64>,
    grad: &DVector<f64>,
    at: &Evaluation,
    je: &DMatrix<f64>,
    ji: &DMatrix<f64>,
    nu: f64,
    delta: f64,
) -> Result<Step, QpError> {
    let n = grad.len();
    let (me, mi) = (je.nrows(), ji.nrows());
    // Variables (d, t). Rows: c_E + J_E d - t <= 0, -c_E - J_E d - t <= 0, c_I + J_I d - t <= 0,
    // -t <= 0, ±d <= Δ.
    let rows = 2 * me + mi + 1 + 2 * n;
    let mut a = DMatrix::<f64>::zeros(rows, n + 1);
    let mut rhs = DVector::<f64>::zeros(rows);
    for r in 0..me {
        for c in 0..n {
            a[(r, c)] = je[(r, c)];
            a[(me + r, c)] = -je[(r, c)];
        }
        a[(r, n)] = -1.0;
        a[(me + r, n)] = -1.0;
        rhs[r] = -at.eq[r];
        rhs[me + r] = at.eq[r];
    }
    for r in 0..mi {
        for c in 0..n {
            a[(2 * me + r, c)] = ji[(r, c)];
        }
        a[(2 * me + r, n)] = -1.0;
        rhs[2 * me + r] = -at.ineq[r];
    }
    let base = 2 * me + mi;
    a[(base, n)] = -1.0;
    for c in 0..n {
        a[(base + 1 + 2 * c, c)] = 1.0;
        a[(base + 2 + 2 * c, c)] = -1.0;
        rhs[base + 1 + 2 * c] = delta;
        rhs[base + 2 + 2 * c] = delta;
    }
    let mut h = DMatrix::<f64>::zeros(n + 1, n + 1);
    h.view_mut((0, 0), (n, n)).copy_from(b);
    // A tiny curvature on t keeps the QP strictly convex.
    h[(n, n)] = 1e-12 * nu;
    let mut g = DVector::<f64>::zeros(n + 1);
    g.rows_mut(0, n).copy_from(grad);
    g[n] = nu;
    let sol = qp::solve_general(&h, &g, None, Some((&a, &rhs)))?;
    Ok(Step {
        d: sol.x.rows(0, n).into_owned(),
        t: sol.x[n].max(0.0),
        lambda_e: DVector::from_fn(me, |r, _| sol.z[r] - sol.z[me + r]),
        lambda_i: DVector::from_fn(mi, |r, _| sol.z[2 * me + r]),
    })
}

/// The least-norm correction `d̂ = -J_Aᵀ (J_A J_Aᵀ)⁺ c_A(z + d)` over the equality rows and the
/// inequality rows active in the step (N&W (18.51)), for the active rows as equalities.
fn second_order_correction(
    je: &DMatrix<f64>,
    ji: &DMatrix<f64>,
    step: &Step,
    trial: &Evaluation,
) -> Option<DVector<f64>> {
    // Interior-point multipliers are never exactly zero: "active" is relative to the largest.
    let big = step.lambda_i.amax().max(1e-300);
    let active: Vec<usize> = (0..ji.nrows())
        .filter(|&r| step.lambda_i[r] > 1e-6 * big || trial.ineq[r] > 0.0)
        .collect();
    let n = je.ncols();
    let m = je.nrows() + active.len();
    if m == 0 {
        return None;
    }
    let j = DMatrix::from_fn(m, n, |r, c| {
        if r < je.nrows() {
            je[(r, c)]
        } else {
            ji[(active[r - je.nrows()], c)]
        }
    });
    let c = DVector::from_fn(m, |r, _| {
        if r < je.nrows() {
            trial.eq[r]
        } else {
            trial.ineq[active[r - je.nrows()]]
        }
    });
    // The least-norm solution of J d̂ = -c, through the SVD of the m x n matrix J.
    j.svd(true, true).solve(&(-c), 1e-10).ok()
}

/// The Hessian of the Lagrangian `f + λ_Eᵀ c_E + λ_Iᵀ c_I` at `z` by second differences of
/// the scalar Lagrangian (2 n² evaluations, in parallel).
fn lagrangian_hessian(
    problem: &dyn Problem,
    z: &DVector<f64>,
    step: &Step,
    h: f64,
) -> DMatrix<f64> {
    let n = z.len();
    let lagrangian = |dz: &[(usize, f64)]| -> Option<f64> {
        let mut y = z.clone();
        for &(i, v) in dz {
            y[i] += v;
        }
        let e = evaluate(problem, &y)?;
        Some(e.cost + step.lambda_e.dot(&e.eq) + step.lambda_i.dot(&e.ineq))
    };
    let pairs: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
    let center = lagrangian(&[]);
    let entries: Vec<f64> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let value = if i == j {
                let (p, m) = (lagrangian(&[(i, h)]), lagrangian(&[(i, -h)]));
                match (p, m, center) {
                    (Some(p), Some(m), Some(c)) => (p - 2.0 * c + m) / (h * h),
                    _ => 0.0,
                }
            } else {
                let f = |a: f64, b: f64| lagrangian(&[(i, a), (j, b)]);
                match (f(h, h), f(h, -h), f(-h, h), f(-h, -h)) {
                    (Some(pp), Some(pm), Some(mp), Some(mm)) => (pp - pm - mp + mm) / (4.0 * h * h),
                    _ => 0.0,
                }
            };
            if value.is_finite() { value } else { 0.0 }
        })
        .collect();
    let mut hess = DMatrix::zeros(n, n);
    for (&(i, j), v) in pairs.iter().zip(entries) {
        hess[(i, j)] = v;
        hess[(j, i)] = v;
    }
    hess
}

/// Powell's damped BFGS update of `b` for the step `s` and the gradient change `y` (N&W
/// Procedure 18.2): `b` stays positive definite whatever the curvature along `s`.
fn damped_bfgs(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if sbs.is_nan() || sbs <= 1e-300 {
        return;
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if sr.is_nan() || sr <= 1e-300 {
        return;
    }
    *b += &r * r.transpose() / sr - &bs * bs.transpose() / sbs;
}

/// A positive definite matrix near `h`: its eigenvalues replaced by their magnitudes, with a
/// floor of 1e-8 of the largest (N&W §3.4, the modified Newton method).
fn convexified(h: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = h.clone().symmetric_eigen();
    let top = eig.eigenvalues.amax().max(1e-12);
    let values = eig.eigenvalues.map(|v| v.abs().max(1e-8 * top));
    &eig.eigenvectors * DMatrix::from_diagonal(&values) * eig.eigenvectors.transpose()
}

/// Minimises `problem` from `z0`, reporting each iteration to `progress`.
pub fn minimize(
    problem: &dyn Problem,
    z0: &DVector<f64>,
    settings: &SqpSettings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Solution, SqpError> {
    let n = z0.len();
    let e0 = evaluate(problem, z0).ok_or(SqpError::Start)?;
    let mut at = Point {
        z: z0.clone(),
        e: e0,
    };
    let mut evaluations = 1;
    let no_multipliers = Step {
        d: DVector::zeros(n),
        t: 0.0,
        lambda_e: DVector::zeros(at.e.eq.len()),
        lambda_i: DVector::zeros(at.e.ineq.len()),
    };
    let mut b = convexified(&lagrangian_hessian(
        problem,
        &at.z,
        &no_multipliers,
        settings.hessian_step,
    ));
    let mut nu = 1.0;
    let mut stuck = 0;
    let mut best_violation = f64::INFINITY;
    let mut derivs = derivatives(problem, &at, settings.fd_step);
    // The step box Δ adapts like a trust region: it grows after full steps and shrinks to
    // what the line search accepted, so the next QP is solved where its model holds.
    let mut delta = settings.max_step;
    evaluations += 2 * n;
    for iteration in 1..=settings.max_iterations {
        let (grad, je, ji) = &derivs;
        let violation = at.e.violation();
        // Solve the subproblem; where the linearised constraints are not met, raise the
        // penalty until the step achieves a tenth of the best possible reduction of the
        // linearised violation ("steering", Byrd, Nocedal & Waltz 2008).
        let qp = |nu: f64| subproblem(&b, grad, &at.e, je, ji, nu, delta);
        let floor = 0.1 * settings.violation_tolerance;
        let step = qp(nu).and_then(|mut step| {
            if step.t > floor && nu < PENALTY_MAX {
                let best = qp(PENALTY_MAX)?.t;
                while step.t > floor
                    && violation - step.t < 0.1 * (violation - best)
                    && nu < PENALTY_MAX
                {
                    nu = (nu * 10.0).min(PENALTY_MAX);
                    step = qp(nu)?;
                }
            }
            Ok(step)
        });
        let step = match step {
            Ok(s) => s,
            Err(e) => {
                return Ok(finish(
                    at,
                    Status::Stalled(format!("QP subproblem: {e}")),
                    iteration,
                    evaluations,
                ));
            }
        };
        let dual_norm = step.lambda_e.abs().sum() + step.lambda_i.abs().sum();
        nu = nu.max(1.1 * dual_norm + 1e-6);
        // The merit must predict a decrease of at least half the violation reduction
        // (N&W (18.36) with ρ = 1/2).
        let reduction = violation - step.t;
        if reduction > 0.0 {
            let quad = grad.dot(&step.d) + 0.5 * step.d.dot(&(&b * &step.d));
            nu = nu.max(quad / (0.5 * reduction));
        }
        nu = nu.min(PENALTY_MAX);
        let predicted = grad.dot(&step.d) - nu * (violation - step.t);
        let scale = 1.0 + at.e.cost.abs();
        if violation <= settings.violation_tolerance
            && predicted.abs() <= settings.optimality_tolerance * scale
        {
            return Ok(finish(at, Status::Converged, iteration - 1, evaluations));
        }
        // Infeasibility: the linearisation cannot be met at the largest penalty and the
        // violation has not improved for a while.
        if violation < best_violation * (1.0 - 1e-6) {
            best_violation = violation;
            stuck = 0;
        } else {
            stuck += 1;
        }
        if step.t > settings.violation_tolerance && nu >= PENALTY_MAX && stuck >= 8 {
            return Ok(finish(at, Status::Infeasible, iteration, evaluations));
        }
        // Backtracking on the merit function, with a second-order correction first.
        let phi0 = at.merit(nu);
        let slope = predicted.min(-1e-16);
        let mut alpha = 1.0;
        let mut accepted: Option<Point> = None;
        let full = &at.z + &step.d;
        let trial = evaluate(problem, &full);
        evaluations += 1;
        if let Some(e) = trial {
            let p = Point { z: full, e };
            if p.merit(nu) <= phi0 + 1e-4 * slope {
                accepted = Some(p);
            } else if let Some(corr) =
                second_order_correction(je, ji, &step, &p.e).filter(|c| c.amax() <= step.d.amax())
            {
                let z = &p.z + corr;
                if let Some(e) = evaluate(problem, &z) {
                    evaluations += 1;
                    let q = Point { z, e };
                    if q.merit(nu) <= phi0 + 1e-4 * slope {
                        accepted = Some(q);
                    }
                }
            }
        }
        while accepted.is_none() && alpha > 1e-10 {
            alpha *= 0.5;
            let z = &at.z + &step.d * alpha;
            evaluations += 1;
            if let Some(e) = evaluate(problem, &z) {
                let p = Point { z, e };
                if p.merit(nu) <= phi0 + 1e-4 * alpha * slope {
                    accepted = Some(p);
                }
            }
        }
        let Some(next) = accepted else {
            if violation <= settings.violation_tolerance {
                // No descent is possible at this resolution: a feasible stationary point.
                return Ok(finish(at, Status::Converged, iteration - 1, evaluations));
            }
            return Ok(finish(
                at,
                Status::Stalled("the line search found no decrease of the merit function".into()),
                iteration,
                evaluations,
            ));
        };
        let next_derivs = derivatives(problem, &next, settings.fd_step);
        evaluations += 2 * n;
        match settings.hessian {
            Hessian::SecondDifferences => {
                b = convexified(&lagrangian_hessian(
                    problem,
                    &next.z,
                    &step,
                    settings.hessian_step,
                ));
                evaluations += 2 * n * n;
            }
            Hessian::DampedBfgs => {
                let gradient = |d: &(DVector<f64>, DMatrix<f64>, DMatrix<f64>)| {
                    &d.0 + d.1.transpose() * &step.lambda_e + d.2.transpose() * &step.lambda_i
                };
                let s = &next.z - &at.z;
                let y = gradient(&next_derivs) - gradient(&derivs);
                damped_bfgs(&mut b, &s, &y);
            }
        }
        let taken = step.d.amax() * alpha;
        delta = if alpha == 1.0 {
            (2.0 * delta).min(settings.max_step)
        } else {
            (2.0 * taken).clamp(1e-8, settings.max_step)
        };
        progress(&Progress {
            iteration,
            cost: next.e.cost,
            violation: next.e.violation(),
            step: (&next.z - &at.z).amax(),
            alpha,
            penalty: nu,
        });
        at = next;
        derivs = next_derivs;
    }
    Ok(finish(
        at,
        Status::MaxIterations,
        settings.max_iterations,
        evaluations,
    ))
}

fn finish(at: Point, status: Status, iterations: usize, evaluations: usize) -> Solution {
    Solution {
        z: at.z,
        evaluation: at.e,
        status,
        iterations,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hock–Schittkowski problem 71: `min x1 x4 (x1 + x2 + x3) + x3` with
    /// `x1 x2 x3 x4 >= 25`, `Σ x_i² = 40`, `1 <= x_i <= 5`; the optimum is
    /// `f* = 17.0140173` at `(1, 4.7429994, 3.8211503, 1.3794082)`.
    struct Hs71;

    impl Problem for Hs71 {
        fn evaluate(&self, x: &DVector<f64>) -> Option<Evaluation> {
            let cost = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
            let eq = DVector::from_vec(vec![x.dot(x) - 40.0]);
            let mut ineq = vec![25.0 - x[0] * x[1] * x[2] * x[3]];
            for i in 0..4 {
                ineq.push(1.0 - x[i]);
                ineq.push(x[i] - 5.0);
            }
            Some(Evaluation {
                cost,
                eq,
                ineq: DVector::from_vec(ineq),
            })
        }
    }

    #[test]
    fn solves_hock_schittkowski_71() {
        let z0 = DVector::from_vec(vec![1.0, 5.0, 5.0, 1.0]);
        let mut lines = 0;
        let sol = minimize(&Hs71, &z0, &SqpSettings::default(), &mut |_| lines += 1).unwrap();
        assert_eq!(sol.status, Status::Converged, "{sol:?}");
        assert!((sol.evaluation.cost - 17.014_017_3).abs() < 1e-6, "{sol:?}");
        let x_star = [1.0, 4.742_999_4, 3.821_150_3, 1.379_408_2];
        for (x, s) in sol.z.iter().zip(x_star) {
            assert!((x - s).abs() < 1e-5, "{} vs {s}", x);
        }
        assert!(sol.evaluation.violation() <= 1e-9);
        assert!(lines > 0 && lines == sol.iterations);
    }

    /// `x² + y² <= 1` and `x >= 2` cannot both hold: reported infeasible, not a hang.
    struct Disjoint;

    impl Problem for Disjoint {
        fn evaluate(&self, x: &DVector<f64>) -> Option<Evaluation> {
            Some(Evaluation {
                cost: x[0] + x[1],
                eq: DVector::zeros(0),
                ineq: DVector::from_vec(vec![x.dot(x) - 1.0, 2.0 - x[0]]),
            })
        }
    }

    #[test]
    fn reports_infeasible_constraints() {
        let z0 = DVector::from_vec(vec![0.0, 0.0]);
        let sol = minimize(&Disjoint, &z0, &SqpSettings::default(), &mut |_| {}).unwrap();
        assert_eq!(sol.status, Status::Infeasible, "{sol:?}");
        assert!(sol.evaluation.violation() > 0.1);
    }
}
