//! The closed-form stride map of running (book Theorem 9.2–9.4, (9.31)–(9.44), proof in
//! App. C.5.1): when the flight controller lands every stride in the same configuration on
//! the stance zero-dynamics manifold, a whole stride (stance, take-off, ballistic flight,
//! landing impact) reduces to a scalar map of ζ = σ²/2 at take-off, fixed by five numbers
//! α, β, χ, V_zero(θ⁻) and V^max.
//!
//! Signs: the book's σ₁ is the angular momentum about the stance leg end, positive clockwise,
//! for a robot running toward +x (book Remark 3.9). The project's σ
//! ([`conjugate_momentum`](crate::gait::hzd::conjugate_momentum), `σ = −(D q')_5`) is minus
//! the counter-clockwise angular momentum about the stance foot, that is the same clockwise
//! angular momentum, and the project also moves toward +x with `y` up. So σ₁ = σ, the book's `x_cm`, `y_cm`, λ_x, λ_y are the
//! project's (centre of mass relative to the stance leg end), and the book's formulas apply
//! unchanged; ζ = σ²/2 would be the same under either sign anyway.

use crate::gait::Gait;
use crate::gait::hzd::on_manifold;
use crate::gait::zero_dynamics::ZeroDynamics;
use walker_physics::Model;
use walker_physics::kinematics::Pose;

/// Phase samples of the stance zero dynamics used for V_zero(θ⁻) and V^max. [`ZeroDynamics`]
/// integrates by the trapezoidal rule; V_zero(θ⁻) is its Richardson extrapolation from this
/// grid and the one of every other sample (Simpson's rule, error O(h⁴)).
pub const ZERO_DYNAMICS_SAMPLES: usize = 2001;

/// On which side of the new stance leg end the centre of mass lands: `sgn(x_cm^{s+})` of
/// book (9.34). The book assumes `Behind` (x_cm^{s+} < 0, the normal case of running
/// forward) and prints (9.32b), (9.36) and (9.41) for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandingSide {
    /// x_cm^{s+} < 0: the centre of mass is behind the landing leg end.
    Behind,
    /// x_cm^{s+} ≥ 0.
    Ahead,
}

impl LandingSide {
    /// The side of a landing with the centre of mass at `x_cm_plus` from the leg end.
    pub fn of(x_cm_plus: f64) -> LandingSide {
        if x_cm_plus < 0.0 {
            LandingSide::Behind
        } else {
            LandingSide::Ahead
        }
    }

    /// `sgn(x_cm^{s+})` of (9.34), −1 or +1.
    pub fn sign(self) -> f64 {
        match self {
            LandingSide::Behind => -1.0,
            LandingSide::Ahead => 1.0,
        }
    }
}

/// The five numbers of the closed-form stride map (book Theorem 9.2–9.3, Table 9.1's columns
/// α, β, χ, V_zero(θ⁻), V^max), plus the landing side of (9.34).
///
/// Units: α in (kg m²/s)² (it sits under the root with (βσ)²), β and χ dimensionless,
/// V in (kg m²/s)² like ζ = σ²/2. Table 9.1 prints β in units of 10⁻².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrideMapCoefficients {
    /// α (9.33a) = −2 m² g (x_cm^{s+})² (y_cm^{s+} − y_cm^{s−}): positive when the centre of
    /// mass lands lower than it took off.
    pub alpha: f64,
    /// β (9.33b) = m x_cm^{s+} λ_y(q_0^{s−}).
    pub beta: f64,
    /// χ (9.33c) = 1 + m x_cm^{s−} λ_y + m (y_cm^{s+} − y_cm^{s−}) λ_x.
    pub chi: f64,
    /// V_zero(θ⁻) (9.13): the stance potential at take-off (ζ⁻ = ζ⁺ − V_zero(θ⁻)).
    pub v_zero_minus: f64,
    /// V^max (9.40): the stance potential's maximum over the stance phase.
    pub v_zero_max: f64,
    /// sgn(x_cm^{s+}) of (9.34).
    pub landing: LandingSide,
}

/// What the closed form says of a stride map: its fixed point, slope there and domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedForm {
    /// ζ* (9.43), the fixed point of ρ: ζ = σ²/2 at take-off on the periodic orbit.
    pub zeta_star: f64,
    /// μ = dρ/dζ(ζ*) (9.44): exponentially stable when |μ| < 1 (Corollary 9.1).
    pub mu: f64,
    /// The least ζ above which every ζ is in the domain D_ρ (9.39); Table 9.1's ζ_min.
    pub zeta_min: f64,
    /// Υ (9.42), the discriminant of the fixed-point quadratic.
    pub upsilon: f64,
    /// (χ − |β|)², the limit of dρ/dζ as ζ → ∞ (Corollary 9.2(c), Theorem 9.4 hypothesis 1);
    /// the column Table 9.1 heads "χ − |β|".
    pub slope_at_infinity: f64,
}

/// Why a stride map has no closed-form fixed point.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StrideMapError {
    #[error(
        "the fixed-point discriminant Υ = {upsilon} of book (9.42) is negative: no fixed point"
    )]
    NegativeDiscriminant { upsilon: f64 },
    #[error(
        "the fixed-point equation of book (9.43) is degenerate: ((χ+β)²−1)((χ−β)²−1) = 0 (χ = {chi}, β = {beta})"
    )]
    Degenerate { chi: f64, beta: f64 },
    #[error(
        "no flight phase: the centre of mass would land higher than it takes off (α ≤ 0) while moving down at take-off (λ_y ≤ 0; book Remark 9.1(5))"
    )]
    NoFlight,
    #[error("the domain (9.39) is empty: δ_e(ζ) never exceeds V^max = {v_zero_max}")]
    EmptyDomain { v_zero_max: f64 },
    #[error(
        "no fixed point in the domain (9.39): the roots {roots:?} of (9.43) are not fixed points of ρ above ζ_min = {zeta_min}"
    )]
    NoFixedPointInDomain { roots: [f64; 2], zeta_min: f64 },
}

/// The two roots of `a x² + b x + c = 0` with `a ≠ 0` and a non-negative discriminant `disc`,
/// in the order (−√, +√) for `a > 0`.
fn roots(a: f64, b: f64, disc: f64) -> [f64; 2] {
    let r = disc.max(0.0).sqrt();
    [(-b - r) / (2.0 * a), (-b + r) / (2.0 * a)]
}

impl StrideMapCoefficients {
    /// `a = χ² + β²`, the coefficient of ζ in δ_e (9.36).
    fn a(&self) -> f64 {
        self.chi * self.chi + self.beta * self.beta
    }

    /// `2αζ + (2βζ)²`, the radicand of (9.36) and (9.41); its sign is the second condition of
    /// the domain (9.39).
    pub fn radicand(&self, zeta: f64) -> f64 {
        2.0 * self.alpha * zeta + (2.0 * self.beta * zeta).powi(2)
    }

    /// The restricted impact map δ(σ⁻) = σ⁺ (Theorem 9.2), in the signed form of Remark 9.1
    /// (9.34), `χσ + sgn(x_cm^{s+}) √((βσ)² + α)`, which is (9.32b) when the centre of mass
    /// lands behind the leg end. It holds for any sign of σ⁻: the root is
    /// `|m x_cm^{s+}|·|ẏ_cm|` at landing (book C.59–C.60). NaN when `(βσ)² + α < 0` (the
    /// centre of mass never comes down to the landing height).
    /// book (9.32b), (9.34)
    pub fn delta(&self, sigma: f64) -> f64 {
        self.chi * sigma + self.landing.sign() * ((self.beta * sigma).powi(2) + self.alpha).sqrt()
    }

    /// δ in energy form, ζ⁺ = δ(σ⁻)²/2 for ζ = (σ⁻)²/2, σ⁻ > 0:
    /// `(χ² + β²)ζ + sgn(x_cm^{s+}) χ √(2αζ + (2βζ)²) + α/2` (the book prints the
    /// `Behind` case, a minus sign). NaN outside the radicand's domain.
    /// book (9.36)
    pub fn delta_e(&self, zeta: f64) -> f64 {
        self.a() * zeta
            + self.landing.sign() * self.chi * self.radicand(zeta).sqrt()
            + 0.5 * self.alpha
    }

    /// The restricted Poincaré map of a stride, ζ at take-off to ζ at the next take-off:
    /// the landing gives δ_e(ζ), the stance then loses V_zero(θ⁻) (conservation of the
    /// stance zero dynamics' pseudo-energy, C.61).
    /// book (9.38)
    pub fn rho(&self, zeta: f64) -> f64 {
        self.delta_e(zeta) - self.v_zero_minus
    }

    /// dρ/dζ = dδ_e/dζ = `(χ² + β²) + sgn(x_cm^{s+}) χ (α + 4β²ζ) / √(2αζ + (2βζ)²)`.
    /// book (9.41)
    pub fn rho_slope(&self, zeta: f64) -> f64 {
        self.a()
            + self.landing.sign() * self.chi * (self.alpha + 4.0 * self.beta * self.beta * zeta)
                / self.radicand(zeta).sqrt()
    }

    /// Whether a take-off with σ⁻ > 0 is followed by a flight of positive duration (book
    /// Remark 9.1(5), C.58): always when the centre of mass lands lower than it took off
    /// (α > 0); otherwise only if it moves up at take-off, λ_y > 0, which is
    /// `sgn(β) = sgn(x_cm^{s+})` since β = m x_cm^{s+} λ_y (and then for ζ with a
    /// non-negative radicand).
    pub fn flies(&self) -> bool {
        self.alpha > 0.0 || self.beta * self.landing.sign() > 0.0
    }

    /// Whether ζ is in the domain D_ρ: ζ > 0, the radicand non-negative, and the landing
    /// leaves enough energy to cross the stance potential's peak, δ_e(ζ) > V^max; with the
    /// positive flight time of Remark 9.1(5) ([`Self::flies`]), which (9.39) leaves implicit.
    /// book (9.39), (9.40)
    pub fn in_domain(&self, zeta: f64) -> bool {
        self.flies()
            && zeta > 0.0
            && self.radicand(zeta) >= 0.0
            && self.delta_e(zeta) - self.v_zero_max > 0.0
    }

    /// The least ζ_min such that every ζ > ζ_min is in D_ρ (9.39): Table 9.1's column
    /// ("if ζ > ζ_min, then ζ ∈ D_ρ").
    ///
    /// δ_e(ζ) = V^max is a quadratic in ζ once the root is isolated and squared; of its roots
    /// those that solve the unsquared equation are crossings of V^max, and ζ_min is the
    /// largest. With δ_e(0) = α/2 > V^max there is also an interval (0, r₁) in D_ρ below the
    /// crossings: there δ(σ) < 0, a landing that sends the robot backward over the stance
    /// (with α ≥ 0, dδ/dσ ≥ χ − |β| > 0, so δ changes sign only at the minimum of δ_e),
    /// which is not running; it is left out. No flight (Remark 9.1(5)) is an error. Without
    /// any crossing the domain is the radicand's (from 0, or from −α/(2β²) when α < 0) if
    /// δ_e > V^max there, else empty.
    /// book (9.39), (9.40)
    pub fn zeta_min(&self) -> Result<f64, StrideMapError> {
        if !self.flies() {
            return Err(StrideMapError::NoFlight);
        }
        let a = self.a();
        let c = 0.5 * self.alpha - self.v_zero_max;
        let chi2 = self.chi * self.chi;
        // (a ζ + c)² = χ² (2αζ + 4β²ζ²)
        let qa = a * a - 4.0 * chi2 * self.beta * self.beta;
        let qb = 2.0 * a * c - 2.0 * chi2 * self.alpha;
        let qc = c * c;
        let edge = if self.alpha >= 0.0 || self.beta == 0.0 {
            0.0
        } else {
            -self.alpha / (2.0 * self.beta * self.beta)
        };
        let candidates: Vec<f64> = if qa.abs() > 1e-300 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                vec![]
            } else {
                roots(qa, qb, disc).to_vec()
            }
        } else if qb != 0.0 {
            vec![-qc / qb]
        } else {
            vec![]
        };
        let crossing = |z: f64| {
            let scale = (a * z).abs().max(c.abs()).max(1.0);
            z >= edge
                && z > 0.0
                && self.radicand(z) >= 0.0
                && (self.delta_e(z) - self.v_zero_max).abs() <= 1e-9 * scale
        };
        match candidates
            .into_iter()
            .filter(|&z| crossing(z))
            .fold(None, |m: Option<f64>, z| Some(m.map_or(z, |m| m.max(z))))
        {
            Some(z) => Ok(z),
            None if self.in_domain(edge + 1.0) => Ok(edge),
            None => Err(StrideMapError::EmptyDomain {
                v_zero_max: self.v_zero_max,
            }),
        }
    }

    /// The discriminant Υ of the fixed-point quadratic (ρ(ζ) = ζ with the root isolated and
    /// squared): `4χ² (χ²α² + (α − 2V)(α − αχ² − 2β²V))`, V = V_zero(θ⁻).
    /// book (9.42)
    pub fn upsilon(&self) -> f64 {
        let (chi2, al, v) = (self.chi * self.chi, self.alpha, self.v_zero_minus);
        4.0 * chi2
            * (chi2 * al * al
                + (-2.0 * v + al) * (-al * chi2 + al - 2.0 * self.beta * self.beta * v))
    }

    /// The two roots of the fixed-point quadratic,
    /// `((χ²+β²−1)(2V − α) + 2χ²α ∓ √Υ) / (2((χ+β)²−1)((χ−β)²−1))`: the first (−√Υ) is the
    /// book's ζ* (9.43).
    /// book (9.42), (9.43)
    pub fn fixed_point_roots(&self) -> Result<[f64; 2], StrideMapError> {
        if !self.flies() {
            return Err(StrideMapError::NoFlight);
        }
        let upsilon = self.upsilon();
        if upsilon < 0.0 {
            return Err(StrideMapError::NegativeDiscriminant { upsilon });
        }
        let (chi, beta) = (self.chi, self.beta);
        let den = 2.0 * ((chi + beta).powi(2) - 1.0) * ((chi - beta).powi(2) - 1.0);
        if den == 0.0 {
            return Err(StrideMapError::Degenerate { chi, beta });
        }
        let num = (self.a() - 1.0) * (2.0 * self.v_zero_minus - self.alpha)
            + 2.0 * chi * chi * self.alpha;
        let r = upsilon.sqrt();
        Ok([(num - r) / den, (num + r) / den])
    }

    /// Whether ζ solves ρ(ζ) = ζ itself, not only its squared form (squaring admits the root
    /// of the opposite sign of the square root).
    fn is_fixed_point(&self, zeta: f64) -> bool {
        if !(zeta > 0.0 && self.radicand(zeta) >= 0.0) {
            return false;
        }
        let scale = (self.a() * zeta)
            .abs()
            .max(zeta)
            .max(self.v_zero_minus.abs())
            .max(self.alpha.abs())
            .max(1.0);
        (self.rho(zeta) - zeta).abs() <= 1e-9 * scale
    }

    /// The fixed point ζ* of ρ in the domain: the book's root (9.43) when it is one, else the
    /// quadratic's other root if that one is. The book derives (9.43) for a centre of mass
    /// landing behind the leg end; squaring admits a root of ρ(ζ) = ζ with the other sign of
    /// the square root, so each root is checked against ρ itself rather than assumed.
    /// book (9.43)
    pub fn fixed_point(&self) -> Result<f64, StrideMapError> {
        let roots = self.fixed_point_roots()?;
        let zeta_min = self.zeta_min()?;
        roots
            .into_iter()
            .find(|&z| self.is_fixed_point(z) && z > zeta_min)
            .ok_or(StrideMapError::NoFixedPointInDomain { roots, zeta_min })
    }

    /// μ = dρ/dζ at ζ*: the fixed point is exponentially stable if and only if |μ| < 1.
    /// book (9.44)
    pub fn mu(&self, zeta_star: f64) -> f64 {
        self.rho_slope(zeta_star)
    }

    /// (χ − |β|)², lim dρ/dζ as ζ → ∞: hypothesis 1 of Theorem 9.4 is that it is below 1.
    /// Corollary 9.2(c) prints `χ − |β|²` and Table 9.1 heads the column `χ − |β|`; the limit
    /// of (9.41) is the square, and the table's numbers are the square.
    /// book (9.41), Corollary 9.2(c)
    pub fn slope_at_infinity(&self) -> f64 {
        (self.chi - self.beta.abs()).powi(2)
    }

    /// Everything the closed form says: ζ* (9.43), μ (9.44), ζ_min (9.39), Υ (9.42).
    pub fn closed_form(&self) -> Result<ClosedForm, StrideMapError> {
        let zeta_star = self.fixed_point()?;
        Ok(ClosedForm {
            zeta_star,
            mu: self.mu(zeta_star),
            zeta_min: self.zeta_min()?,
            upsilon: self.upsilon(),
            slope_at_infinity: self.slope_at_infinity(),
        })
    }
}

/// The centre of mass at both ends of a running stance phase, relative to the stance leg end
/// (book Theorem 9.2: `(x_cm^{s+}; y_cm^{s+})` at landing, `(x_cm^{s−}; y_cm^{s−})` at
/// take-off), and its velocity per unit σ at take-off, `(λ_x; λ_y)` (9.14)–(9.15): what
/// α, β and χ are made of (Table 9.1's columns x, y, λ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceEnds {
    /// m_tot (kg).
    pub total_mass: f64,
    /// g₀ (m/s²).
    pub gravity: f64,
    /// x_cm^{s+} (m), at the beginning of stance (just after landing).
    pub x_cm_plus: f64,
    /// y_cm^{s+} (m).
    pub y_cm_plus: f64,
    /// x_cm^{s−} (m), at the end of stance (take-off).
    pub x_cm_minus: f64,
    /// y_cm^{s−} (m).
    pub y_cm_minus: f64,
    /// λ_x(q_0^{s−}) (1/(kg m)): ẋ_cm^{s−} = λ_x σ⁻ (9.15).
    pub lambda_x: f64,
    /// λ_y(q_0^{s−}) (1/(kg m)): ẏ_cm^{s−} = λ_y σ⁻ (9.15).
    pub lambda_y: f64,
}

impl StanceEnds {
    /// α = −2 m² g (x_cm^{s+})² (y_cm^{s+} − y_cm^{s−}).
    /// book (9.33a)
    pub fn alpha(&self) -> f64 {
        -2.0 * self.total_mass.powi(2)
            * self.gravity
            * self.x_cm_plus.powi(2)
            * (self.y_cm_plus - self.y_cm_minus)
    }

    /// β = m x_cm^{s+} λ_y.
    /// book (9.33b)
    pub fn beta(&self) -> f64 {
        self.total_mass * self.x_cm_plus * self.lambda_y
    }

    /// χ = 1 + m x_cm^{s−} λ_y + m (y_cm^{s+} − y_cm^{s−}) λ_x.
    /// book (9.33c)
    pub fn chi(&self) -> f64 {
        1.0 + self.total_mass * self.x_cm_minus * self.lambda_y
            + self.total_mass * (self.y_cm_plus - self.y_cm_minus) * self.lambda_x
    }

    /// The stride map's coefficients with the stance potential's V_zero(θ⁻) and V^max.
    pub fn coefficients(&self, v_zero_minus: f64, v_zero_max: f64) -> StrideMapCoefficients {
        StrideMapCoefficients {
            alpha: self.alpha(),
            beta: self.beta(),
            chi: self.chi(),
            v_zero_minus,
            v_zero_max,
            landing: LandingSide::of(self.x_cm_plus),
        }
    }
}

/// The stance ends of a gait read as the stance phase of a running gait: the Bézier virtual
/// constraints from θ⁺ (the post-landing configuration q_0^{s+} = q(θ⁺) on the manifold) to
/// θ⁻ (the take-off configuration q_0^{s−} = q(θ⁻)); the two need not be relabelings of each
/// other, since a flight phase separates them. On the manifold q' = λ(θ) θ' and
/// σ = I(θ) θ', so the centre of mass moves at `J_cm λ / I` per unit σ.
pub fn stance_ends(model: &Model, gait: &Gait) -> StanceEnds {
    let m = model.total_mass();
    let mu = model.first_moments() / m;
    let (q_plus, _) = on_manifold(gait, gait.theta_plus);
    let (q_minus, lambda) = on_manifold(gait, gait.theta_minus);
    let inertia = -(model.mass_matrix(&q_minus) * lambda)[4];
    let plus = Pose::new(&q_plus).position(&mu);
    let pose_minus = Pose::new(&q_minus);
    let minus = pose_minus.position(&mu);
    let per_sigma = pose_minus.velocity(&mu, &(lambda / inertia));
    StanceEnds {
        total_mass: m,
        gravity: model.params.gravity,
        x_cm_plus: plus.x,
        y_cm_plus: plus.y,
        x_cm_minus: minus.x,
        y_cm_minus: minus.y,
        lambda_x: per_sigma.x,
        lambda_y: per_sigma.y,
    }
}

/// The coefficients of the stride map of a gait read as a running stance phase (see
/// [`stance_ends`]): α, β, χ from (9.33), V_zero(θ⁻) (9.13) and V^max (9.40) from the
/// stance zero dynamics ([`ZeroDynamics`]; its walking impact δ_zero is not used).
/// V^max is the largest sample of [`ZERO_DYNAMICS_SAMPLES`].
pub fn coefficients_of(model: &Model, gait: &Gait) -> StrideMapCoefficients {
    let fine = ZeroDynamics::new(model, gait, ZERO_DYNAMICS_SAMPLES);
    let coarse = ZeroDynamics::new(model, gait, ZERO_DYNAMICS_SAMPLES.div_ceil(2));
    let v_zero_minus = (4.0 * fine.v_zero_minus - coarse.v_zero_minus) / 3.0;
    stance_ends(model, gait).coefficients(v_zero_minus, fine.v_zero_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use walker_physics::kinematics::center_of_mass;
    use walker_physics::{Config, Rates, State, Vec2};

    /// One row of book Table 9.1 in SI units (the table prints x, y in cm, λ_x in 10⁻²,
    /// λ_y in 10⁻³, β in 10⁻²; V and ζ in (kg m²/s)²).
    struct Row {
        speed: f64,
        ends: StanceEnds,
        coefficients: StrideMapCoefficients,
        zeta_min: f64,
        zeta_star: f64,
        mu: f64,
        /// The column headed "χ − |β|".
        last: f64,
    }

    /// Table 9.1 as printed: v, V(θ⁻), V^max, x⁺, y⁺, x⁻, y⁻ (cm), λ_x (10⁻²), λ_y (10⁻³),
    /// α, β (10⁻²), χ, ζ_min, ζ*, μ, "χ − |β|".
    #[rustfmt::skip]
    const TABLE_9_1: [[f64; 16]; 10] = [
        [0.50, -66.0, 21.0, -6.8, 62.4, 14.0, 69.8, 3.74, 5.4, 9.12, -1.37, 0.926, 53.0, 151.0, 0.695, 0.832],
        [0.75, -114.0, 36.0, -8.8, 62.1, 18.4, 68.8, 3.83, 3.3, 14.26, -1.07, 0.926, 88.0, 275.0, 0.708, 0.838],
        [1.00, -168.0, 54.0, -10.9, 61.5, 22.6, 67.5, 3.95, 2.3, 19.04, -0.92, 0.931, 125.0, 434.0, 0.729, 0.850],
        [1.25, -219.0, 74.0, -12.9, 60.5, 26.4, 65.7, 4.09, 2.0, 23.34, -0.96, 0.940, 164.0, 615.0, 0.754, 0.866],
        [1.50, -258.0, 100.0, -15.1, 59.3, 29.6, 63.8, 4.27, 2.3, 27.33, -1.29, 0.955, 206.0, 801.0, 0.785, 0.887],
        [1.75, -274.0, 134.0, -17.7, 58.1, 32.3, 61.7, 4.48, 3.0, 30.84, -1.99, 0.976, 253.0, 982.0, 0.826, 0.914],
        [2.00, -285.0, 167.0, -20.1, 56.7, 34.6, 59.7, 4.69, 3.3, 32.77, -2.47, 0.990, 294.0, 1162.0, 0.856, 0.932],
        [2.25, -306.0, 123.0, -17.5, 55.6, 34.0, 59.1, 4.78, 3.9, 29.56, -2.52, 0.986, 231.0, 1327.0, 0.859, 0.922],
        [2.50, -309.0, 81.0, -14.4, 54.7, 32.5, 59.0, 4.85, 5.0, 23.69, -2.66, 0.984, 161.0, 1503.0, 0.870, 0.916],
        [2.75, -260.0, 70.0, -13.2, 55.2, 29.8, 58.6, 4.91, 5.0, 15.91, -2.45, 0.994, 127.0, 1729.0, 0.908, 0.940],
    ];

    /// The rows, with the table's own α, β, χ (and the ends at a given mass).
    fn table(mass: f64) -> Vec<Row> {
        TABLE_9_1
            .iter()
            .map(|r| Row {
                speed: r[0],
                ends: StanceEnds {
                    total_mass: mass,
                    gravity: 9.81,
                    x_cm_plus: r[3] * 1e-2,
                    y_cm_plus: r[4] * 1e-2,
                    x_cm_minus: r[5] * 1e-2,
                    y_cm_minus: r[6] * 1e-2,
                    lambda_x: r[7] * 1e-2,
                    lambda_y: r[8] * 1e-3,
                },
                coefficients: StrideMapCoefficients {
                    alpha: r[9],
                    beta: r[10] * 1e-2,
                    chi: r[11],
                    v_zero_minus: r[1],
                    v_zero_max: r[2],
                    landing: LandingSide::of(r[3]),
                },
                zeta_min: r[12],
                zeta_star: r[13],
                mu: r[14],
                last: r[15],
            })
            .collect()
    }

    /// Theorem 9.3 and Remark 9.2 with Table 9.1's own α, β, χ, V(θ⁻) and V^max give the
    /// table's ζ*, μ and ζ_min within 1 % in every row. Measured worst rows: ζ* +0.69 %
    /// (0.5 m/s), μ +0.15 % (2.25 m/s), ζ_min −0.62 % (0.5 m/s): the inputs are printed to
    /// 2–4 digits.
    #[test]
    fn table_9_1_fixed_points_slopes_and_domains() {
        let mut worst = [0.0_f64; 3];
        for row in table(37.0) {
            let c = row.coefficients;
            let cf = c
                .closed_form()
                .unwrap_or_else(|e| panic!("{} m/s: {e}", row.speed));
            let errs = [
                cf.zeta_star / row.zeta_star - 1.0,
                cf.mu / row.mu - 1.0,
                cf.zeta_min / row.zeta_min - 1.0,
            ];
            for (w, e) in worst.iter_mut().zip(errs) {
                assert!(
                    e.abs() < 0.01,
                    "{} m/s: {cf:?} vs the table's {errs:?}",
                    row.speed
                );
                *w = w.max(e.abs());
            }
            // ζ* is a fixed point, at the edge of the domain ζ_min δ_e crosses V^max.
            assert!((c.rho(cf.zeta_star) - cf.zeta_star).abs() < 1e-9 * cf.zeta_star);
            assert!((c.delta_e(cf.zeta_min) - c.v_zero_max).abs() < 1e-9 * c.v_zero_max);
            assert!(c.in_domain(cf.zeta_min * 1.001) && !c.in_domain(cf.zeta_min * 0.999));
            // Theorem 9.4's hypotheses hold, and the map is increasing at ζ*.
            assert!(cf.slope_at_infinity < 1.0 && c.chi > 0.0 && cf.mu > 0.0 && cf.mu < 1.0);
        }
        assert!(worst[0] > 0.006 && worst[0] < 0.007, "{worst:?}");
        assert!(worst[1] < 0.002 && worst[2] < 0.007, "{worst:?}");
    }

    /// The table's last column, headed "χ − |β|", is (χ − |β|)² (the limit slope of
    /// Corollary 9.2(c)): 0.942² = 0.887 at 1.5 m/s; χ − |β| itself is 0.942.
    #[test]
    fn table_9_1_last_column_is_the_square() {
        for row in table(37.0) {
            let c = row.coefficients;
            let square = c.slope_at_infinity();
            assert!(
                (square / row.last - 1.0).abs() < 0.0015,
                "{}: {square}",
                row.speed
            );
            assert!(
                (c.chi - c.beta.abs()) / row.last - 1.0 > 0.02,
                "{}",
                row.speed
            );
        }
        let row = &table(37.0)[4];
        let c = row.coefficients;
        assert!((c.chi - c.beta.abs() - 0.942).abs() < 5e-4);
        assert!((row.last - 0.887).abs() < 1e-12);
    }

    /// The mass of (9.33): α, β and χ each give m_tot from the table's x, y and λ. Each
    /// printed number is known to half a unit of its last digit; the interval of masses this
    /// allows, intersected over the ten rows, is [36.93, 37.37] kg from α, [36.67, 37.52] kg
    /// from β and [36.54, 37.99] kg from χ: about 37 kg, not RABBIT's 32 kg (book Table 6.3,
    /// which §9.5 says was used). 32 kg is outside every row's α and β interval.
    #[test]
    fn table_9_1_implies_a_37_kg_robot() {
        const G: f64 = 9.81;
        let half = |x: f64, digits: f64| [x - 0.5 * digits, x + 0.5 * digits];
        // Mass from α, β, χ over the corners of the rounding box of one row.
        let interval = |f: &dyn Fn(&[f64]) -> f64, boxes: &[[f64; 2]]| {
            let n = boxes.len();
            (0..1usize << n)
                .map(|k| {
                    let x: Vec<f64> = (0..n).map(|i| boxes[i][(k >> i) & 1]).collect();
                    f(&x)
                })
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], m| {
                    [lo.min(m), hi.max(m)]
                })
        };
        let from_alpha = |x: &[f64]| (-x[0] / (2.0 * G * x[1].powi(2) * (x[2] - x[3]))).sqrt();
        let from_beta = |x: &[f64]| x[0] / (x[1] * x[2]);
        let from_chi = |x: &[f64]| (x[0] - 1.0) / (x[1] * x[2] + (x[3] - x[4]) * x[5]);
        let mut common = [[f64::NEG_INFINITY, f64::INFINITY]; 3];
        for r in TABLE_9_1 {
            let (xp, yp, xm, ym) = (r[3] * 1e-2, r[4] * 1e-2, r[5] * 1e-2, r[6] * 1e-2);
            let (lx, ly, al, be, chi) = (r[7] * 1e-2, r[8] * 1e-3, r[9], r[10] * 1e-2, r[11]);
            let cm = 1e-3; // the last printed digit, 0.1 cm
            let rows = [
                interval(
                    &from_alpha,
                    &[half(al, 0.01), half(xp, cm), half(yp, cm), half(ym, cm)],
                ),
                interval(&from_beta, &[half(be, 1e-4), half(xp, cm), half(ly, 1e-4)]),
                interval(
                    &from_chi,
                    &[
                        half(chi, 1e-3),
                        half(xm, cm),
                        half(ly, 1e-4),
                        half(yp, cm),
                        half(ym, cm),
                        half(lx, 1e-4),
                    ],
                ),
            ];
            // The printed values themselves: 36.7–37.5 kg from α and β.
            let m_alpha = from_alpha(&[al, xp, yp, ym]);
            let m_beta = from_beta(&[be, xp, ly]);
            assert!(
                (36.6..37.6).contains(&m_alpha) && (36.6..37.6).contains(&m_beta),
                "{r:?}"
            );
            for (c, [lo, hi]) in common.iter_mut().zip(rows) {
                *c = [c[0].max(lo), c[1].min(hi)];
            }
            assert!(rows[0][0] > 36.0 && rows[1][0] > 35.5, "{r:?}: {rows:?}");
        }
        for [lo, hi] in common {
            assert!(
                lo < hi && lo > 36.5 && hi < 38.0 && (lo..hi).contains(&37.1),
                "{common:?}"
            );
        }
        // With 32 kg the ends give α, β and χ − 1 short of the table's in every row: α by
        // (32/m_α)² ≈ 0.73–0.76, β by 32/m_β ≈ 0.85–0.87.
        for row in table(32.0) {
            let e = row.ends;
            let c = row.coefficients;
            assert!(
                e.alpha() / c.alpha < 0.8 && e.beta() / c.beta < 0.9,
                "{}",
                row.speed
            );
            // χ − 1 scales with the mass: 32/m_χ of the row's printed χ − 1, 0.79–0.96.
            let chi_ratio = (e.chi() - 1.0) / (c.chi - 1.0);
            assert!(
                chi_ratio > 0.75 && chi_ratio < 0.97,
                "{}: {chi_ratio}",
                row.speed
            );
        }
    }

    /// The domain edge, the discriminant and the errors on made-up coefficients.
    #[test]
    fn errors_are_named() {
        let c = table(37.0)[4].coefficients;
        // No flight: landing higher (α < 0) while moving down at take-off (β > 0, behind).
        let no_flight = StrideMapCoefficients {
            alpha: -5.0,
            beta: 0.01,
            ..c
        };
        assert_eq!(no_flight.closed_form(), Err(StrideMapError::NoFlight));
        // A stance that loses energy (V_zero(θ⁻) > 0) on top of the landing's losses: Υ < 0.
        let weak = StrideMapCoefficients {
            v_zero_minus: 300.0,
            ..c
        };
        assert!(matches!(
            weak.closed_form(),
            Err(StrideMapError::NegativeDiscriminant { .. })
        ));
        // A landing that gains energy (χ > 1): ρ stays above the identity, Υ < 0.
        let gain = StrideMapCoefficients { chi: 1.06, ..c };
        assert!(matches!(
            gain.closed_form(),
            Err(StrideMapError::NegativeDiscriminant { .. })
        ));
        // Too little stance work (the running stance of the mechanics tests with the take-off
        // at the walking impact's phase): the root (9.43) is below ζ_min, and the other root
        // of the squared equation is not a fixed point of ρ itself.
        let short = StrideMapCoefficients {
            alpha: 29.13,
            beta: 0.03644,
            chi: 0.9026,
            v_zero_minus: -97.68,
            v_zero_max: 123.38,
            landing: LandingSide::Behind,
        };
        let [r1, r2] = short.fixed_point_roots().unwrap();
        let zeta_min = short.zeta_min().unwrap();
        assert!(r1 < zeta_min && r2 > zeta_min && (short.rho(r2) - r2).abs() > 100.0);
        assert!(
            (short.rho(r1) - r1).abs() < 1e-9 * r1,
            "the root below ζ_min solves ρ = ζ"
        );
        assert!(matches!(
            short.closed_form(),
            Err(StrideMapError::NoFixedPointInDomain { .. })
        ));
        // α < 0 with λ_y > 0: the radicand's edge −α/(2β²) bounds the domain.
        let up = StrideMapCoefficients {
            alpha: -1.0,
            v_zero_max: 0.0,
            ..c
        };
        let edge = 1.0 / (2.0 * up.beta * up.beta);
        assert!(up.radicand(edge * 0.999) < 0.0 && up.radicand(edge * 1.001) > 0.0);
        assert!(up.zeta_min().unwrap() >= edge * (1.0 - 1e-12));
    }

    /// δ is signed by the landing side (9.34): ahead of the leg end the root adds.
    #[test]
    fn delta_signed_form() {
        let behind = table(37.0)[4].coefficients;
        let ahead = StrideMapCoefficients {
            landing: LandingSide::Ahead,
            ..behind
        };
        for sigma in [20.0, 40.0, 60.0] {
            let r = ((behind.beta * sigma).powi(2) + behind.alpha).sqrt();
            assert_eq!(behind.delta(sigma), behind.chi * sigma - r);
            assert_eq!(ahead.delta(sigma), ahead.chi * sigma + r);
            let zeta = 0.5 * sigma * sigma;
            for c in [behind, ahead] {
                let d = c.delta(sigma);
                assert!((c.delta_e(zeta) - 0.5 * d * d).abs() < 1e-10 * zeta);
                let h = 1e-4 * zeta;
                let fd = (c.rho(zeta + h) - c.rho(zeta - h)) / (2.0 * h);
                assert!((c.rho_slope(zeta) - fd).abs() < 1e-7, "{fd}");
            }
        }
    }

    /// The running stance phase of the mechanics tests: the thesis gait's virtual constraints
    /// with the stance knee bent to −0.9 rad at landing (the centre of mass lands 3.7 cm lower
    /// than it takes off, so there is a flight) and extending from −0.35 to −0.05 rad at
    /// take-off, which comes 0.1 rad of phase later than the walking impact (the centre of
    /// mass 29 cm ahead of the leg end, as in Table 9.1 at 1.5 m/s). Its stride map has
    /// ζ* ≈ 593 and μ ≈ 0.647. The thesis gait itself has no flight: its q(θ⁺) and q(θ⁻)
    /// are relabelings of each other with both feet on the ground, so the centre of mass
    /// would land 0.2 mm higher than it took off while moving down (Remark 9.1(5)).
    fn running_stance() -> Gait {
        let mut g = Gait::thesis();
        g.name = "thesis, read as a running stance".into();
        g.theta_minus += 0.1;
        g.alpha[(2, 0)] = -0.9;
        g.alpha[(2, 1)] = -0.9;
        g.alpha[(2, 5)] = -0.35;
        g.alpha[(2, 6)] = -0.05;
        g
    }

    #[test]
    fn the_thesis_gait_has_no_flight() {
        let c = coefficients_of(&Model::rabbit(), &Gait::thesis());
        assert!(!c.flies() && c.alpha < 0.0 && c.beta > 0.0);
        assert_eq!(c.closed_form(), Err(StrideMapError::NoFlight));
    }

    /// A ballistic flight from the take-off state on the manifold with momentum σ⁻, and the
    /// angular momentum about the landing point at landing, which the impact keeps (book
    /// 3.114): σ⁺, computed from the links' momenta, not from (9.33), and checked against the
    /// links of a landing state in q(θ⁺). Also the flight time.
    fn fly(model: &Model, gait: &Gait, sigma_minus: f64) -> (f64, f64) {
        let g0 = model.params.gravity;
        let m = model.total_mass();
        let (q_minus, lambda) = on_manifold(gait, gait.theta_minus);
        let inertia = -(model.mass_matrix(&q_minus) * lambda)[4];
        let take_off = State::new(q_minus, lambda * (sigma_minus / inertia));
        assert!(
            (crate::gait::hzd::conjugate_momentum(model, &take_off) - sigma_minus).abs()
                < 1e-10 * sigma_minus
        );
        let (p, v) = center_of_mass(&model.geometry, &take_off.q, &take_off.dq);
        // σ_cm, clockwise (σ = minus the counter-clockwise angular momentum).
        let sigma_cm = -model.angular_momentum(&take_off, &Vec2::zeros(), &Vec2::zeros(), &p);
        // The landing configuration fixes the centre of mass relative to the new leg end.
        let (q_plus, _) = on_manifold(gait, gait.theta_plus);
        let (r, _) = center_of_mass(&model.geometry, &q_plus, &Rates::zeros());
        // y(t) = p.y + v.y t − g t²/2 = r.y, the later root (coming down).
        let t = (v.y + (v.y * v.y - 2.0 * g0 * (r.y - p.y)).sqrt()) / g0;
        assert!(t > 0.0, "no flight at σ = {sigma_minus}");
        let landing_com = Vec2::new(p.x + v.x * t, p.y + v.y * t - 0.5 * g0 * t * t);
        let leg_end = landing_com - r;
        assert!(
            leg_end.y.abs() < 1e-12,
            "the landing leg end is on the ground"
        );
        assert!(leg_end.x > 0.0, "the leg lands ahead of the take-off point");
        let v_land = Vec2::new(v.x, v.y - g0 * t);
        let cross = |a: &Vec2, b: &Vec2| a.x * b.y - a.y * b.x;
        let sigma_plus = sigma_cm - m * cross(&r, &v_land);
        // The same from the links of a landing state: configuration q(θ⁺) with its leg end at
        // the landing point, turning rigidly (q_b' = 0) at the rate that keeps σ_cm, its
        // centre of mass moving at v_land; its angular momentum about the landing point.
        let spin = |rate: f64| State::new(q_plus, Rates::new(0.0, 0.0, 0.0, 0.0, rate));
        let mu = model.first_moments() / m;
        let about_com =
            |x: &State| model.angular_momentum(x, &leg_end, &Vec2::zeros(), &landing_com);
        let landing = spin(-sigma_cm / about_com(&spin(1.0)));
        let leg_end_velocity = v_land - Pose::new(&q_plus).velocity(&mu, &landing.dq);
        let about_leg_end =
            -model.angular_momentum(&landing, &leg_end, &leg_end_velocity, &leg_end);
        assert!(
            (about_leg_end - sigma_plus).abs() < 1e-12 * sigma_plus.abs(),
            "{about_leg_end} vs {sigma_plus}"
        );
        (sigma_plus, t)
    }

    /// The stance phase by the mechanics: the closed-loop plant with the HZD input u* (book
    /// 9.7) from the post-landing state on the manifold with momentum σ⁺, integrated in the
    /// phase (RK4, dx/dθ = ẋ/θ̇) to θ⁻; the momentum there.
    fn stance(model: &Model, gait: &Gait, sigma_plus: f64) -> f64 {
        let (q, lambda) = on_manifold(gait, gait.theta_plus);
        let inertia = -(model.mass_matrix(&q) * lambda)[4];
        let mut x = State::new(q, lambda * (sigma_plus / inertia));
        let f = |x: &State| -> (Config, Rates) {
            let u = crate::gait::hzd::OutputDynamics::new(model, gait, x).u_star();
            let ddq = model.forward_dynamics(x, &u, None);
            let rate = crate::gait::phase_rate(&x.dq);
            (x.dq / rate, ddq / rate)
        };
        let n = 800;
        let h = (gait.theta_minus - gait.theta_plus) / n as f64;
        for _ in 0..n {
            let at =
                |x: &State, k: &(Config, Rates), s: f64| State::new(x.q + k.0 * s, x.dq + k.1 * s);
            let k1 = f(&x);
            let k2 = f(&at(&x, &k1, 0.5 * h));
            let k3 = f(&at(&x, &k2, 0.5 * h));
            let k4 = f(&at(&x, &k3, h));
            x = State::new(
                x.q + (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (h / 6.0),
                x.dq + (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (h / 6.0),
            );
        }
        assert!((crate::gait::phase(&x.q) - gait.theta_minus).abs() < 1e-9);
        crate::gait::hzd::conjugate_momentum(model, &x)
    }

    /// The decisive test: the closed form is the mechanics. For take-offs on the manifold at
    /// several σ⁻, δ(σ⁻) of (9.32b)/(9.34) equals the angular momentum about the landing point
    /// after a ballistic flight to 7e-16 (measured, relative), and ρ(ζ) of (9.38) equals ζ at
    /// the next take-off after the closed-loop stance to 1.7e-12 (V_zero by Simpson's rule;
    /// by the trapezoidal rule of 2001 samples alone it was 2.2e-7).
    #[test]
    fn closed_form_is_the_mechanics() {
        let model = Model::rabbit();
        let gait = running_stance();
        let c = coefficients_of(&model, &gait);
        let cf = c
            .closed_form()
            .expect("the running stance has a fixed point");
        assert!(
            (cf.zeta_star - 593.0).abs() < 1.0 && (cf.mu - 0.647).abs() < 1e-3,
            "{cf:?}"
        );
        let sigma_star = (2.0 * cf.zeta_star).sqrt();
        let mut worst = [0.0_f64; 2];
        for sigma in [24.0, 30.0, sigma_star, 45.0, 60.0] {
            let zeta = 0.5 * sigma * sigma;
            assert!(c.in_domain(zeta));
            let (sigma_plus, t) = fly(&model, &gait, sigma);
            assert!(t > 0.04 && t < 0.12, "flight {t} s");
            let e_delta = (c.delta(sigma) / sigma_plus - 1.0).abs();
            assert!(
                e_delta < 1e-12,
                "σ⁻ {sigma}: δ {} vs {sigma_plus}",
                c.delta(sigma)
            );
            let next = 0.5 * stance(&model, &gait, sigma_plus).powi(2);
            let e_rho = (c.rho(zeta) / next - 1.0).abs();
            assert!(e_rho < 1e-10, "σ⁻ {sigma}: ρ {} vs {next}", c.rho(zeta));
            worst = [worst[0].max(e_delta), worst[1].max(e_rho)];
        }
        println!(
            "worst relative errors: δ {:.1e}, ρ {:.1e}",
            worst[0], worst[1]
        );
        // The slope of the mechanical stride map at ζ* is μ (9.44).
        let stride = |zeta: f64| {
            let (sp, _) = fly(&model, &gait, (2.0 * zeta).sqrt());
            0.5 * stance(&model, &gait, sp).powi(2)
        };
        let h = 1e-3 * cf.zeta_star;
        let slope = (stride(cf.zeta_star + h) - stride(cf.zeta_star - h)) / (2.0 * h);
        println!("mechanical slope {slope:.8} vs μ {:.8}", cf.mu);
        assert!((slope - cf.mu).abs() < 1e-5, "{slope} vs μ {}", cf.mu);
        assert!((stride(cf.zeta_star) / cf.zeta_star - 1.0).abs() < 1e-10);
    }

    /// Theorem 9.4(c) on the mechanics: strides from below and above ζ* (flight and landing
    /// by momentum, stance through the closed-loop plant) converge to ζ* monotonically, the
    /// error shrinking each stride by a factor that tends to μ.
    #[test]
    fn strides_converge_monotonically() {
        let model = Model::rabbit();
        let gait = running_stance();
        let c = coefficients_of(&model, &gait);
        let cf = c.closed_form().unwrap();
        for start in [0.5 * cf.zeta_star, 2.0 * cf.zeta_star] {
            assert!(start > cf.zeta_min);
            let mut zeta = start;
            let mut ratio = 0.0;
            for _ in 0..12 {
                let (sigma_plus, _) = fly(&model, &gait, (2.0 * zeta).sqrt());
                let next = 0.5 * stance(&model, &gait, sigma_plus).powi(2);
                assert!(
                    (next - cf.zeta_star) * (zeta - cf.zeta_star) > 0.0,
                    "monotone"
                );
                assert!((next - cf.zeta_star).abs() < (zeta - cf.zeta_star).abs());
                ratio = (next - cf.zeta_star) / (zeta - cf.zeta_star);
                zeta = next;
            }
            assert!(
                (ratio - cf.mu).abs() < 0.01,
                "from {start}: last ratio {ratio}, μ {}",
                cf.mu
            );
            assert!((zeta / cf.zeta_star - 1.0).abs() < 0.01 * (start / cf.zeta_star - 1.0).abs());
        }
    }
}
