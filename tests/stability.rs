//! Stability of the thesis gait (thesis 3.4, 3.6.1, ch. 6; book ch. 4–5), held to the seeds'
//! numbers.

use walker_sim::control::stability::basin::{Basin, BasinSpec};
use walker_sim::control::stability::poincare::ReturnMap;
use walker_sim::control::stability::tune;
use walker_sim::control::{BoxedController, Gains, Gait, Scenario, ZeroDynamics, controllers};
use walker_sim::physics::{Disturbances, HybridSim, Model, SimConfig, State};
use walker_tests::{scratch, walker};

fn ctpd(model: &Model, gait: &Gait) -> impl Fn() -> BoxedController + Sync {
    let (m, g) = (model.clone(), gait.clone());
    move || controllers::build("ctpd", &m, &g).unwrap()
}

/// thesis Table 6.1: under computed torque + PD the largest |eigenvalue| of the stride map's
/// Jacobian is 0.75. Ours: 0.7510 (variational) and 0.7511 (stencil with the thesis' step rule).
#[test]
fn ctpd_stride_map_dominant_eigenvalue_is_0_75_by_both_jacobians() {
    let (m, g) = (Model::rabbit(), Gait::thesis());
    let f = ctpd(&m, &g);
    let map = ReturnMap::new(m.clone(), &f);
    let fp = map.fixed_point(&g.x_minus.to_vector()).unwrap();
    assert!(fp.residual < 1e-10);
    // The closed loop's orbit is near the thesis x- (3.75) but not on it: Table 3.1 is rounded.
    assert!((fp.x - g.x_minus.to_vector()).amax() < 0.12, "{}", fp.x);
    assert!((fp.step_time_s - 0.5155).abs() < 1e-3, "{}", fp.step_time_s);
    let (var, _, _) = map.jacobian_variational(&fp.x).unwrap();
    let sten = map.jacobian_stencil(&fp.x).unwrap();
    let (lv, ls) = (var.max_abs_eigenvalue(), sten.max_abs_eigenvalue());
    assert!((lv - 0.75).abs() <= 0.02, "variational {lv}");
    assert!((ls - 0.75).abs() <= 0.02, "stencil {ls}");
    assert!((lv - ls).abs() <= 1e-3, "variational {lv} vs stencil {ls}");
    assert!(
        var.eigenvalues[0].im.abs() < 1e-9,
        "the dominant mode is real"
    );
}

/// Why the thesis' step rule stops early: with a 1 kHz zero-order hold the stride map has
/// kinks wherever the impact time crosses a sampling instant, so stencils wider than ~1e-4
/// straddle them (entries off by up to ~1e-2). With h = 1e-5 the stencil and the variational
/// Jacobian agree entry by entry to 1e-5.
#[test]
fn narrow_stencil_and_variational_jacobians_agree_entry_by_entry() {
    let (m, g) = (Model::rabbit(), Gait::thesis());
    let f = ctpd(&m, &g);
    let map = ReturnMap::new(m.clone(), &f);
    let fp = map.fixed_point(&g.x_minus.to_vector()).unwrap();
    let (var, _, _) = map.jacobian_variational(&fp.x).unwrap();
    let narrow = map.jacobian_fixed_step(&fp.x, 1e-5).unwrap();
    let d = (var.jacobian - narrow).amax();
    assert!(d < 1e-5, "max entry difference {d}");
}

/// thesis (3.51), (3.53): the Table 3.1 gait's hybrid zero dynamics exist and are stable, and
/// δ_zero² is the full-order map's dominant eigenvalue (book Lemma C.5, exact on an exact HZD).
/// Ours: δ² = 0.7448 against 0.7510. The gap (0.006) is because the rounded coefficients do
/// not satisfy the invariance conditions (3.38), (3.43) exactly, so Z is not quite invariant
/// under the impact and the full closed loop runs a nearby orbit off Z.
#[test]
fn zero_dynamics_exist_are_stable_and_match_the_full_order_map() {
    let (m, g) = (Model::rabbit(), Gait::thesis());
    let zd = ZeroDynamics::new(&m, &g, 2001);
    assert!(zd.exists && zd.stable, "{zd:?}");
    assert!(
        zd.v_zero_minus < 0.0,
        "δ < 1 is V_zero(θ-) < 0 (thesis 3.4)"
    );
    assert!(zd.zeta_star > zd.v_zero_max / zd.delta_zero_sq);
    let f = ctpd(&m, &g);
    let map = ReturnMap::new(m.clone(), &f);
    let fp = map.fixed_point(&g.x_minus.to_vector()).unwrap();
    let (lin, _, _) = map.jacobian_variational(&fp.x).unwrap();
    let gap = (zd.delta_zero_sq - lin.max_abs_eigenvalue()).abs();
    assert!(
        gap < 0.05,
        "δ² = {} vs {}",
        zd.delta_zero_sq,
        lin.max_abs_eigenvalue()
    );
    // The zero-dynamics step time is the thesis' ~0.5 s (Fig. 3.2).
    let t = zd.step_time_s.unwrap();
    assert!((t - 0.50).abs() < 0.02, "{t}");
    // The restricted map's fixed point is a fixed point.
    assert!((zd.rho(zd.zeta_star) - zd.zeta_star).abs() < 1e-9 * zd.zeta_star);
}

/// thesis Table 6.1, doubled torso mass: the thesis reports 0.94 and, from x-, a fall after
/// two steps. From the thesis x- our heavy walker also falls in its second step; Newton finds
/// a different, faster periodic orbit (0.30 s steps) whose largest |eigenvalue| is 0.86 — a
/// complex pair — less stable than the nominal 0.75 but stable.
#[test]
fn doubled_torso_mass_falls_from_x_minus_and_has_a_faster_orbit() {
    let (m, g) = (Model::rabbit(), Gait::thesis());
    let heavy = Model::new(m.params.with_torso_mass_scale(2.0)).unwrap();
    let f = ctpd(&m, &g);
    let sim = HybridSim::new(
        heavy.clone(),
        SimConfig {
            steps: 10,
            ..SimConfig::default()
        },
        Disturbances::default(),
        &g.x_minus,
    );
    let (traj, outcome) = sim.run(f().as_mut());
    assert!(!outcome.walked() && traj.impacts.len() <= 2, "{outcome}");
    let map = ReturnMap::new(heavy.clone(), &f);
    let fp = map.fixed_point(&g.x_minus.to_vector()).unwrap();
    let (lin, _, _) = map.jacobian_variational(&fp.x).unwrap();
    let lmax = lin.max_abs_eigenvalue();
    assert!(lmax > 0.8 && lmax < 0.9, "{lmax}");
    assert!((fp.step_time_s - 0.30).abs() < 0.02, "{}", fp.step_time_s);
    // The orbit is walkable: 10 steps from its fixed point.
    let sim = HybridSim::new(
        heavy,
        SimConfig {
            steps: 10,
            ..SimConfig::default()
        },
        Disturbances::default(),
        &State::from_vector(&fp.x),
    );
    assert!(sim.run(f().as_mut()).1.walked());
}

/// thesis §6.1: the nominal point walks the six steps; far torso errors fall.
#[test]
fn basin_nominal_point_walks_six_steps_and_far_offsets_fall() {
    let scenario = Scenario {
        controller: "ctpd-sat".into(),
        ..Scenario::default()
    };
    let spec = BasinSpec {
        q5_range: (-0.3, 0.3),
        dq5dot_range: (-2.0, 2.0),
        nx: 3,
        ny: 3,
        steps: 6,
    };
    let b = Basin::compute(&scenario, &spec, &|| {}).unwrap();
    let grid = b.steps_grid();
    assert_eq!(grid[1][1], 6, "nominal point");
    for (r, c) in [(0, 0), (0, 2), (2, 0), (2, 2), (0, 1), (2, 1)] {
        assert!(
            grid[r][c] < 6,
            "offset ({}, {}) should fall: {grid:?}",
            b.cells[r][c].dq5,
            b.cells[r][c].dq5dot
        );
    }
    assert!((b.fraction_walked() - 1.0 / 9.0).abs() < 1e-12 || b.fraction_walked() < 0.5);
}

/// thesis §3.6.1: the search's cost prefers the thesis gains to its starting point, and one
/// sweep from the start lowers it.
#[test]
fn gain_search_cost_prefers_the_thesis_gains() {
    let (m, g) = (Model::rabbit(), Gait::thesis());
    let (start, _) = tune::cost(&m, &m, &g, &Gains::uniform(20.0, 20.0));
    let (thesis, lmax) = tune::cost(&m, &m, &g, &Gains::thesis());
    assert!(thesis < start, "{thesis} vs {start}");
    assert!((lmax - 0.751).abs() < 1e-3);
    let path = tune::tune_pd(
        &m,
        &m,
        &g,
        Gains::uniform(20.0, 20.0),
        10.0,
        1,
        &mut |_, _| {},
    );
    assert!(path.len() == 2 && path[1].cost < path[0].cost);
}

#[test]
fn cli_reports_the_zero_dynamics_and_the_stride_map() {
    let z = walker(&["zero-dynamics", "--json"]);
    assert_eq!(z.code, 0, "{}", z.stderr);
    let v = z.json();
    for key in [
        "delta_zero_sq",
        "v_zero_minus",
        "v_zero_max",
        "zeta_star",
        "exists",
        "stable",
        "theta_plus",
        "theta_minus",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    assert_eq!(v["exists"], true);
    let png = scratch("zd.png");
    let z = walker(&["zero-dynamics", "--png", png.to_str().unwrap()]);
    assert_eq!(z.code, 0, "{}", z.stderr);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);

    let p = walker(&["poincare", "--json", "--method", "variational"]);
    assert_eq!(p.code, 0, "{}", p.stderr);
    let v = p.json();
    assert_eq!(v["fixed_point"].as_array().unwrap().len(), 10);
    assert_eq!(v["eigenvalues"].as_array().unwrap().len(), 10);
    assert!((v["max_abs_eigenvalue"].as_f64().unwrap() - 0.751).abs() < 1e-3);
    assert!(v["step_time_s"].as_f64().unwrap() > 0.5 && v["method"] == "variational");
}

#[test]
fn cli_basin_writes_a_heatmap_and_reports_the_fraction() {
    let png = scratch("basin.png");
    let csv = scratch("basin.csv");
    let b = walker(&[
        "basin",
        "--grid",
        "5x5",
        "--json",
        "--png",
        png.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(b.code, 0, "{}", b.stderr);
    let f = b.json()["fraction_walked"].as_f64().unwrap();
    assert!(f > 0.0 && f < 1.0, "{f}");
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 26);
}

#[test]
fn bad_analysis_inputs_are_clear_errors() {
    for (args, needle) in [
        (&["basin", "--grid", "0x5"][..], "--grid"),
        (&["basin", "--q5-range", "0.2,-0.2"][..], "--q5-range"),
        (&["basin", "--dq5dot-range", "a,b"][..], "--dq5dot-range"),
        (
            &["basin", "--controller", "nope", "--grid", "2x2"][..],
            "unknown controller",
        ),
        (&["poincare", "--method", "guess"][..], "--method"),
        (
            &["poincare", "--torso-mass-scale", "-1"][..],
            "--torso-mass-scale",
        ),
    ] {
        let r = walker(args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stdout);
        assert!(
            r.stderr.contains(needle) && r.stderr.trim_end().lines().count() == 1,
            "{args:?}: {}",
            r.stderr
        );
    }
}

/// A gait whose zero dynamics do not exist: reported as such, and the stride map refuses.
#[test]
fn a_gait_without_a_periodic_orbit_is_reported_not_a_crash() {
    let mut v: serde_json::Value = serde_json::from_str(&Gait::thesis().to_json()).unwrap();
    // Open the stance hip by 0.3 rad through the step: the torso leans back, the centre of
    // mass stays behind the stance foot for longer and the fixed point's energy no longer
    // clears the potential barrier (3.53): δ² = 0.497, stable but not existing.
    for a in v["alpha"][0].as_array_mut().unwrap() {
        *a = serde_json::json!(a.as_f64().unwrap() - 0.3);
    }
    // x- moves with it (q1 − 0.3, q5 + 0.3 keeps its phase θ- = −q1 − q3/2 − q5), so the file
    // still ends its step where its constraints do.
    let x = v["x_minus"].as_array_mut().unwrap();
    x[0] = serde_json::json!(x[0].as_f64().unwrap() - 0.3);
    x[4] = serde_json::json!(x[4].as_f64().unwrap() + 0.3);
    let path = scratch("bad-gait.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let z = walker(&["zero-dynamics", "--json", "--gait", path.to_str().unwrap()]);
    assert_eq!(z.code, 0, "{}", z.stderr);
    let zj = z.json();
    assert_eq!(zj["exists"], false, "{zj}");
    let p = walker(&["poincare", "--gait", path.to_str().unwrap()]);
    assert_eq!(p.code, 2);
    assert!(
        p.stderr.starts_with("error: ") && p.stderr.trim_end().lines().count() == 1,
        "{}",
        p.stderr
    );
}
