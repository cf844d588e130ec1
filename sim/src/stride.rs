//! `walker stride-direction`: the update direction of event-based PI control (book §7.3,
//! 7.4.1) for each gait: the finite-difference test of (7.27)–(7.28) on every coefficient
//! `α_k^i`, `2 ≤ k ≤ M − 2`, and the coefficient `--stride pi` uses.

use crate::error::{Error, Result};
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use walker_control::controllers::stride::{self, Direction};
use walker_control::gait::Gait;
use walker_physics::Model;

/// What `walker stride-direction` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrideReport {
    pub schema_version: u32,
    /// The finite-difference step (rad).
    pub step: f64,
    /// The PI gains the closed loops are judged with.
    pub kp: f64,
    pub ki: f64,
    pub gaits: Vec<GaitDirection>,
}

/// One gait's loop, each candidate's closed-loop spectral radius, and the choice.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitDirection {
    #[serde(flatten)]
    pub direction: Direction,
    /// Per candidate, in order: the spectral radius of the closed loop (NaN if inadmissible).
    pub radius: Vec<f64>,
    /// `[output, k]` of the coefficient `--stride pi` updates with these gains.
    pub chosen: Option<[usize; 2]>,
}

/// The directions of `gaits` under `model` (the controller's model), judged with the PI gains
/// `kp`, `ki`; a gait that does not walk one step from its own fixed point is an error naming
/// it.
pub fn directions(model: &Model, gaits: &[Gait], kp: f64, ki: f64) -> Result<StrideReport> {
    if !(kp.is_finite() && ki.is_finite()) {
        return Err(Error::Input(format!(
            "--stride-kp, --stride-ki: must be finite (got {kp}, {ki})"
        )));
    }
    let gaits = gaits
        .iter()
        .map(|g| {
            let direction = stride::direction_cached(model, g).ok_or_else(|| {
                Error::Analysis(format!(
                    "gait {}: does not walk a step from its own fixed point under ctpd",
                    g.name
                ))
            })?;
            let radius = direction
                .candidates
                .iter()
                .map(|c| {
                    if c.admissible() {
                        direction.radius(c, kp, ki)
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            let chosen = direction.choose(kp, ki).map(|(c, _)| [c.output, c.k]);
            Ok(GaitDirection {
                direction,
                radius,
                chosen,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(StrideReport {
        schema_version: SCHEMA_VERSION,
        step: stride::FD_STEP,
        kp,
        ki,
        gaits,
    })
}

const OUTPUTS: [&str; 4] = ["stance hip", "swing hip", "stance knee", "swing knee"];

impl fmt::Display for StrideReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "event-based PI direction (book 7.20-7.28): b1 = d rho/d alpha (1/s per rad, rho on \
             s' before impact), b2 = d nu/d alpha (m/s per rad), central differences of {} rad; \
             the closed loop's spectral radius with K_P = {}, K_I = {}",
            self.step, self.kp, self.ki
        )?;
        for g in &self.gaits {
            let d = &g.direction;
            writeln!(
                f,
                "\n{} (walks {:.4} m/s at its fixed point; a11 = {:.4}, a21 = {:.4} m)",
                d.gait, d.rate, d.a11, d.a21
            )?;
            writeln!(
                f,
                "  output (q)          k         b1         b2  (7.28)     radius"
            )?;
            for (c, r) in d.candidates.iter().zip(&g.radius) {
                let chosen = g.chosen == Some([c.output, c.k]);
                writeln!(
                    f,
                    "  {:<18} {:>2} {:>10.4} {:>10.4}  {:<9} {:>7.3}{}",
                    format!("q{} {}", c.output, OUTPUTS[c.output - 1]),
                    c.k,
                    c.d_rho,
                    c.d_rate,
                    if c.admissible() { "same sign" } else { "-" },
                    r,
                    if chosen { "   <- chosen" } else { "" }
                )?;
            }
            if g.chosen.is_none() {
                writeln!(
                    f,
                    "  no coefficient passes: --stride pi cannot use this gait"
                )?;
            }
        }
        Ok(())
    }
}
