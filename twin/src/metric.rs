//! A measured discrepancy between the analytic plant and a twin, with the bound it is held to
//! and why: what `walker crosscheck`, the tests and the docs all state.

/// One measured discrepancy and the bound it is held to.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub name: String,
    pub value: f64,
    pub tolerance: f64,
    pub unit: &'static str,
    /// Why the tolerance is what it is.
    pub why: String,
}

impl Metric {
    pub fn passed(&self) -> bool {
        self.value.is_finite() && self.value <= self.tolerance
    }
}
