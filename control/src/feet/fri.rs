//! The Poincaré map of a flat-footed gait under FRI control (book §11.2–11.3) in the book's
//! coordinates: the angular momentum about the FRI point, `σ_FRI`, and `ζ_FRI = σ_FRI² / 2`.
//!
//! Our momenta are clockwise, as §11.4's simulations measure them ("so that forward motion
//! corresponds to positive angular momentum"): `σ_a = (D q')_ankle` turns the robot above
//! the ankle forward. On the flat phase's zero dynamics the centre of mass moves as
//! `p_cm' = λ^a(θ_a) σ_a` (11.1), and the momentum about the FRI point is
//! `σ_FRI = γ_2(θ_a) σ_a` (11.7), where (11.5c), written counter-clockwise, becomes
//! `γ_2 = 1 − m (p_a^h − p_FRI^d) λ_y^a + m p_a^v λ_x^a` clockwise, the ankle at
//! `(p_a^h, p_a^v)` from the toe. [`super::orbit`] solves the flat phase in `ζ_a` as
//! `ζ_a(θ) = P(θ) ζ_a+ + R(θ)`; so in `ζ_FRI = γ_2² ζ_a`:
//! - `δ_FRI(θ)² = P(θ) γ_2(θ)² / γ_2(θ_a+)²` and `V_{Z_a}^{FRI}(θ) = −γ_2(θ)² R(θ)` (11.15);
//! - the impact, `ζ_FRI+ = (δ_FRI^FRI)² ζ_FRI-` (11.29) with
//!   `(δ_FRI^FRI)² = (δ_a^a)² γ_2(θ_a+)² / γ_2(θ_a-)²` ((10.37), (11.19), (11.28));
//! - the map (11.30), its fixed point (11.31) and its slope `δ_FRI(θ_a-)² (δ_FRI^FRI)²`;
//! - `V̄^max` (11.18) and the least `ζ_FRI-` that completes a step, `V̄^max / (δ_FRI^FRI)²`.
//!
//! The book's own route to `δ_FRI` is (11.16a) with `κ_3FRI / κ_1FRI` of (11.12), clockwise
//! `+m p_FRI^d' λ_y^a / γ_2` ((11.12c) has the minus sign of the counter-clockwise
//! convention); the tests check that it gives the same number.

use super::orbit::{Orbit, flat_profile};
use super::{AnkleLaw, FeetGait};
use nalgebra::DVector;
use walker_physics::feet::Feet;

/// The map of a flat-footed FRI gait in the book's coordinates (see the module's
/// documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct FriMap {
    /// `V_{Z_a}^{FRI}(θ_a-)` (kg m²/s)².
    pub v_minus: f64,
    /// `δ_FRI(θ_a-)²`.
    pub delta_fri_squared: f64,
    /// `(δ_FRI^FRI)²`.
    pub delta_impact_squared: f64,
    /// The fixed point `ζ_FRI*` (11.31), (kg m²/s)².
    pub zeta: f64,
    /// The slope `δ_FRI(θ_a-)² (δ_FRI^FRI)²`.
    pub slope: f64,
    /// `V̄^max` (11.18).
    pub v_max: f64,
    /// `V̄^max / (δ_FRI^FRI)²`: the least `ζ_FRI-` from which a step is completed.
    pub least_zeta: f64,
    /// The walking speed on the orbit (m/s), and whether the orbit exists.
    pub speed: f64,
    pub exists: bool,
    /// `θ_a`, `γ_2` and `δ_FRI²` along the flat phase.
    pub theta: Vec<f64>,
    pub gamma2: Vec<f64>,
    pub delta_squared: Vec<f64>,
}

/// `λ^a = J_cm λ / I_a`, the centre of mass's velocity per unit `σ_a` (11.1).
pub fn com_per_momentum(
    model: &Feet,
    q: &DVector<f64>,
    lambda: &DVector<f64>,
    inertia: f64,
) -> (f64, f64) {
    let v = model.tree.centre_of_mass_jacobian(q) * lambda / inertia;
    (v[0], v[1])
}

impl FriMap {
    /// The map of `gait`, a flat-footed gait under the FRI law, sampled at `n + 1` phases.
    /// `None` if the gait rolls, has another law, or its orbit is undefined.
    pub fn new(model: &Feet, gait: &FeetGait, n: usize) -> Option<FriMap> {
        let AnkleLaw::Fri { start, end } = gait.ankle_law else {
            return None;
        };
        if gait.rolls() {
            return None;
        }
        let orbit = Orbit::new(model, gait, n)?;
        let flat = flat_profile(model, gait, n)?;
        let m = model.tree.mass();
        let (ph, pv) = (model.ankle.x, model.ankle.y);
        let gamma2: Vec<f64> = flat
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = i as f64 / n as f64;
                let fri = start + s * (end - start);
                let (lx, ly) = com_per_momentum(model, &p.on.q, &p.on.lambda, p.inertia);
                1.0 - m * (ph - fri) * ly + m * pv * lx
            })
            .collect();
        let (g_plus, g_minus) = (gamma2[0], gamma2[n]);
        let delta_squared: Vec<f64> = flat
            .iter()
            .zip(&gamma2)
            .map(|(p, g)| p.gain * g * g / (g_plus * g_plus))
            .collect();
        let v: Vec<f64> = flat
            .iter()
            .zip(&gamma2)
            .map(|(p, g)| -g * g * p.offset)
            .collect();
        let delta_impact_squared = orbit.delta_ua.powi(2) * (g_plus / g_minus).powi(2);
        let v_max = v
            .iter()
            .zip(&delta_squared)
            .map(|(v, d)| v / d)
            .fold(f64::NEG_INFINITY, f64::max);
        let slope = delta_squared[n] * delta_impact_squared;
        Some(FriMap {
            v_minus: v[n],
            delta_fri_squared: delta_squared[n],
            delta_impact_squared,
            // (11.31).
            zeta: -v[n] / (1.0 - slope),
            slope,
            v_max,
            least_zeta: v_max / delta_impact_squared,
            speed: orbit.speed,
            exists: orbit.exists,
            theta: flat.iter().map(|p| p.on.theta).collect(),
            gamma2,
            delta_squared,
        })
    }
}
