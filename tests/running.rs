//! RABBIT runs (book ch. 9, issue #28): every shipped running gait runs, its stride map
//! measured in simulation agrees with the closed form (9.38)–(9.44) evaluated on it, and a
//! running gait file that cannot run is refused in one line naming the field. The closed
//! form against Table 9.1 and the mechanics, the flight, the landing and the falls are unit
//! tests of `walker-control` and `walker-physics`; `docs/running.md` has the numbers.

use std::path::PathBuf;
use walker_sim::physics::Model;
use walker_sim::running::{self, RunSetup};
use walker_tests::{refused, repo, scratch, walker};

/// The shipped running library, `assets/gaits/run-*.json`.
fn library() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join("assets/gaits"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("run-") && n.ends_with(".json"))
        })
        .collect();
    files.sort();
    files
}

/// The library spans 0.6 to 2.0 m/s (issue #28, item 3).
#[test]
fn the_running_library_spans_the_speeds() {
    let model = Model::rabbit();
    let speeds: Vec<f64> = library()
        .iter()
        .map(|p| {
            let g = running::load_gait(&model, p).unwrap();
            g.stats.as_ref().unwrap()["speed_m_s"].as_f64().unwrap()
        })
        .collect();
    assert!(speeds.len() >= 4, "{speeds:?}");
    let (lo, hi) = (speeds[0], *speeds.last().unwrap());
    assert!(lo <= 0.61 && hi >= 1.99, "{speeds:?}");
}

/// Every shipped gait runs 50 strides with the friction cone enforced (μ 0.6), at its
/// designed speed within 2 %, a quarter of its time or more in the air.
#[test]
fn every_running_gait_runs_fifty_strides() {
    let model = Model::rabbit();
    for path in library() {
        let gait = running::load_gait(&model, &path).unwrap();
        let setup = RunSetup {
            strides: 50,
            ..RunSetup::default()
        };
        let run = running::run(&model, &gait, &setup, 1.0);
        let r = &run.report;
        assert_eq!(r.outcome, "ran 50 strides", "{}: {}", path.display(), r);
        let designed = gait.stats.as_ref().unwrap()["speed_m_s"].as_f64().unwrap();
        let last = r.rows.last().unwrap();
        assert!(
            (last.speed / designed - 1.0).abs() < 0.02,
            "{}: {} m/s against {designed}",
            path.display(),
            last.speed
        );
        assert!(
            last.flight_time / (last.flight_time + last.stance_time) >= 0.245,
            "{}: {last:?}",
            path.display()
        );
        // The closed loop stays near the design's own friction ratio (0.14–0.30), far inside
        // the enforced 0.6.
        let ratio = gait.stats.as_ref().unwrap()["max_friction_ratio"]
            .as_f64()
            .unwrap();
        assert!(
            r.max_friction_ratio <= ratio + 0.05,
            "{}: {} against {ratio}",
            path.display(),
            r.max_friction_ratio
        );
    }
}

/// Issue #28, item 4: the simulated stride map's fixed point and slope agree with the
/// closed form of book (9.43)–(9.44) on the same gait within 2 %.
#[test]
fn the_simulated_stride_map_is_the_closed_form() {
    let model = Model::rabbit();
    for path in library() {
        let gait = running::load_gait(&model, &path).unwrap();
        let p = running::poincare(&model, &gait).unwrap();
        let (dz, dm) = (
            p.simulated_zeta_star / p.zeta_star - 1.0,
            p.simulated_slope / p.mu - 1.0,
        );
        assert!(
            dz.abs() < 0.02 && dm.abs() < 0.02,
            "{}: ζ* {:.2} vs {:.2}, slope {:.4} vs {:.4}",
            path.display(),
            p.simulated_zeta_star,
            p.zeta_star,
            p.simulated_slope,
            p.mu
        );
        assert!(p.mu.abs() < 1.0, "{}: unstable", path.display());
    }
}

/// The command line runs a running gait and prints its stride table.
#[test]
fn walker_simulate_runs_a_running_gait() {
    let Some(path) = library().into_iter().next() else {
        panic!("no running gait shipped");
    };
    let path = path.display().to_string();
    let run = walker(&["simulate", "--gait", &path, "--steps", "5", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v = run.json();
    assert_eq!(v["outcome"], "ran 5 strides");
    assert_eq!(v["rows"].as_array().unwrap().len(), 4);
    // A flag a running run does not take is named.
    refused(
        &["simulate", "--gait", &path, "--controller", "mpc"],
        "--controller",
    );
}

/// A running gait file that cannot run is refused in one line naming the field: NaN, no
/// flight, a foot that would have to pull at take-off, a wrong `kind`, a bad `a5`.
#[test]
fn running_gait_files_that_cannot_run_are_refused() {
    let path = library().into_iter().next().expect("a running gait");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut good: serde_json::Value = serde_json::from_str(&text).unwrap();
    let write = |name: &str, v: &serde_json::Value| {
        let p = scratch(name);
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        p.display().to_string()
    };
    // NaN is not JSON; a huge number stands for it where JSON cannot carry one.
    let mut bad = good.clone();
    bad["a5"][0] = serde_json::json!(1e300);
    refused(&["simulate", "--gait", &write("run-a5.json", &bad)], "`a5`");
    let mut bad = good.clone();
    bad["stance"]["x_minus"][7] = serde_json::json!(1e300);
    refused(
        &["simulate", "--gait", &write("run-rate.json", &bad)],
        "x_minus",
    );
    // No flight: the take-off moving down, slowly.
    let mut bad = good.clone();
    for k in 5..10 {
        let v = bad["stance"]["x_minus"][k].as_f64().unwrap();
        bad["stance"]["x_minus"][k] = serde_json::json!(v * 0.05);
    }
    refused(
        &["simulate", "--gait", &write("run-slow.json", &bad)],
        "stance.x_minus",
    );
    let mut bad = good.clone();
    bad["kind"] = serde_json::json!("walk");
    refused(
        &["simulate", "--gait", &write("run-kind.json", &bad)],
        "gait file",
    );
    good["a5"] = serde_json::json!([0.0, 0.0]);
    refused(
        &["simulate", "--gait", &write("run-short.json", &good)],
        "`a5`",
    );
}

/// Book §9.7: moving the landing configuration stride to stride, `w = K (ζ − ζ*)` on the
/// landing leg's hip and the torso with `k2 = 0.33 k1` (Fig. 9.21's best ratio), places the
/// stride map's slope at μ_d = 2/3 (Fig. 9.25: ≈ 0.66) without moving the fixed point, on the
/// book's 1.5 m/s (our gait).
#[test]
fn event_based_control_places_the_slope_at_two_thirds() {
    let model = Model::rabbit();
    let gait = running::load_gait(&model, &repo().join("assets/gaits/run-1.5.json")).unwrap();
    let r = running::event_based(&model, &gait, 2.0 / 3.0, 0.33).unwrap();
    assert!(
        (r.closed_slope - 2.0 / 3.0).abs() < 0.02,
        "slope {} (open loop {}): {r}",
        r.closed_slope,
        r.mu
    );
    assert!(
        (r.closed_zeta_star / r.zeta_star - 1.0).abs() < 1e-3,
        "{} vs {}",
        r.closed_zeta_star,
        r.zeta_star
    );
    // The book's gains are of this size (k1 = 7.8e-5, k2 = 2.6e-5 for a 37 kg robot).
    assert!(r.k1 > 1e-5 && r.k1 < 1e-3, "{r}");
    // From 10 % faster (ζ × 1.21) the run converges toward ζ*, faster than without the
    // update (μ = 0.93): ten strides on the error is under half the open loop's.
    let open = running::run(
        &model,
        &gait,
        &RunSetup {
            strides: 12,
            ..RunSetup::default()
        },
        1.21,
    );
    let open_last = open.report.rows[10].zeta_take_off - r.zeta_star;
    let last = r.zeta[10] - r.zeta_star;
    assert!(
        last.abs() < 0.5 * open_last.abs(),
        "closed {:?}, open {:?}",
        r.zeta,
        open.report
            .rows
            .iter()
            .map(|x| x.zeta_take_off)
            .collect::<Vec<_>>()
    );
}

/// Book §9.6: a run on the compliant ground (9.58) with Table 9.2's constants and §9.6.2's
/// model errors sinks the stance leg end about 3 mm (the book's "≈ 3 mm"; 2.5 mm carries
/// RABBIT's weight statically) and lands with a force peak of thousands of newtons (Fig. 9.20:
/// ≈ 8000 N). It does not converge as the book's does: ζ grows stride after stride
/// (docs/running.md, "A run on the compliant ground").
#[test]
fn a_run_on_the_compliant_ground_sinks_about_three_millimetres() {
    let model = Model::rabbit();
    let gait = running::load_gait(&model, &repo().join("assets/gaits/run-1.5.json")).unwrap();
    let mut setup = running::CompliantSetup::book();
    setup.strides = 5;
    let r = running::compliant_run(&model, &gait, &setup).unwrap();
    assert_eq!(r.outcome, "ran 5 strides", "{r:?}");
    assert!(
        r.mid_stance_penetration > 0.002 && r.mid_stance_penetration < 0.004,
        "{r:?}"
    );
    assert!(
        r.peak_normal_force > 2000.0 && r.peak_normal_force.is_finite(),
        "{r:?}"
    );
}
