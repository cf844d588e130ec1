//! The stride-to-stride (Poincaré) map of the closed loop on the switching surface, thesis 6.2
//! and book ch. 4: `P(x-) = ` the next pre-impact state after the impact `Δ(x-)` and one stance
//! phase under the sampled (1 kHz, zero-order-hold) controller, exactly as [`HybridSim`] runs
//! it. Its fixed point comes from Newton's method on `P(x) - x`; its Jacobian two ways:
//!
//! - the thesis' centred O(h⁴) stencil (6.2) on whole closed-loop steps, with the step size
//!   `h = 10^(-2 - N/10)` reduced element by element until the differences stop shrinking (6.3);
//! - the variational equations integrated along the orbit with the same RK4 steps as the
//!   simulator: `S' = f_x S + f_u K_x S(t_k)` over each hold interval (the input is frozen at the
//!   tick, so it depends on the state at the tick), started from the impact map's Jacobian and
//!   ended with the saltation projection onto the guard, `(I - f g_x / (g_x f)) S`, because the
//!   impact time moves with the state. `f_x`, `f_u`, `K_x` are central differences of the
//!   vector field and the control law at single points, accurate to ~1e-9, not of whole steps.

use crate::controllers::BoxedController;
use nalgebra::{Complex, SMatrix, SVector};
use rayon::prelude::*;
use walker_physics::integrate::{self, Integrator};
use walker_physics::kinematics::Pose;
use walker_physics::{Disturbances, HybridSim, Model, Outcome, SimConfig, State, Torques};

pub type Mat10 = SMatrix<f64, 10, 10>;
pub type Vec10 = SVector<f64, 10>;
/// The state with its 10x10 sensitivity appended (column-major).
type Augmented = SVector<f64, 110>;

/// Builds a fresh controller for each simulation (they run in parallel).
pub type ControllerFactory<'a> = &'a (dyn Fn() -> BoxedController + Sync);

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoincareError {
    #[error("the walker does not complete a step from this state: {0}")]
    Fell(Outcome),
    #[error(
        "no fixed point of the stride map: |P(x) - x| = {residual:.3e} after {iterations} Newton iterations"
    )]
    NoFixedPoint { residual: f64, iterations: usize },
    #[error("the variational Jacobian follows the fixed-step RK4 integrator only")]
    Integrator,
}

/// A Jacobian of the return map and its spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    pub jacobian: Mat10,
    /// Sorted by decreasing magnitude.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Closed-loop simulations it took.
    pub simulations: usize,
}

impl Linearization {
    fn new(jacobian: Mat10, simulations: usize) -> Linearization {
        let mut eigenvalues: Vec<Complex<f64>> =
            jacobian.complex_eigenvalues().iter().copied().collect();
        eigenvalues.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        Linearization {
            jacobian,
            eigenvalues,
            simulations,
        }
    }

    pub fn max_abs_eigenvalue(&self) -> f64 {
        self.eigenvalues.first().map_or(f64::NAN, |e| e.norm())
    }
}

/// A fixed point of the return map.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedPoint {
    pub x: Vec10,
    pub step_time_s: f64,
    pub residual: f64,
    pub iterations: usize,
}

/// The closed-loop return map of one plant and controller.
pub struct ReturnMap<'a> {
    pub plant: Model,
    pub config: SimConfig,
    pub controller: ControllerFactory<'a>,
}

impl<'a> ReturnMap<'a> {
    pub fn new(plant: Model, controller: ControllerFactory<'a>) -> ReturnMap<'a> {
        ReturnMap {
            plant,
            config: SimConfig {
                steps: 1,
                ..SimConfig::default()
            },
            controller,
        }
    }

    /// `P(x)` and the step's duration, by the simulator itself.
    pub fn apply(&self, x: &Vec10) -> Result<(Vec10, f64), PoincareError> {
        let sim = HybridSim::new(
            self.plant.clone(),
            self.config,
            Disturbances::default(),
            &State::from_vector(x),
        );
        let mut c = (self.controller)();
        let (traj, outcome) = sim.run(c.as_mut());
        match (outcome, traj.impacts.first()) {
            (Outcome::Walked { .. }, Some(imp)) => Ok((imp.pre.to_vector(), imp.t)),
            (o, _) => Err(PoincareError::Fell(o)),
        }
    }

    /// Thesis (6.2)–(6.3): centred fourth-order differences of whole steps, the step size
    /// `10^(-2 - N/10)` decreased for each element until `|D_{N+1} - D_N| >= |D_N - D_{N-1}|`,
    /// then `D_N`. Columns run in parallel.
    pub fn jacobian_stencil(&self, x: &Vec10) -> Result<Linearization, PoincareError> {
        const MAX_N: usize = 60;
        let columns: Vec<Result<(Vec10, usize), PoincareError>> = (0..10)
            .into_par_iter()
            .map(|k| {
                let mut history: Vec<Vec10> = Vec::new();
                let mut chosen: [Option<f64>; 10] = [None; 10];
                let mut sims = 0;
                for n in 1..=MAX_N {
                    let h = 10f64.powf(-2.0 - n as f64 / 10.0);
                    let at = |s: f64| -> Result<Vec10, PoincareError> {
                        let mut xp = *x;
                        xp[k] += s * h;
                        Ok(self.apply(&xp)?.0)
                    };
                    sims += 4;
                    // A perturbation too large to complete the step (near a slip or scuff
                    // boundary) skips to the next, smaller step size.
                    let d = match (at(2.0), at(1.0), at(-1.0), at(-2.0)) {
                        (Ok(a), Ok(b), Ok(c), Ok(e)) => (-a + b * 8.0 - c * 8.0 + e) / (12.0 * h),
                        (Err(e), ..) | (_, Err(e), ..) | (.., Err(e), _) | (.., Err(e)) => {
                            if n == MAX_N {
                                return Err(e);
                            }
                            continue;
                        }
                    };
                    history.push(d);
                    if let [.., a, b, c] = history.as_slice() {
                        for i in 0..10 {
                            if chosen[i].is_none() && (c[i] - b[i]).abs() >= (b[i] - a[i]).abs() {
                                chosen[i] = Some(b[i]);
                            }
                        }
                    }
                    if chosen.iter().all(Option::is_some) {
                        break;
                    }
                }
                let last = history.last().copied().unwrap_or_else(Vec10::zeros);
                Ok((Vec10::from_fn(|i, _| chosen[i].unwrap_or(last[i])), sims))
            })
            .collect();
        let mut jac = Mat10::zeros();
        let mut sims = 0;
        for (k, col) in columns.into_iter().enumerate() {
            let (c, s) = col?;
            jac.set_column(k, &c);
            sims += s;
        }
        Ok(Linearization::new(jac, sims))
    }

    /// The stencil (6.2) at one fixed step size `h` for every element.
    pub fn jacobian_fixed_step(&self, x: &Vec10, h: f64) -> Result<Mat10, PoincareError> {
        let columns: Vec<Result<Vec10, PoincareError>> = (0..10)
            .into_par_iter()
            .map(|k| {
                let at = |s: f64| -> Result<Vec10, PoincareError> {
                    let mut xp = *x;
                    xp[k] += s * h;
                    Ok(self.apply(&xp)?.0)
                };
                Ok((-at(2.0)? + at(1.0)? * 8.0 - at(-1.0)? * 8.0 + at(-2.0)?) / (12.0 * h))
            })
            .collect();
        let mut jac = Mat10::zeros();
        for (k, c) in columns.into_iter().enumerate() {
            jac.set_column(k, &c?);
        }
        Ok(jac)
    }

    /// The variational equations along the orbit from `x` (module docs). Returns the
    /// linearization, `P(x)` and the step time.
    pub fn jacobian_variational(
        &self,
        x: &Vec10,
    ) -> Result<(Linearization, Vec10, f64), PoincareError> {
        let Integrator::Rk4 { substeps } = self.config.integrator else {
            return Err(PoincareError::Integrator);
        };
        let plant = &self.plant;
        let mut controller = (self.controller)();
        // A second instance for the differences of the control law, so that probing never
        // disturbs the state of the one that drives the orbit.
        let mut probe = (self.controller)();
        let impact = |v: &Vec10| plant.impact(&State::from_vector(v)).post.to_vector();
        let mut xk = impact(x);
        let mut s = central_jacobian(x, |v| impact(v));
        let period = self.config.control_period;
        let foot = plant.geometry.swing_foot;
        let height = |v: &Vec10| {
            Pose::new(&v.fixed_rows::<5>(0).into_owned())
                .position(&foot)
                .y
        };
        let mut g = height(&xk);
        let mut t = 0.0;
        let max_ticks = (self.config.limits.max_step_time / period).ceil() as usize;
        for _ in 0..max_ticks {
            let state = State::from_vector(&xk);
            let u = controller.control(t, &state);
            let k_x: SMatrix<f64, 4, 10> =
                central_jacobian(&xk, |v| probe.control(t, &State::from_vector(v)));
            let held = k_x * s;
            let mut aug = |z: &Augmented| augmented_rate(plant, z, &u, &held);
            let mut event = |z: &Augmented| height(&z.fixed_rows::<10>(0).into_owned());
            let mut z = Augmented::zeros();
            z.fixed_rows_mut::<10>(0).copy_from(&xk);
            z.fixed_rows_mut::<100>(10).copy_from_slice(s.as_slice());
            let dz = aug(&z);
            let mut hint = period;
            let adv = integrate::advance(
                Integrator::Rk4 { substeps },
                &mut aug,
                &mut event,
                &z,
                &dz,
                g,
                period,
                &mut hint,
            );
            xk = adv.x.fixed_rows::<10>(0).into_owned();
            s = Mat10::from_column_slice(adv.x.fixed_rows::<100>(10).as_slice());
            t += adv.elapsed;
            g = adv.g;
            let hip = Pose::new(&xk.fixed_rows::<5>(0).into_owned()).position(&plant.geometry.hip);
            if !xk.iter().all(|v| v.is_finite()) || hip.y < self.config.limits.min_hip_height {
                break;
            }
            if adv.event {
                // Saltation onto the guard: the impact time moves with the state.
                let f = state_rate(plant, &xk, &u);
                let mut g_x = SMatrix::<f64, 1, 10>::zeros();
                let j = Pose::new(&xk.fixed_rows::<5>(0).into_owned()).jacobian(&foot);
                for c in 0..5 {
                    g_x[c] = j[(1, c)];
                }
                let projection = Mat10::identity() - f * g_x / (g_x * f)[0];
                let jac = projection * s;
                return Ok((Linearization::new(jac, 1), xk, t));
            }
        }
        Err(PoincareError::Fell(Outcome::Fell {
            step: 0,
            time: t,
            reason: walker_physics::FallReason::Stalled,
        }))
    }

    /// Newton's method on `P(x) - x` from `x0`, with the variational Jacobian, halving the
    /// step when a trial state falls.
    pub fn fixed_point(&self, x0: &Vec10) -> Result<FixedPoint, PoincareError> {
        const MAX_ITERATIONS: usize = 15;
        let mut x = *x0;
        let (mut lin, mut p, mut time) = self.jacobian_variational(&x)?;
        let mut residual = (p - x).norm();
        for iterations in 0..MAX_ITERATIONS {
            if residual < 1e-11 {
                return Ok(FixedPoint {
                    x,
                    step_time_s: time,
                    residual,
                    iterations,
                });
            }
            let fail = PoincareError::NoFixedPoint {
                residual,
                iterations,
            };
            let step = (lin.jacobian - Mat10::identity())
                .lu()
                .solve(&(x - p))
                .ok_or(fail.clone())?;
            // Backtracking: accept the first of 1, 1/2, ..., 1/16 of the step that lowers the
            // residual; none does means no fixed point near here.
            let accepted = (0..5).find_map(|halvings| {
                let trial = x + step * 0.5f64.powi(halvings);
                let (l, pt, tt) = self.jacobian_variational(&trial).ok()?;
                ((pt - trial).norm() < residual).then_some((trial, l, pt, tt))
            });
            let Some(next) = accepted else {
                return Err(fail);
            };
            (x, lin, p, time) = next;
            residual = (p - x).norm();
        }
        Err(PoincareError::NoFixedPoint {
            residual,
            iterations: MAX_ITERATIONS,
        })
    }
}

/// `x' = (q', q'')` of the plant under the held torques.
fn state_rate(plant: &Model, x: &Vec10, u: &Torques) -> Vec10 {
    let s = State::from_vector(x);
    let a = plant.forward_dynamics(&s, u, None);
    let mut d = Vec10::zeros();
    d.fixed_rows_mut::<5>(0).copy_from(&s.dq);
    d.fixed_rows_mut::<5>(5).copy_from(&a);
    d
}

/// The state and sensitivity rates: `x' = f(x, u)`, `S' = f_x S + f_u held`, where `held`
/// is `K_x S(t_k)`, the input's sensitivity frozen at the tick.
fn augmented_rate(
    plant: &Model,
    z: &Augmented,
    u: &Torques,
    held: &SMatrix<f64, 4, 10>,
) -> Augmented {
    let x: Vec10 = z.fixed_rows::<10>(0).into_owned();
    let s = Mat10::from_column_slice(z.fixed_rows::<100>(10).as_slice());
    let f_x: Mat10 = central_jacobian(&x, |v| state_rate(plant, v, u));
    let f_u: SMatrix<f64, 10, 4> = central_jacobian(u, |v| state_rate(plant, &x, v));
    let ds = f_x * s + f_u * held;
    let mut out = Augmented::zeros();
    out.fixed_rows_mut::<10>(0)
        .copy_from(&state_rate(plant, &x, u));
    out.fixed_rows_mut::<100>(10).copy_from_slice(ds.as_slice());
    out
}

/// Central differences of a smooth map at a point (steps ~3e-6 relative): the local
/// derivatives the variational equations need.
fn central_jacobian<const N: usize, const M: usize>(
    x: &SVector<f64, N>,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, M>,
) -> SMatrix<f64, M, N> {
    let mut j = SMatrix::<f64, M, N>::zeros();
    for k in 0..N {
        let h = 3e-6 * (1.0 + x[k].abs());
        let (mut xp, mut xm) = (*x, *x);
        xp[k] += h;
        xm[k] -= h;
        j.set_column(k, &((f(&xp) - f(&xm)) / (2.0 * h)));
    }
    j
}
