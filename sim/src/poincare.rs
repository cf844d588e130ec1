//! The closed-loop stride-to-stride map (thesis 6.2, Table 6.1): its fixed point by Newton and
//! the eigenvalues of its Jacobian, by the variational equations, the thesis' stencil, or both
//! (`walker poincare`, the window's **eigenvalues**).

use crate::error::{Error, Result, input_error};
use crate::inputs;
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use std::path::PathBuf;
use walker_control::controllers::{self, mpc::MpcOptions};
use walker_control::scenario::{MAX_TORSO_MASS_SCALE, PlantScale};
use walker_control::stability::poincare::{Linearization, ReturnMap};

/// How the Jacobian is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The variational equations along the simulator's own RK4 steps.
    Variational,
    /// Thesis (6.2)–(6.3): centred differences of whole steps.
    Stencil,
    /// Both, and how far apart their Jacobians are.
    Both,
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        Ok(match s {
            "both" => Method::Both,
            "stencil" => Method::Stencil,
            "variational" => Method::Variational,
            m => input_error!("unknown --method `{m}` (available: both, stencil, variational)"),
        })
    }
}

/// What to linearise: a controller on a gait, with a plant error.
#[derive(Debug, Clone, PartialEq)]
pub struct PoincareRequest {
    pub controller: String,
    /// Multiplies the plant's torso mass (the controller keeps the nominal model).
    pub torso_mass_scale: f64,
    /// The plant's link scales (a scenario's `[plant]`, book §7.4.3), under the torso mass.
    pub plant: PlantScale,
    pub gait: Option<PathBuf>,
    pub params: Option<PathBuf>,
    pub method: Method,
    pub mpc: MpcOptions,
}

impl Default for PoincareRequest {
    fn default() -> Self {
        PoincareRequest {
            controller: "ctpd".into(),
            torso_mass_scale: 1.0,
            plant: PlantScale::default(),
            gait: None,
            params: None,
            method: Method::Both,
            mpc: MpcOptions::default(),
        }
    }
}

/// Finds the fixed point from the gait's x- and linearises the map there.
pub fn poincare(r: &PoincareRequest) -> Result<PoincareReport> {
    if !(r.torso_mass_scale > 0.0 && r.torso_mass_scale <= MAX_TORSO_MASS_SCALE) {
        input_error!(
            "--torso-mass-scale must be a number in (0, {MAX_TORSO_MASS_SCALE}] (got {})",
            r.torso_mass_scale
        );
    }
    let gait = inputs::gait(r.gait.as_deref())?;
    let nominal = inputs::model(r.params.as_deref())?;
    controllers::build_with(&r.controller, &nominal, &gait, &r.mpc)?;
    let plant = r.plant.model(nominal.params, r.torso_mass_scale)?;
    let factory =
        || controllers::build_with(&r.controller, &nominal, &gait, &r.mpc).expect("built above");
    let map = ReturnMap::new(plant, &factory);
    let analysis =
        |e: walker_control::stability::poincare::PoincareError| Error::Analysis(e.to_string());
    let fp = map
        .fixed_point(&gait.x_minus.to_vector())
        .map_err(analysis)?;
    let variational = matches!(r.method, Method::Variational | Method::Both)
        .then(|| map.jacobian_variational(&fp.x))
        .transpose()
        .map_err(analysis)?
        .map(|v| v.0);
    let stencil = matches!(r.method, Method::Stencil | Method::Both)
        .then(|| map.jacobian_stencil(&fp.x))
        .transpose()
        .map_err(analysis)?;
    let main = variational
        .as_ref()
        .or(stencil.as_ref())
        .expect("at least one method");
    Ok(PoincareReport {
        schema_version: SCHEMA_VERSION,
        controller: r.controller.clone(),
        torso_mass_scale: r.torso_mass_scale,
        fixed_point: fp.x.iter().copied().collect(),
        fixed_point_residual: fp.residual,
        newton_iterations: fp.iterations,
        step_time_s: fp.step_time_s,
        method: if variational.is_some() {
            "variational"
        } else {
            "stencil"
        },
        eigenvalues: eigenvalues(main),
        max_abs_eigenvalue: main.max_abs_eigenvalue(),
        jacobian_max_abs_difference: match (&variational, &stencil) {
            (Some(v), Some(s)) => Some((v.jacobian - s.jacobian).amax()),
            _ => None,
        },
        variational: variational.as_ref().map(Spectrum::from),
        stencil: stencil.as_ref().map(Spectrum::from),
        gait: gait.name.clone(),
    })
}

fn eigenvalues(l: &Linearization) -> Vec<[f64; 2]> {
    l.eigenvalues.iter().map(|e| [e.re, e.im]).collect()
}

/// One method's spectrum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// `[re, im]`, by decreasing modulus.
    pub eigenvalues: Vec<[f64; 2]>,
    pub max_abs_eigenvalue: f64,
    /// Closed-loop simulations it took.
    pub simulations: usize,
}

impl From<&Linearization> for Spectrum {
    fn from(l: &Linearization) -> Spectrum {
        Spectrum {
            eigenvalues: eigenvalues(l),
            max_abs_eigenvalue: l.max_abs_eigenvalue(),
            simulations: l.simulations,
        }
    }
}

/// `walker poincare --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoincareReport {
    pub schema_version: u32,
    pub controller: String,
    pub torso_mass_scale: f64,
    /// The fixed point x- = (q, q'), Newton on P(x) − x.
    pub fixed_point: Vec<f64>,
    pub fixed_point_residual: f64,
    pub newton_iterations: usize,
    pub step_time_s: f64,
    /// The method of `eigenvalues` (variational when both ran).
    pub method: &'static str,
    pub eigenvalues: Vec<[f64; 2]>,
    pub max_abs_eigenvalue: f64,
    /// max |J_variational − J_stencil| when both ran.
    pub jacobian_max_abs_difference: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variational: Option<Spectrum>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stencil: Option<Spectrum>,
    #[serde(skip)]
    pub gait: String,
}

impl fmt::Display for PoincareReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            out,
            "stride-to-stride map of `{}` (torso mass x{}), gait `{}`",
            self.controller, self.torso_mass_scale, self.gait
        )?;
        writeln!(
            out,
            "fixed point x- (Newton, {} iterations, |P(x) - x| = {:.1e}):",
            self.newton_iterations, self.fixed_point_residual
        )?;
        let x: Vec<String> = self.fixed_point.iter().map(|v| format!("{v:.4}")).collect();
        writeln!(out, "  q  = [{}]", x[..5].join(", "))?;
        writeln!(out, "  q' = [{}]", x[5..].join(", "))?;
        writeln!(out, "  step time {:.4} s", self.step_time_s)?;
        for (name, l) in [
            ("variational", &self.variational),
            ("stencil (6.2)-(6.3)", &self.stencil),
        ] {
            if let Some(l) = l {
                let eig: Vec<String> = l
                    .eigenvalues
                    .iter()
                    .map(|&[re, im]| {
                        if im.abs() < 1e-9 {
                            format!("{re:.4}")
                        } else {
                            format!("{re:.4}{im:+.4}i")
                        }
                    })
                    .collect();
                writeln!(
                    out,
                    "{name}: max |lambda| = {:.4} ({} simulations)",
                    l.max_abs_eigenvalue, l.simulations
                )?;
                writeln!(out, "  eigenvalues: {}", eig.join(", "))?;
            }
        }
        if let Some(d) = self.jacobian_max_abs_difference {
            writeln!(out, "max |J_variational - J_stencil| = {d:.2e}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stride map is taken on the plant a run has: the `[plant]` link scales of book
    /// §7.4.3 (which the window's **eigenvalues** passes on) move the fixed point, as the torso
    /// mass does; they were left out.
    #[test]
    fn the_stride_map_is_taken_on_the_plant_of_the_run() {
        let nominal = PoincareRequest {
            method: Method::Variational,
            ..PoincareRequest::default()
        };
        let scaled = PoincareRequest {
            plant: PlantScale {
                torso: 1.1,
                femur: 0.9,
                tibia: 1.1,
            },
            ..nominal.clone()
        };
        let (a, b) = (poincare(&nominal).unwrap(), poincare(&scaled).unwrap());
        let moved = a
            .fixed_point
            .iter()
            .zip(&b.fixed_point)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(moved > 1e-3, "the fixed point moved by {moved}");
    }
}
