//! The analytic plant against its rapier2d multibody twins, each metric with its tolerance and
//! the reason for it (`walker crosscheck`).

use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use walker_physics::Model;
use walker_twin::metric::Metric;

/// Runs every check on RABBIT (`quick`: 100 random states instead of 1000 for the
/// instantaneous one).
pub fn crosscheck(quick: bool) -> CrosscheckReport {
    let metrics: Vec<MetricReport> = walker_twin::crosscheck::run(&Model::rabbit(), quick)
        .iter()
        .map(MetricReport::from)
        .collect();
    CrosscheckReport {
        schema_version: SCHEMA_VERSION,
        failed: metrics.iter().filter(|m| !m.passed).count(),
        metrics,
    }
}

/// One measured discrepancy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricReport {
    pub name: String,
    pub value: f64,
    pub tolerance: f64,
    pub unit: &'static str,
    pub passed: bool,
    /// Why the tolerance is what it is.
    pub why: String,
}

impl From<&Metric> for MetricReport {
    fn from(m: &Metric) -> Self {
        MetricReport {
            name: m.name.clone(),
            value: m.value,
            tolerance: m.tolerance,
            unit: m.unit,
            passed: m.passed(),
            why: m.why.clone(),
        }
    }
}

/// `walker crosscheck --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrosscheckReport {
    pub schema_version: u32,
    pub metrics: Vec<MetricReport>,
    /// How many metrics are outside their tolerance.
    pub failed: usize,
}

impl fmt::Display for CrosscheckReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        for m in &self.metrics {
            writeln!(
                out,
                "{} {}\n     {:.3e} {} (tolerance {:.1e}): {}",
                if m.passed { "ok  " } else { "FAIL" },
                m.name,
                m.value,
                m.unit,
                m.tolerance,
                m.why
            )?;
        }
        Ok(())
    }
}
