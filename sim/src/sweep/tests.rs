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

/// A `robot` axis: RABBIT and the walker with feet in one sweep. Each robot walks its own
/// gait (RABBIT the base's, `feet7` its shipped one under the controller of book ch. 10), a
/// push acts on each, and a shove that RABBIT walks through is not the same run for `feet7`.
#[test]
fn a_robot_axis_runs_each_robot_with_its_own_gait() {
    let text = format!(
        "base = \"{}/../assets/scenarios/nominal.toml\"\nsteps = 3\n\
         [push]\nstep = 0\nduration_s = 0.2\n\
         [[axis]]\nfield = \"push.force\"\nvalues = [0.0, 300.0]\n\
         [[axis]]\nfield = \"robot\"\nvalues = [\"rabbit\", \"feet7\"]\n",
        env!("CARGO_MANIFEST_DIR")
    );
    let spec = SweepSpec::parse(&text).unwrap();
    assert_eq!(spec.runs().unwrap(), 4);
    let rows: Vec<_> = (0..4).map(|k| super::row::run(&spec, k).unwrap()).collect();
    let name = |k: usize| match &rows[k].point[1] {
        super::spec::Value::Name(n) => n.clone(),
        v => panic!("{v:?}"),
    };
    for (k, row) in rows.iter().enumerate() {
        let force = rows[k].point[0].number();
        if force == 0.0 {
            assert!(row.walked, "{} undisturbed: {row:?}", name(k));
            assert_eq!(row.steps_completed, 3);
            assert!(row.mean_speed_mps.unwrap() > 0.3);
            assert!(row.peak_torque_nm.iter().all(|t| *t > 0.0));
        } else {
            assert!(!row.walked, "{} under 300 N for 0.2 s: {row:?}", name(k));
        }
    }
    // feet7 walks at its gait's speed, 1.0 m/s; RABBIT's thesis gait at about 0.8.
    let speed = |n: &str| {
        rows.iter()
            .enumerate()
            .find(|(k, r)| name(*k) == n && r.walked)
            .map(|(_, r)| r.mean_speed_mps.unwrap())
            .unwrap()
    };
    assert!((speed("feet7") - 1.0).abs() < 0.02, "{}", speed("feet7"));
    assert!((speed("rabbit") - 0.8).abs() < 0.05, "{}", speed("rabbit"));
    // A scenario's gait that is not a usable gait is an error of the run, not the robot's
    // shipped gait in its place.
    let dir = std::env::temp_dir().join(format!("walker-sweep-gait-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.json");
    std::fs::write(&broken, "{\"name\": 1}").unwrap();
    let base = dir.join("base.toml");
    std::fs::write(
        &base,
        format!(
            "robot = \"feet7\"\ngait = {:?}\nsteps = 1\n",
            broken.to_str().unwrap()
        ),
    )
    .unwrap();
    let spec = SweepSpec::parse(&format!(
        "base = {:?}\nsteps = 1\n[[axis]]\nfield = \"seed\"\nvalues = [1.0]\n",
        base.to_str().unwrap()
    ))
    .unwrap();
    let e = super::row::run(&spec, 0).unwrap_err().to_string();
    assert!(e.contains("broken.json"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let bad = text.replace("\"feet7\"]", "\"zzz\"]");
    let e = SweepSpec::parse(&bad).unwrap_err().to_string();
    assert!(e.contains("axis[1].values") && e.contains("zzz"), "{e}");
}
