//! The sample of a sweep spec: a Sobol sample never repeats a point, and one longer than the
//! sequence is refused in one line.

use super::spec::{SOBOL_MAX_POINTS, SweepSpec};
use std::collections::HashSet;

/// A spec sampling `axes` (interval axes, no grid) at `n` Sobol points.
fn sobol(axes: &[(&str, f64, f64)], n: u64) -> crate::Result<SweepSpec> {
    let mut text = format!(
        "base = \"{}/../assets/scenarios/nominal.toml\"\nsteps = 1\n",
        env!("CARGO_MANIFEST_DIR")
    );
    for (field, from, to) in axes {
        text += &format!("[[axis]]\nfield = \"{field}\"\nfrom = {from}\nto = {to}\n");
    }
    text += &format!("[sample]\nmethod = \"sobol\"\nn = {n}\nseed = 7\n");
    SweepSpec::parse(&text)
}

fn distinct_points(spec: &SweepSpec) -> usize {
    let runs = spec.runs().unwrap();
    (0..runs)
        .map(|k| {
            spec.point(k)
                .iter()
                .map(|v| v.number().to_bits())
                .collect::<Vec<_>>()
        })
        .collect::<HashSet<_>>()
        .len()
}

#[test]
fn every_point_of_the_longest_sobol_sample_is_distinct() {
    for axes in [
        &[("push.force", -80.0, 80.0)][..],
        &[("push.force", -80.0, 80.0), ("torso_mass_scale", 0.8, 1.5)][..],
    ] {
        let spec = sobol(axes, SOBOL_MAX_POINTS).unwrap();
        assert_eq!(spec.runs().unwrap(), 65_536);
        assert_eq!(distinct_points(&spec), 65_536, "{} axes", axes.len());
    }
}

#[test]
fn a_sobol_sample_longer_than_the_sequence_is_refused() {
    // 131072 points: past 2^16 `sobol_burley` wraps (runs 38240 and 65536 were one point).
    for n in [SOBOL_MAX_POINTS + 1, 131_072] {
        let e = sobol(&[("push.force", -80.0, 80.0)], n)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("sample.n: a Sobol sample has at most 65536 points")
                && e.contains(&format!("got {n}"))
                && e.contains("method = \"random\""),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
    }
}
