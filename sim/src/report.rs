//! What every report shares. The reports themselves live with the operation that makes them
//! (`run::RunReport`, `poincare::PoincareReport`, ...); each is a `serde::Serialize` struct,
//! so the command line's `--json`, Python's dicts and a sweep's columns are the same fields.

/// The version of the reports' JSON layout, in every report as `schema_version`. Raised when
/// a field changes meaning or disappears; adding a field keeps it.
pub const SCHEMA_VERSION: u32 = 1;

/// Smallest and largest of `v` (∞, −∞ when empty).
pub fn range(v: &[f64]) -> [f64; 2] {
    [
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ]
}
