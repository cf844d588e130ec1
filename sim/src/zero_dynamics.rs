//! The hybrid zero dynamics of a gait (thesis 3.19–3.53, book 5.4) as a report and a figure
//! (`walker zero-dynamics`).

use crate::chart::analyses as figures;
use crate::error::{Error, Result};
use crate::report::{SCHEMA_VERSION, range};
use serde::Serialize;
use std::fmt;
use walker_control::gait::Gait;
use walker_control::gait::zero_dynamics::ZeroDynamics;
use walker_physics::Model;

/// Phase samples of the zero-dynamics integrals.
pub const SAMPLES: usize = 2001;

/// The zero dynamics of `gait` on `model`, and their report. Quantities that are not finite
/// (a gait whose constraints leave the walker's reach, an inertia through zero) are an error
/// naming the gait, never a report that calls them stable.
pub fn analyse(model: &Model, gait: &Gait) -> Result<(ZeroDynamics, ZeroDynamicsReport)> {
    let zd = ZeroDynamics::new(model, gait, SAMPLES);
    let report = ZeroDynamicsReport::new(&gait.name, &zd);
    finite(&report)?;
    Ok((zd, report))
}

/// The error for a report with a quantity that is not finite.
fn finite(report: &ZeroDynamicsReport) -> Result<()> {
    let scalars = [
        ("delta_zero_sq", report.delta_zero_sq),
        ("v_zero_minus", report.v_zero_minus),
        ("v_zero_max", report.v_zero_max),
        ("zeta_star", report.zeta_star),
        ("inertia", report.inertia_range[0]),
        ("inertia", report.inertia_range[1]),
    ];
    match scalars.iter().find(|(_, v)| !v.is_finite()) {
        Some((name, v)) => Err(Error::Analysis(format!(
            "the zero dynamics of gait `{}` are not finite ({name} = {v}): its virtual \
             constraints do not define a walking motion of this model",
            report.gait
        ))),
        None => Ok(()),
    }
}

/// V_zero(θ) beside the restricted Poincaré map ρ(ζ) and its fixed point, as PNG bytes.
pub fn figure_png(zd: &ZeroDynamics, gait_name: &str) -> Result<Vec<u8>> {
    Ok(figures::zero_dynamics(zd, gait_name, 1400, 560)?)
}

/// `walker zero-dynamics --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroDynamicsReport {
    pub schema_version: u32,
    pub gait: String,
    pub theta_plus: f64,
    pub theta_minus: f64,
    /// δ_zero² (3.27), the restricted map's slope.
    pub delta_zero_sq: f64,
    pub v_zero_minus: f64,
    pub v_zero_max: f64,
    /// ζ* (3.50), the fixed point of ρ.
    pub zeta_star: f64,
    /// ζ* > V_max / δ² (3.53).
    pub exists: bool,
    /// 0 < δ² < 1 (3.51).
    pub stable: bool,
    pub step_time_s: Option<f64>,
    /// Smallest and largest virtual inertia I(θ) (3.19), kg m².
    pub inertia_range: [f64; 2],
}

impl ZeroDynamicsReport {
    pub fn new(gait_name: &str, zd: &ZeroDynamics) -> ZeroDynamicsReport {
        ZeroDynamicsReport {
            schema_version: SCHEMA_VERSION,
            gait: gait_name.into(),
            theta_plus: zd.theta_plus,
            theta_minus: zd.theta_minus,
            delta_zero_sq: zd.delta_zero_sq,
            v_zero_minus: zd.v_zero_minus,
            v_zero_max: zd.v_zero_max,
            zeta_star: zd.zeta_star,
            exists: zd.exists,
            stable: zd.stable,
            step_time_s: zd.step_time_s,
            inertia_range: range(&zd.inertia),
        }
    }
}

impl fmt::Display for ZeroDynamicsReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(out, "hybrid zero dynamics of gait `{}`", self.gait)?;
        writeln!(
            out,
            "  theta+ .. theta-        {:.4} .. {:.4} rad",
            self.theta_plus, self.theta_minus
        )?;
        writeln!(
            out,
            "  I(theta)                {:.3} .. {:.3} kg m²",
            self.inertia_range[0], self.inertia_range[1]
        )?;
        writeln!(
            out,
            "  delta_zero²             {:.4}   (stable if 0 < δ² < 1, thesis 3.51)",
            self.delta_zero_sq
        )?;
        writeln!(out, "  V_zero(theta-)          {:.2}", self.v_zero_minus)?;
        writeln!(out, "  V_zero max              {:.2}", self.v_zero_max)?;
        writeln!(
            out,
            "  zeta*                   {:.2}   (ρ(ζ*) = ζ*, thesis 3.50)",
            self.zeta_star
        )?;
        writeln!(
            out,
            "  exists (3.53)           {}   (ζ* > V_max/δ² = {:.2})",
            self.exists,
            self.v_zero_max / self.delta_zero_sq
        )?;
        writeln!(out, "  stable (3.51)           {}", self.stable)?;
        match self.step_time_s {
            Some(t) => writeln!(out, "  step time on the orbit  {t:.4} s"),
            None => writeln!(out, "  step time on the orbit  — (no periodic orbit)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Thesis gait: δ² = 0.7448 (3.27), and every quantity finite.
    #[test]
    fn the_thesis_gait_reports_finite_stable_zero_dynamics() {
        let (_, report) = analyse(&Model::rabbit(), &Gait::thesis()).unwrap();
        assert!((report.delta_zero_sq - 0.7448).abs() < 5e-4, "{report:?}");
        assert!(report.exists && report.stable);
    }

    /// A report with a quantity that is not finite is an error naming the gait and the
    /// quantity, never `stable: true` beside a null.
    #[test]
    fn a_non_finite_quantity_is_an_error_naming_the_gait() {
        let (_, good) = analyse(&Model::rabbit(), &Gait::thesis()).unwrap();
        for bad in [
            ZeroDynamicsReport {
                zeta_star: f64::NAN,
                ..good.clone()
            },
            ZeroDynamicsReport {
                delta_zero_sq: f64::INFINITY,
                ..good.clone()
            },
            ZeroDynamicsReport {
                inertia_range: [f64::NEG_INFINITY, 1.0],
                ..good.clone()
            },
        ] {
            let e = finite(&bad).unwrap_err().to_string();
            assert!(e.contains("`thesis`") && e.contains("not finite"), "{e}");
        }
    }
}
