//! The compliant ground of book §9.6.1 (9.58), Table 9.2: a nonlinear spring-damper in the
//! normal direction and a bristle (LuGre-like) friction model in the tangential direction,
//! which turn the rigid landing impact and the stance contact into smooth forces, so that a
//! stride becomes one ordinary differential equation (the book's robustness study, §9.6).
//!
//! Conventions (read from the text after (9.58)): `z` is the **height** of the leg end
//! above the ground, so `z ≤ 0` in contact and `|z|` is the penetration depth, the book's
//! "z ≤ 0 is the penetration depth"; `ż` is its rate, negative while the leg end sinks in.
//! With these signs the printed normal force pushes up (`+k|z|ⁿ`) and its two damping terms
//! oppose `ż`, as they must. `v` is the leg end's velocity along the ground (`+x`), `d` the
//! bristles' mean deflection (m).
//!
//! Choices where the book is silent or wrong:
//! - **(9.58)'s `sgn(v̇)√|v̇|` is read `sgn(v)√|v|`**: the normal force has the same term in
//!   its own velocity, `sgn(ż)√|ż|`; the model's inputs are velocities (an acceleration
//!   would make the force depend on the acceleration it causes, no longer an ordinary
//!   differential equation as §9.6.1 says the model is); and with `v` the steady sliding
//!   friction coefficient is `ϑᵉ + ϑᶜ|v| + ϑᵈ√|v|`, 0.285 + 0.18|v| + 0.3√|v|, a plausible
//!   rate-strengthening friction.
//! - **The tangential force acts against the sliding**: the printed `F_t = (…)|F_n|` has the
//!   sign of `v` (at steady sliding `d = sgn(v) ϑᵉ/ϑᵃ`); it is the friction magnitude along
//!   the sliding, and the force on the leg end, returned here, is its opposite.
//! - **The normal force never pulls**: where the damping exceeds the spring (the leg end
//!   leaving faster than about `k/λᵃ = 0.28 m/s`) the printed `F_n` is negative; it is clamped at
//!   0, and the friction uses the clamped force (the printed `|F_n|` would give friction from
//!   a pulling contact).
//! - **Out of contact** (`z > 0`, and at `z = 0` where `|z|ⁿ = 0`) both forces are zero, and
//!   the bristle state is held (`ḋ = 0`): the book writes `ḋ` without a contact condition, but
//!   bristles that touch nothing are not dragged; a simulator resets `d` to 0 (unloaded) at
//!   touchdown.
//! - **No NaN for finite inputs**: every intermediate product is saturated at `±f64::MAX`,
//!   so extreme inputs give extreme but finite forces (a simulator's divergence check must
//!   catch those), never `∞ − ∞` or `0 · ∞`.

/// The constants of (9.58), book Table 9.2 (units such that forces are in N with `z` in m,
/// velocities in m/s and `d` in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompliantGround {
    /// λᵃ, the viscous damping of the penetration, N s/m^(n+1): `−λᵃ|z|ⁿ ż`.
    pub damping: f64,
    /// λᵇ, the square-root damping of the penetration, N/(m^n (m/s)^½): `−λᵇ|z|ⁿ sgn(ż)√|ż|`.
    pub sqrt_damping: f64,
    /// k, the stiffness, N/m^n: `k|z|ⁿ`.
    pub stiffness: f64,
    /// n, the exponent of the penetration depth (Hertz-like, 1.5).
    pub exponent: f64,
    /// ϑᵃ, the bristles' stiffness per unit normal force, 1/m.
    pub bristle_stiffness: f64,
    /// ϑᵇ, the bristles' damping per unit normal force, s/m.
    pub bristle_damping: f64,
    /// ϑᶜ, the viscous friction per unit normal force, s/m.
    pub viscous_friction: f64,
    /// ϑᵈ, the square-root friction per unit normal force, (s/m)^½.
    pub sqrt_friction: f64,
    /// ϑᵉ, the bristles' saturation: the Coulomb friction coefficient of steady sliding,
    /// `d → sgn(v) ϑᵉ/ϑᵃ`.
    pub coulomb_friction: f64,
}

/// The contact forces on the leg end and the rate of the bristle state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundReaction {
    /// F_n, up (N), ≥ 0.
    pub normal: f64,
    /// The tangential force on the leg end along `+x` (N): against the sliding.
    pub tangential: f64,
    /// ḋ, the rate of the bristles' mean deflection (m/s).
    pub deflection_rate: f64,
}

impl GroundReaction {
    /// No contact.
    pub const NONE: GroundReaction = GroundReaction {
        normal: 0.0,
        tangential: 0.0,
        deflection_rate: 0.0,
    };
}

impl Default for CompliantGround {
    fn default() -> CompliantGround {
        CompliantGround::book()
    }
}

/// `x` with ±∞ brought back to ±f64::MAX: products and sums of such values are never NaN.
fn saturate(x: f64) -> f64 {
    x.clamp(-f64::MAX, f64::MAX)
}

/// `sgn(x)√|x|` (0 at 0).
fn signed_sqrt(x: f64) -> f64 {
    x.signum() * x.abs().sqrt()
}

impl CompliantGround {
    /// Table 9.2: λᵃ = 9×10⁶, λᵇ = 0.3, k = 25×10⁵, n = 1.5, ϑᵃ = 260, ϑᵇ = 0.6, ϑᶜ = 0.18,
    /// ϑᵈ = 0.3, ϑᵉ = 0.285; "adjusted for a nominal penetration of approximately 3 mm and
    /// to avoid rebound of the leg during the stance phase" (§9.6.1).
    /// book Table 9.2
    pub fn book() -> CompliantGround {
        CompliantGround {
            damping: 9e6,
            sqrt_damping: 0.3,
            stiffness: 25e5,
            exponent: 1.5,
            bristle_stiffness: 260.0,
            bristle_damping: 0.6,
            viscous_friction: 0.18,
            sqrt_friction: 0.3,
            coulomb_friction: 0.285,
        }
    }

    /// The depth (m, positive) at which the spring alone carries `weight` (N):
    /// `k|z|ⁿ = m g`.
    pub fn static_penetration(&self, weight: f64) -> f64 {
        (weight / self.stiffness).powf(1.0 / self.exponent)
    }

    /// The bristles' deflection in steady sliding toward `+x`, ϑᵉ/ϑᵃ (m): where
    /// `ḋ = v − |v| (ϑᵃ/ϑᵉ) d` vanishes.
    pub fn saturated_deflection(&self) -> f64 {
        self.coulomb_friction / self.bristle_stiffness
    }

    /// The forces of (9.58) on a leg end at height `z` (≤ 0 in contact) moving at `z_dot` up
    /// and `v` along the ground, with bristle deflection `d`; see the module's conventions.
    ///
    /// ```text
    /// F_n = max(0, −λᵃ|z|ⁿ ż − λᵇ|z|ⁿ sgn(ż)√|ż| + k|z|ⁿ)
    /// ḋ   = v − |v| (ϑᵃ/ϑᵉ) d
    /// F_t = −(ϑᵃ d + ϑᵇ ḋ + ϑᶜ v + ϑᵈ sgn(v)√|v|) F_n
    /// ```
    /// book (9.58)
    pub fn reaction(&self, z: f64, z_dot: f64, v: f64, d: f64) -> GroundReaction {
        if z >= 0.0 || z.is_nan() {
            return GroundReaction::NONE;
        }
        let depth = saturate((-z).powf(self.exponent));
        let per_depth = saturate(
            saturate(self.stiffness - saturate(self.damping * z_dot))
                - saturate(self.sqrt_damping * signed_sqrt(z_dot)),
        );
        let normal = saturate(depth * per_depth).max(0.0);
        let deflection_rate = saturate(
            v - saturate(saturate(v.abs() * (self.bristle_stiffness / self.coulomb_friction)) * d),
        );
        let coefficient = [
            saturate(self.bristle_stiffness * d),
            saturate(self.bristle_damping * deflection_rate),
            saturate(self.viscous_friction * v),
            self.sqrt_friction * signed_sqrt(v),
        ]
        .into_iter()
        .fold(0.0, |acc, term| saturate(acc + term));
        GroundReaction {
            normal,
            tangential: -saturate(coefficient * normal),
            deflection_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    #[test]
    fn table_9_2_constants() {
        let g = CompliantGround::default();
        assert_eq!(
            [g.damping, g.sqrt_damping, g.stiffness, g.exponent],
            [9e6, 0.3, 2.5e6, 1.5]
        );
        assert_eq!(
            [
                g.bristle_stiffness,
                g.bristle_damping,
                g.viscous_friction,
                g.sqrt_friction,
                g.coulomb_friction
            ],
            [260.0, 0.6, 0.18, 0.3, 0.285]
        );
    }

    /// k z^1.5 = m g: 2.51 mm under RABBIT's 32 kg, 2.76 mm under the 37 kg Table 9.1's
    /// coefficients imply: the "approximately 3 mm" of §9.6.1.
    #[test]
    fn static_penetration_is_about_3_mm() {
        let g = CompliantGround::book();
        for (mass, mm) in [(32.0, 2.5076), (37.0, 2.7624)] {
            let depth = g.static_penetration(mass * G);
            assert!((depth * 1e3 - mm).abs() < 1e-4, "{mass} kg: {depth}");
            let r = g.reaction(-depth, 0.0, 0.0, 0.0);
            assert!((r.normal / (mass * G) - 1.0).abs() < 1e-12);
            assert_eq!(r.tangential, 0.0);
        }
    }

    /// Both damping terms oppose the penetration rate: sinking in (ż < 0) adds force, leaving
    /// (ż > 0) takes it away; the force grows with depth.
    #[test]
    fn damping_opposes_the_penetration_rate() {
        let g = CompliantGround::book();
        let z = -2.5e-3;
        let at_rest = g.reaction(z, 0.0, 0.0, 0.0).normal;
        for rate in [1e-6, 1e-4, 1e-2, 0.1, 0.2] {
            let sinking = g.reaction(z, -rate, 0.0, 0.0).normal;
            let leaving = g.reaction(z, rate, 0.0, 0.0).normal;
            assert!(sinking > at_rest && leaving < at_rest, "{rate}");
            // The printed terms, exactly.
            let expect = (-z).powf(1.5) * (9e6 * rate + 0.3 * rate.sqrt());
            assert!((sinking - at_rest - expect).abs() < 1e-9 * expect.max(1.0));
        }
        assert!(g.reaction(2.0 * z, 0.0, 0.0, 0.0).normal > at_rest);
    }

    /// Leaving faster than k/λᵃ the printed force would pull: it is clamped at 0, and so is
    /// the friction.
    #[test]
    fn the_normal_force_never_pulls() {
        let g = CompliantGround::book();
        let fast = g.stiffness / g.damping * 1.01;
        let r = g.reaction(-2e-3, fast, 0.5, 1e-3);
        assert_eq!((r.normal, r.tangential), (0.0, 0.0));
        assert!(g.reaction(-2e-3, 0.99 * fast, 0.5, 1e-3).normal > 0.0);
    }

    #[test]
    fn no_force_out_of_contact() {
        let g = CompliantGround::book();
        for z in [0.0, 1e-300, 1e-9, 0.1, 1e300] {
            for (dz, v, d) in [(-1.0, 2.0, 1e-3), (0.0, 0.0, 0.0), (3.0, -1.0, -1e-3)] {
                assert_eq!(g.reaction(z, dz, v, d), GroundReaction::NONE, "{z}");
            }
        }
    }

    /// The friction acts against the sliding, from fresh bristles (d = 0) to saturated ones;
    /// and steady sliding has the coefficient
    /// ϑᵉ + ϑᶜ|v| + ϑᵈ√|v| (the reading sgn(v)√|v| of the printed sgn(v̇)√|v̇|), odd in v.
    #[test]
    fn friction_opposes_sliding() {
        let g = CompliantGround::book();
        let z = -g.static_penetration(32.0 * G);
        let ds = g.saturated_deflection();
        for v in [1e-6, 1e-3, 0.1, 1.0, 3.0] {
            for sign in [1.0, -1.0] {
                let v = sign * v;
                for d in [0.0, 0.5 * ds * sign, ds * sign] {
                    let r = g.reaction(z, 0.0, v, d);
                    assert!(r.tangential * v < 0.0, "v {v}, d {d}: {r:?}");
                }
                let steady = g.reaction(z, 0.0, v, ds * sign);
                assert!(steady.deflection_rate.abs() < 1e-15);
                let mu = 0.285 + 0.18 * v.abs() + 0.3 * v.abs().sqrt();
                assert!((-steady.tangential / (steady.normal * sign) - mu).abs() < 1e-12);
            }
        }
        // Sticking: no sliding and no deflection, no friction; a deflected bristle pulls back.
        assert_eq!(g.reaction(z, 0.0, 0.0, 0.0).tangential, 0.0);
        assert!(g.reaction(z, 0.0, 0.0, 0.5 * ds).tangential < 0.0);
    }

    /// ḋ = v − |v| (ϑᵃ/ϑᵉ) d saturates: from d = 0 at a constant v, d rises to ϑᵉ/ϑᵃ
    /// (1.096 mm) as `ϑᵉ/ϑᵃ (1 − exp(−ϑᵃ/ϑᵉ · |v| t))` without overshoot, and relaxes back
    /// toward it from beyond.
    #[test]
    fn the_bristles_saturate() {
        let g = CompliantGround::book();
        let ds = g.saturated_deflection();
        assert!((ds - 0.285 / 260.0).abs() < 1e-18);
        let z = -2.5e-3;
        let v = 0.5;
        let rate = |d: f64| g.reaction(z, 0.0, v, d).deflection_rate;
        let (mut d, h) = (0.0, 1e-5);
        for k in 1..=2000 {
            let k1 = rate(d);
            let k2 = rate(d + 0.5 * h * k1);
            let k3 = rate(d + 0.5 * h * k2);
            let k4 = rate(d + h * k3);
            d += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            let t = k as f64 * h;
            let exact = ds * (1.0 - (-(260.0 / 0.285) * v * t).exp());
            assert!((d - exact).abs() < 1e-12 && d < ds, "t {t}: {d} vs {exact}");
        }
        assert!((d / ds - 1.0).abs() < 1e-3);
        assert!(rate(1.5 * ds) < 0.0 && rate(-1.5 * ds) > 0.0);
    }

    /// Finite, non-negative normal force for any finite input, extreme ones included.
    #[test]
    fn finite_for_extreme_inputs() {
        let g = CompliantGround::book();
        let values = [
            -f64::MAX,
            -1e300,
            -1e10,
            -1.0,
            -1e-300,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            1e-300,
            1.0,
            1e10,
            1e300,
            f64::MAX,
        ];
        for z in values {
            for dz in values {
                for v in values {
                    for d in values {
                        let r = g.reaction(z, dz, v, d);
                        assert!(
                            r.normal.is_finite()
                                && r.normal >= 0.0
                                && r.tangential.is_finite()
                                && r.deflection_rate.is_finite(),
                            "z {z}, ż {dz}, v {v}, d {d}: {r:?}"
                        );
                    }
                }
            }
        }
    }
}
