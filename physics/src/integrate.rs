//! Time integration of the stance ODE: fixed-step RK4 (the 1 kHz zero-order-hold loop) and
//! an adaptive Dormand–Prince 5(4) pair (analysis), both with event location: when the event
//! function (the swing-foot height) crosses zero downward inside a step, the crossing time is
//! found by the Illinois variant of regula falsi, re-taking the step with shorter lengths
//! from its start, to `EVENT_TIME_TOL`.

use nalgebra::SVector;

/// Impact times are located to this accuracy (s).
pub const EVENT_TIME_TOL: f64 = 1e-12;

/// How the stance phase is integrated between control ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical RK4 with `substeps` equal steps per control period.
    Rk4 { substeps: usize },
    /// Dormand–Prince 5(4) with error control.
    Adaptive { rtol: f64, atol: f64 },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Rk4 { substeps: 1 }
    }
}

/// The outcome of advancing over one interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advance<const N: usize> {
    pub x: SVector<f64, N>,
    /// Time actually advanced (shorter than requested if the event fired).
    pub elapsed: f64,
    /// Whether the interval ended at a zero of the event function.
    pub event: bool,
    /// The event function at `x` (to pass as `g0` of the next interval).
    pub g: f64,
}

/// One classical Runge–Kutta step.
pub fn rk4_step<const N: usize>(
    f: &mut impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k1 = f(x);
    rk4_step_from(f, x, &k1, h)
}

/// One classical Runge–Kutta step given the derivative `k1 = f(x)` the caller already has.
pub fn rk4_step_from<const N: usize>(
    f: &mut impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k2 = f(&(x + k1 * (h / 2.0)));
    let k3 = f(&(x + k2 * (h / 2.0)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// One Dormand–Prince step: the 5th-order solution and the difference to the embedded
/// 4th-order one (the local error estimate).
pub fn dopri_step<const N: usize>(
    f: &mut impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    h: f64,
) -> (SVector<f64, N>, SVector<f64, N>) {
    const A21: f64 = 1.0 / 5.0;
    const A31: f64 = 3.0 / 40.0;
    const A32: f64 = 9.0 / 40.0;
    const A41: f64 = 44.0 / 45.0;
    const A42: f64 = -56.0 / 15.0;
    const A43: f64 = 32.0 / 9.0;
    const A51: f64 = 19372.0 / 6561.0;
    const A52: f64 = -25360.0 / 2187.0;
    const A53: f64 = 64448.0 / 6561.0;
    const A54: f64 = -212.0 / 729.0;
    const A61: f64 = 9017.0 / 3168.0;
    const A62: f64 = -355.0 / 33.0;
    const A63: f64 = 46732.0 / 5247.0;
    const A64: f64 = 49.0 / 176.0;
    const A65: f64 = -5103.0 / 18656.0;
    const B1: f64 = 35.0 / 384.0;
    const B3: f64 = 500.0 / 1113.0;
    const B4: f64 = 125.0 / 192.0;
    const B5: f64 = -2187.0 / 6784.0;
    const B6: f64 = 11.0 / 84.0;
    const E1: f64 = 71.0 / 57600.0;
    const E3: f64 = -71.0 / 16695.0;
    const E4: f64 = 71.0 / 1920.0;
    const E5: f64 = -17253.0 / 339200.0;
    const E6: f64 = 22.0 / 525.0;
    const E7: f64 = -1.0 / 40.0;
    let k1 = f(x);
    let k2 = f(&(x + k1 * (h * A21)));
    let k3 = f(&(x + (k1 * A31 + k2 * A32) * h));
    let k4 = f(&(x + (k1 * A41 + k2 * A42 + k3 * A43) * h));
    let k5 = f(&(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h));
    let k6 = f(&(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h));
    let x5 = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
    let k7 = f(&x5);
    let err = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
    (x5, err)
}

/// Advances `x0` by `dt` (or to the first downward zero of `event` inside it); `dx0` is
/// `f(x0)` and `g0` is `event(x0)`, which the simulator already has.
///
/// A crossing is `event(x_prev) > 0 && event(x_new) <= 0`: a function that starts at or below
/// zero (a swing foot that starts below the ground) must first rise before it can fire.
#[allow(clippy::too_many_arguments)]
pub fn advance<const N: usize>(
    integrator: Integrator,
    f: &mut impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    event: &mut impl FnMut(&SVector<f64, N>) -> f64,
    x0: &SVector<f64, N>,
    dx0: &SVector<f64, N>,
    g0: f64,
    dt: f64,
    h_hint: &mut f64,
) -> Advance<N> {
    let mut x = *x0;
    let mut t = 0.0;
    let mut g = g0;
    match integrator {
        Integrator::Rk4 { substeps } => {
            let n = substeps.max(1);
            let h = dt / n as f64;
            for i in 0..n {
                let xn = if i == 0 {
                    rk4_step_from(f, &x, dx0, h)
                } else {
                    rk4_step(f, &x, h)
                };
                let mut step = |x: &SVector<f64, N>, h: f64| rk4_step(f, x, h);
                let gn = event(&xn);
                if g > 0.0 && gn <= 0.0 {
                    let (tau, xr) = locate(&mut step, event, &x, g, h, gn, xn);
                    return Advance {
                        x: xr,
                        elapsed: t + tau,
                        event: true,
                        g: 0.0,
                    };
                }
                x = xn;
                g = gn;
                t += h;
            }
        }
        Integrator::Adaptive { rtol, atol } => {
            let mut h = h_hint.min(dt).max(1e-9);
            while t < dt {
                let last = dt - t <= h * (1.0 + 1e-12);
                if last {
                    h = dt - t;
                }
                let (xn, err) = dopri_step(f, &x, h);
                let scale = |i: usize| atol + rtol * x[i].abs().max(xn[i].abs());
                let e = (0..N).map(|i| err[i].abs() / scale(i)).fold(0.0, f64::max);
                if !e.is_finite() {
                    return Advance {
                        x: xn,
                        elapsed: t + h,
                        event: false,
                        g: f64::NAN,
                    };
                }
                let factor = (0.9 * e.powf(-0.2)).clamp(0.2, 5.0);
                if e > 1.0 && h > 1e-12 {
                    h *= factor;
                    continue;
                }
                let gn = event(&xn);
                if g > 0.0 && gn <= 0.0 {
                    let mut step = |x: &SVector<f64, N>, h: f64| dopri_step(f, x, h).0;
                    let (tau, xr) = locate(&mut step, event, &x, g, h, gn, xn);
                    return Advance {
                        x: xr,
                        elapsed: t + tau,
                        event: true,
                        g: 0.0,
                    };
                }
                x = xn;
                g = gn;
                t += h;
                if !last {
                    *h_hint = h * factor;
                }
                h = (h * factor).max(1e-9);
                if last {
                    break;
                }
            }
        }
    }
    Advance {
        x,
        elapsed: dt,
        event: false,
        g,
    }
}

/// Illinois regula falsi for the step length `tau` in `(0, h]` at which the event crosses
/// zero, given `g(0) = g0 > 0` and `g(h) = gh <= 0`.
pub fn locate<const N: usize>(
    step: &mut impl FnMut(&SVector<f64, N>, f64) -> SVector<f64, N>,
    event: &mut impl FnMut(&SVector<f64, N>) -> f64,
    x: &SVector<f64, N>,
    g0: f64,
    h: f64,
    gh: f64,
    xh: SVector<f64, N>,
) -> (f64, SVector<f64, N>) {
    let (mut a, mut ga) = (0.0, g0);
    let (mut b, mut gb, mut xb) = (h, gh, xh);
    let mut side = 0;
    for _ in 0..100 {
        if b - a <= EVENT_TIME_TOL || gb == 0.0 {
            break;
        }
        let mut c = b - gb * (b - a) / (gb - ga);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let xc = step(x, c);
        let gc = event(&xc);
        if gc <= 0.0 {
            (b, gb, xb) = (c, gc, xc);
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            (a, ga) = (c, gc);
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
    }
    (b, xb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// A harmonic oscillator: RK4 is 4th order, the adaptive pair meets its tolerance, and a
    /// zero crossing of x is located at t = pi/2 to the event tolerance.
    #[test]
    fn oscillator_orders_and_event_time() {
        let mut f = |x: &Vector2<f64>| Vector2::new(x[1], -x[0]);
        let exact = |t: f64| Vector2::new(t.cos(), -t.sin());
        let err = |h: f64, f: &mut dyn FnMut(&Vector2<f64>) -> Vector2<f64>| {
            let mut g = |x: &Vector2<f64>| f(x);
            let mut x = Vector2::new(1.0, 0.0);
            let n = (1.0 / h).round() as usize;
            for _ in 0..n {
                x = rk4_step(&mut g, &x, h);
            }
            (x - exact(1.0)).norm()
        };
        let ratio = err(0.02, &mut f) / err(0.01, &mut f);
        assert!((ratio - 16.0).abs() < 1.0, "RK4 order ratio {ratio}");

        for integrator in [
            Integrator::Rk4 { substeps: 3000 },
            Integrator::Adaptive {
                rtol: 1e-10,
                atol: 1e-12,
            },
        ] {
            let mut hint = 0.1;
            let mut event = |x: &Vector2<f64>| x[0];
            let x0 = Vector2::new(1.0, 0.0);
            let dx0 = f(&x0);
            let r = advance(
                integrator, &mut f, &mut event, &x0, &dx0, 1.0, 3.0, &mut hint,
            );
            assert!(r.event);
            assert!(
                (r.elapsed - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
                "{integrator:?}: {}",
                r.elapsed
            );
            assert!(r.x[0].abs() < 1e-9);
        }
    }
}
