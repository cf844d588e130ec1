//! The thesis' PD gain search (§3.6.1): from `Kp = Kd = diag(20, 20, 20, 20)`, each of the
//! eight gains in turn is tried at `K - 10`, `K`, `K + 10` with the others held at the sweep's
//! starting values; each gain takes the value that minimises `sum_i (1 + |λ_i|)^2` over the
//! eigenvalues of the closed-loop stride map's Jacobian at its fixed point; all eight are then
//! updated together and the sweep repeats until nothing changes. The thesis does not say what
//! happens when the joint update is worse than the sweep's start (the moves were each judged
//! alone); we then take only the best single move, and stop when no move helps.

use crate::controllers::ctpd::{ComputedTorque, Gains};
use crate::gait::Gait;
use crate::stability::poincare::ReturnMap;
use rayon::prelude::*;
use walker_physics::Model;

/// `a < b`, with NaN never lowering anything.
fn lowers(a: f64, b: f64) -> bool {
    a < b
}

/// One sweep's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub gains: Gains,
    /// `sum (1 + |λ|)^2`; infinite when the closed loop has no fixed point.
    pub cost: f64,
    pub max_abs_eigenvalue: f64,
}

/// The search's cost of one gain set: `sum_i (1 + |λ_i|)^2` and the largest |λ|.
pub fn cost(plant: &Model, nominal: &Model, gait: &Gait, gains: &Gains) -> (f64, f64) {
    let factory = || -> crate::controllers::BoxedController {
        Box::new(ComputedTorque::new(
            nominal.clone(),
            gait.clone(),
            *gains,
            None,
        ))
    };
    let map = ReturnMap::new(plant.clone(), &factory);
    let evaluated = map
        .fixed_point(&gait.x_minus.to_vector())
        .and_then(|fp| map.jacobian_variational(&fp.x));
    match evaluated {
        Ok((lin, _, _)) => (
            lin.eigenvalues
                .iter()
                .map(|e| (1.0 + e.norm()).powi(2))
                .sum(),
            lin.max_abs_eigenvalue(),
        ),
        Err(_) => (f64::INFINITY, f64::NAN),
    }
}

/// Runs the search from `start` with increments `delta`, at most `max_sweeps` sweeps; calls
/// `report` after each sweep. Returns the path (the first entry is `start`).
pub fn tune_pd(
    plant: &Model,
    nominal: &Model,
    gait: &Gait,
    start: Gains,
    delta: f64,
    max_sweeps: usize,
    report: &mut dyn FnMut(usize, &Sweep),
) -> Vec<Sweep> {
    let eval = |g: &Gains| {
        let (c, m) = cost(plant, nominal, gait, g);
        Sweep {
            gains: *g,
            cost: c,
            max_abs_eigenvalue: m,
        }
    };
    let mut path = vec![eval(&start)];
    report(0, &path[0]);
    for sweep in 1..=max_sweeps {
        let base = path.last().expect("path starts with the start").gains;
        // Each of the eight gains, tried at -delta and +delta with the others at `base`.
        let trials: Vec<(usize, f64)> = (0..8).flat_map(|p| [(p, -delta), (p, delta)]).collect();
        let costs: Vec<f64> = trials
            .par_iter()
            .map(|&(p, d)| {
                let mut g = base;
                let k = if p < 4 {
                    &mut g.kp[p]
                } else {
                    &mut g.kd[p - 4]
                };
                *k += d;
                if *k <= 0.0 {
                    f64::INFINITY
                } else {
                    eval(&g).cost
                }
            })
            .collect();
        let current = path.last().expect("non-empty").cost;
        let mut next = base;
        for p in 0..8 {
            let (down, up) = (costs[2 * p], costs[2 * p + 1]);
            let best = if down < current && down <= up {
                -delta
            } else if up < current {
                delta
            } else {
                0.0
            };
            if p < 4 {
                next.kp[p] += best;
            } else {
                next.kd[p - 4] += best;
            }
        }
        if next == base {
            break;
        }
        let mut s = eval(&next);
        if !lowers(s.cost, current) {
            // The eight moves together overshoot: take only the best single one.
            let (i, &c) = costs
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .expect("sixteen trials");
            if !lowers(c, current) {
                break;
            }
            let (p, d) = trials[i];
            let mut g = base;
            if p < 4 {
                g.kp[p] += d;
            } else {
                g.kd[p - 4] += d;
            }
            s = eval(&g);
        }
        report(sweep, &s);
        path.push(s);
    }
    path
}
