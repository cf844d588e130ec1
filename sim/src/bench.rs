//! `walker bench`: the performance table. Each row is the median over repeated batches of the
//! time per call (the machines are shared: medians, never single runs).

use crate::error::{Error, Result};
use serde::Serialize;
use std::fmt;
use std::hint::black_box;
use std::time::Instant;
use walker_control::Scenario;
use walker_control::controllers::mpc::{MpcOptions, QpMethod};
use walker_control::controllers::timed::{Timed, median_p99};
use walker_control::gait::Gait;
use walker_control::stability::basin::{Basin, BasinSpec};
use walker_control::stability::poincare::ReturnMap;
use walker_physics::{Model, Rates, State, Torques, Vec2, rnea};

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRow {
    pub name: String,
    /// Median seconds per call.
    pub seconds: f64,
    pub note: String,
}

/// The performance table (`walker bench`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    pub schema_version: u32,
    pub rows: Vec<BenchRow>,
}

impl fmt::Display for BenchReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(out, "{:<58} {:>12}  note", "benchmark", "median")?;
        for r in &self.rows {
            writeln!(out, "{:<58} {:>12}  {}", r.name, human(r.seconds), r.note)?;
        }
        Ok(())
    }
}

/// Median seconds per call of `f`, over `batches` batches sized to take ~`target` s each.
pub fn median_seconds(batches: usize, target: f64, mut f: impl FnMut()) -> f64 {
    let mut n = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        let e = t.elapsed().as_secs_f64();
        if e > target / 4.0 || n > 1 << 30 {
            n = ((n as f64) * target / e.max(1e-9)).ceil().max(1.0) as usize;
            break;
        }
        n *= 4;
    }
    let mut times: Vec<f64> = (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_secs_f64() / n as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn human(seconds: f64) -> String {
    if seconds < 1e-6 {
        format!("{:.1} ns", seconds * 1e9)
    } else if seconds < 1e-3 {
        format!("{:.2} µs", seconds * 1e6)
    } else if seconds < 1.0 {
        format!("{:.2} ms", seconds * 1e3)
    } else {
        format!("{seconds:.2} s")
    }
}

/// The median time of the fixed-size path's forward dynamics (`None` if the tree is not of
/// size `N`).
fn fixed_seconds<const N: usize>(
    tree: &walker_physics::robot::tree::Tree,
    q: &nalgebra::DVector<f64>,
    dq: &nalgebra::DVector<f64>,
    tau: &nalgebra::DVector<f64>,
    batches: usize,
    target: f64,
) -> Option<f64> {
    use nalgebra::SVector;
    let fixed = walker_physics::robot::tree::fixed::FixedTree::<N>::new(tree)?;
    let (q, dq, tau) = (
        SVector::<f64, N>::from_column_slice(q.as_slice()),
        SVector::<f64, N>::from_column_slice(dq.as_slice()),
        SVector::<f64, N>::from_column_slice(tau.as_slice()),
    );
    Some(median_seconds(batches, target, || {
        black_box(fixed.forward_dynamics(black_box(&q), &dq, &tau));
    }))
}

/// Times the plant, the controllers, the twins, the analyses and the gait design; `quick`
/// takes fewer repetitions (noisier medians).
pub fn bench(quick: bool) -> Result<BenchReport> {
    let (batches, target) = if quick { (5, 0.02) } else { (15, 0.1) };
    let model = Model::rabbit();
    let gait = Gait::thesis();
    let x = gait.x_minus;
    let u = Torques::new(20.0, -30.0, 10.0, 5.0);
    let push = Vec2::new(40.0, 0.0);
    let mut rows: Vec<(String, f64, String)> = Vec::new();

    let fd = median_seconds(batches, target, || {
        black_box(model.forward_dynamics(black_box(&x), black_box(&u), None));
    });
    rows.push((
        "forward dynamics q'' (D, C, G, Cholesky)".into(),
        fd,
        "target ≤ 0.5 µs".into(),
    ));
    let fd_push = median_seconds(batches, target, || {
        black_box(model.forward_dynamics(black_box(&x), black_box(&u), Some(&push)));
    });
    rows.push((
        "forward dynamics with a torso push".into(),
        fd_push,
        String::new(),
    ));
    // Any robot's (physics/src/robot/tree.rs, heap-allocated matrices): RABBIT's file and
    // the seven-link walker with feet of book Table 10.1.
    for (name, dof) in [("rabbit", 5usize), ("feet7", 7)] {
        let path = walker_physics::robot::find(name);
        let Ok(robot) = walker_physics::Robot::load(&path) else {
            continue;
        };
        let first = robot.file.legs.contacts[0][0].clone();
        let Ok(tree) = walker_physics::robot::tree::Tree::new(&robot, &first) else {
            continue;
        };
        let q = nalgebra::DVector::from_fn(dof, |i, _| 0.3 * (i as f64 + 1.0).sin() + 2.0);
        let dq = nalgebra::DVector::from_fn(dof, |i, _| (i as f64).cos());
        let u = nalgebra::DVector::from_element(tree.input.ncols(), 10.0);
        let t = median_seconds(batches, target, || {
            black_box(tree.forward_dynamics(black_box(&q), &dq, &u));
        });
        rows.push((
            format!("forward dynamics of any robot (Tree), {name}"),
            t,
            format!("{dof} coordinates, the generic path"),
        ));
        let tau = &tree.input * &u;
        let fixed = match dof {
            5 => fixed_seconds::<5>(&tree, &q, &dq, &tau, batches, target),
            7 => fixed_seconds::<7>(&tree, &q, &dq, &tau, batches, target),
            _ => None,
        };
        if let Some(t) = fixed {
            rows.push((
                format!("forward dynamics of any robot (FixedTree), {name}"),
                t,
                format!("{dof} coordinates, fixed size (python/benchmarks: against mj_forward)"),
            ));
        }
    }
    let ddq = Rates::new(1.0, -2.0, 3.0, -4.0, 0.5);
    let ne = median_seconds(batches, target, || {
        black_box(rnea::inverse_dynamics(
            &model.params,
            black_box(&x.q),
            &x.dq,
            &ddq,
        ));
    });
    rows.push((
        "recursive Newton–Euler inverse dynamics".into(),
        ne,
        String::new(),
    ));
    let imp = median_seconds(batches, target, || {
        black_box(model.impact(black_box(&x)));
    });
    rows.push(("impact map (9x9 solve)".into(), imp, String::new()));
    let grf = median_seconds(batches, target, || {
        black_box(model.ground_reaction(black_box(&x), &u, None));
    });
    rows.push(("ground reaction, thesis (3.55)".into(), grf, String::new()));

    let scenario = Scenario::default();
    let mut ctl = walker_control::controllers::build("ctpd", &model, &gait)?;
    let post: State = model.impact(&x).post;
    let ct = median_seconds(batches, target, || {
        black_box(ctl.control(0.0, black_box(&post)));
    });
    rows.push((
        "computed torque + PD, one 1 kHz tick".into(),
        ct,
        String::new(),
    ));

    let mut steps_done = 0;
    let mut sim_time = 0.0;
    let ten = median_seconds(batches.min(9), target * 2.0, || {
        let setup = scenario.build().expect("default scenario builds");
        let mut c = setup.controller;
        let (traj, outcome) = setup.sim.run(c.as_mut());
        steps_done = traj.impacts.len();
        sim_time = traj.impacts.last().map_or(0.0, |i| i.t);
        black_box(outcome);
    });
    rows.push((
        format!("10 steps of ctpd at 1 kHz ({steps_done} steps, {sim_time:.2} s simulated)"),
        ten,
        format!("{:.0}x real time (target ≥ 1000x)", sim_time / ten),
    ));

    // The analytic plant against the rapier twins, one step each at the same dt.
    let dt = 1e-4;
    let post: State = model.impact(&x).post;
    let mut xv = post.to_vector();
    let rk4 = median_seconds(batches, target, || {
        let mut f = |v: &nalgebra::SVector<f64, 10>| {
            let s = State::from_vector(v);
            let acc = model.forward_dynamics(&s, &u, None);
            let mut d = nalgebra::SVector::<f64, 10>::zeros();
            d.fixed_rows_mut::<5>(0).copy_from(&s.dq);
            d.fixed_rows_mut::<5>(5).copy_from(&acc);
            d
        };
        xv = walker_physics::integrate::rk4_step(&mut f, black_box(&xv), dt);
        if !xv.iter().all(|v| v.is_finite()) {
            xv = post.to_vector();
        }
    });
    rows.push((
        "analytic plant: one RK4 step (dt = 1e-4 s)".into(),
        rk4,
        String::new(),
    ));
    let mut pinned = walker_twin::PinnedTwin::new(&model.params, 0.0, &post, dt);
    let mut pinned_steps = 0;
    let rapier = median_seconds(batches, target, || {
        pinned.step(black_box(&u));
        pinned_steps += 1;
        if pinned_steps % 1000 == 0 {
            pinned.set_state(&post);
        }
    });
    rows.push((
        "rapier pinned multibody: one step (dt = 1e-4 s)".into(),
        rapier,
        format!("{:.1}x the analytic RK4 step", rapier / rk4),
    ));
    let mut floating = walker_twin::floating::FloatingTwin::new(&model, 0.0, &post, dt);
    let mut floating_steps = 0;
    let contact = median_seconds(batches, target, || {
        floating.step(black_box(&Torques::zeros()), Vec2::zeros());
        floating_steps += 1;
        if floating_steps % 1000 == 0 {
            floating.stance = 0;
            floating.set_state(&model, 0.0, &post);
        }
    });
    rows.push((
        "rapier floating multibody with foot contacts: one step".into(),
        contact,
        format!("{:.1}x the analytic RK4 step", contact / rk4),
    ));

    // The predictive controllers: whole 10-step runs, and every tick timed inside them.
    for (name, options, target_note) in [
        (
            "mpc",
            MpcOptions::default(),
            "target ≥ 10x real time; tick ≤ 50 µs",
        ),
        ("power", MpcOptions::default(), ""),
        ("mpc-plus", MpcOptions::default(), ""),
        (
            "mpc",
            MpcOptions {
                qp: Some(QpMethod::Clarabel),
                ..MpcOptions::default()
            },
            "every QP by Clarabel",
        ),
    ] {
        let scenario = Scenario {
            controller: name.into(),
            mpc: options,
            ..Scenario::default()
        };
        let mut ticks = Vec::new();
        let mut sim_time = 0.0;
        let mut done = 0;
        let run = median_seconds(if quick { 1 } else { 3 }, 0.0, || {
            let setup = scenario.build().expect("predictive scenario builds");
            let mut timed = Timed::recording(setup.controller);
            let (traj, outcome) = setup.sim.run(&mut timed);
            sim_time = traj.impacts.last().map_or(0.0, |i| i.t);
            done = traj.impacts.len();
            ticks = timed.ticks_us().to_vec();
            black_box(outcome);
        });
        let stats = median_p99(&ticks).unwrap_or((f64::NAN, f64::NAN));
        let label = if scenario.mpc.is_empty() {
            name.to_string()
        } else {
            format!("{name}, Clarabel")
        };
        rows.push((
            format!("{label} tick (prediction + QP), median of a run"),
            stats.0 * 1e-6,
            format!("p99 {:.1} µs; {target_note}", stats.1),
        ));
        rows.push((
            format!("10 steps of {label} ({done} done, {sim_time:.2} s simulated)"),
            run,
            format!("{:.0}x real time", sim_time / run),
        ));
    }

    // Stability analyses (slower: few repetitions).
    let slow = if quick { 1 } else { 3 };
    let factory =
        || walker_control::controllers::build("ctpd", &model, &gait).expect("ctpd exists");
    let map = ReturnMap::new(model.clone(), &factory);
    let fp = map
        .fixed_point(&gait.x_minus.to_vector())
        .map_err(|e| Error::Analysis(e.to_string()))?;
    let mut sims = 0;
    let stencil = median_seconds(slow, 0.0, || {
        sims = map.jacobian_stencil(&fp.x).expect("stencil").simulations;
    });
    rows.push((
        format!("Poincaré Jacobian, stencil (6.2)-(6.3), ctpd ({sims} sims)"),
        stencil,
        "target < 2 s (thesis: ≥ 1200 sims)".into(),
    ));
    let variational = median_seconds(slow, 0.0, || {
        black_box(map.jacobian_variational(&fp.x).expect("variational"));
    });
    rows.push((
        "Poincaré Jacobian, variational equations, ctpd".into(),
        variational,
        format!(
            "target < 0.2 s; {:.0}x faster than the stencil",
            stencil / variational
        ),
    ));
    let basin_scenario = Scenario {
        controller: "ctpd-sat".into(),
        ..Scenario::default()
    };
    let spec = BasinSpec::thesis(41, 41);
    let basin = median_seconds(slow, 0.0, || {
        black_box(Basin::compute(&basin_scenario, &spec, &|| {}).expect("basin"));
    });
    rows.push((
        format!(
            "basin 41x41, 6 steps, ctpd-sat ({} threads)",
            rayon::current_num_threads()
        ),
        basin,
        "target < 60 s".into(),
    ));

    rows.extend(sweep_rows(quick)?);
    rows.extend(stride_rows(batches, target, &model)?);
    rows.extend(running_rows(batches, target, &model)?);

    // The headline: the thesis' 0.8 m/s design from its initial guess (3.67)/(3.68).
    let design = walker_control::design::Design::new(
        model.clone(),
        walker_control::design::DesignSpec::default(),
    )?;
    let guess = walker_control::design::thesis_guess(&model, 0.4)
        .ok_or_else(|| Error::Analysis("the thesis guess cannot be built".into()))?;
    let mut iterations = 0;
    let optimize = median_seconds(slow, 0.0, || {
        let o = design
            .solve_refined(&guess, &Default::default(), &mut |_, _| {})
            .expect("the design runs");
        iterations = o.iterations;
    });
    rows.push((
        format!("gait design 0.8 m/s, 0.4 m, thesis guess ({iterations} SQP iterations)"),
        optimize,
        "target < 10 s (book: ~1 min with fmincon)".into(),
    ));

    Ok(BenchReport {
        schema_version: crate::report::SCHEMA_VERSION,
        rows: rows
            .into_iter()
            .map(|(name, seconds, note)| BenchRow {
                name,
                seconds,
                note,
            })
            .collect(),
    })
}

/// Running (book ch. 9) on the shipped `run-1.0` gait: the flight and the landing, the plan
/// of one flight (a5 solved), one stride in the 1 kHz loop, the closed form and the
/// simulated stride map. None when the gait file is not there.
fn running_rows(batches: usize, target: f64, model: &Model) -> Result<Vec<(String, f64, String)>> {
    use walker_physics::running::flight::FlightState;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/gaits/run-1.0.json");
    let path = std::path::Path::new(path);
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let gait = crate::running::load_gait(model, path)?;
    let x = gait.stance.x_minus;
    let take_off = FlightState::from_stance(model, &x, Vec2::zeros());
    let u = Torques::new(20.0, -30.0, 10.0, 5.0);
    let mut rows = Vec::new();
    let flight = median_seconds(batches, target, || {
        black_box(model.flight_acceleration(black_box(&take_off), &u, None));
    });
    rows.push(("flight dynamics (book 3.85)".into(), flight, String::new()));
    let target_landing = gait.landing(model);
    let plan = median_seconds(batches, target, || {
        black_box(
            walker_control::running::flight::FlightPlan::new(
                model,
                &target_landing,
                black_box(&take_off),
                &gait.a5,
            )
            .ok(),
        );
    });
    rows.push((
        "flight plan, a5 solved (book 9.51–9.57)".into(),
        plan,
        "once per take-off".into(),
    ));
    let pre = gait
        .orbit_flight(model)
        .map_err(|e| Error::Analysis(format!("run-1.0: {e:?}")))?
        .reference(model, 1.0);
    let landing = median_seconds(batches, target, || {
        black_box(model.landing(black_box(&pre)));
    });
    rows.push(("landing impact (book 3.98)".into(), landing, String::new()));
    // Two landings: a flight, a stance, the next flight (one stride, and one flight more).
    let setup = crate::running::RunSetup {
        strides: 2,
        ..Default::default()
    };
    let stride = median_seconds(batches.min(5), 0.0, || {
        black_box(crate::running::run(model, &gait, &setup, 1.0));
    });
    rows.push((
        "a running stride and a flight, 1 kHz".into(),
        stride,
        format!(
            "{:.3} s of running",
            gait.stats
                .as_ref()
                .and_then(|s| s["period_s"].as_f64())
                .unwrap_or(f64::NAN)
        ),
    ));
    let closed = median_seconds(batches, target, || {
        black_box(
            walker_control::running::stride_map::coefficients_of(model, &gait.stance)
                .closed_form()
                .ok(),
        );
    });
    rows.push((
        "closed-form stride map (book 9.33–9.44)".into(),
        closed,
        String::new(),
    ));
    let measured = median_seconds(batches.min(3), 0.0, || {
        black_box(
            crate::running::measure_map(model, &gait, &crate::running::RunSetup::default()).ok(),
        );
    });
    rows.push((
        "simulated stride map, fixed point and slope".into(),
        measured,
        "walker poincare of a running gait".into(),
    ));
    // The "converges in under a minute": a running design at 1.1 m/s from the
    // shipped 1.2 m/s gait, as `walker optimize --run --speed 1.1` starts.
    let from = path.with_file_name("run-1.2.json");
    if from.is_file() {
        let request = crate::running::RunDesignRequest {
            spec: walker_control::running::design::RunDesignSpec {
                speed: 1.1,
                max_torso_per_rate: Some(0.002),
                ..Default::default()
            },
            from: Some(from),
            out: None,
            name: None,
        };
        let mut iterations = 0;
        let design = median_seconds(1, 0.0, || {
            let r = crate::running::optimize(&request, &mut |_| {}).expect("the design runs");
            iterations = r.iterations;
        });
        rows.push((
            format!("running gait design 1.1 m/s from run-1.2 ({iterations} SQP iterations)"),
            design,
            "target < 60 s (book §9.8: fmincon)".into(),
        ));
    }
    Ok(rows)
}

/// The 201x201 push-recovery map of `docs/sweeps.md` (force -80..80 N x onset phase 0..1 of
/// the first step, 0.2 s, 15 steps) for one controller.
fn push_map(controller: &str) -> Result<crate::sweep::spec::SweepSpec> {
    let base = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/nominal.toml"
    );
    let text = format!(
        "base = {base:?}\nsteps = 15\n[push]\nstep = 0\nduration_s = 0.2\n\
         [[axis]]\nfield = \"push.force\"\nfrom = -80.0\nto = 80.0\ncount = 201\n\
         [[axis]]\nfield = \"push.onset_phase\"\nfrom = 0.0\nto = 1.0\ncount = 201\n\
         [[axis]]\nfield = \"controller\"\nvalues = [{controller:?}]\n"
    );
    crate::sweep::spec::SweepSpec::parse(&text)
}

/// Sweep throughput, one core: the mean time of a run of the 201x201 push-recovery map (a
/// fixed spread of its runs, falls included), and of an undisturbed 15-step run; with the
/// map's projected time on this machine's cores (#17's targets: 60 s for `ctpd-sat`, 15 min
/// for `mpc-plus`, on 2 cores).
fn sweep_rows(quick: bool) -> Result<Vec<(String, f64, String)>> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rows = Vec::new();
    for (controller, sample, target) in [("ctpd-sat", 96, 60.0), ("mpc-plus", 24, 900.0)] {
        let spec = push_map(controller)?;
        let runs = spec.runs()?;
        let sample = if quick { sample / 4 } else { sample };
        // Runs spread over the whole map (a stride coprime with its size).
        let picks: Vec<u64> = (0..sample as u64).map(|i| (i * 4211 + 17) % runs).collect();
        let mut walked = 0;
        let per_run = median_seconds(if quick { 1 } else { 3 }, 0.0, || {
            walked = 0;
            for &k in &picks {
                walked += u32::from(crate::sweep::row::run(&spec, k).expect("a map run").walked);
            }
        }) / sample as f64;
        let map = per_run * runs as f64 / cores as f64;
        rows.push((
            format!("sweep run of the 201x201 push map, {controller} ({sample} of its runs)"),
            per_run,
            format!(
                "{:.0} runs/s/core, {walked} of {sample} walked; the map ≈ {map:.0} s on {cores} \
                 cores (target < {target:.0} s on 2)",
                1.0 / per_run
            ),
        ));
        let undisturbed = 100 * 201; // the 101st force of 201 from -80 N: 0 N
        let nominal = crate::sweep::row::run(&spec, undisturbed)?;
        let whole = median_seconds(if quick { 1 } else { 3 }, 0.0, || {
            black_box(crate::sweep::row::run(&spec, undisturbed).expect("a run"));
        });
        rows.push((
            format!(
                "one 15-step {controller} run, undisturbed ({})",
                if nominal.walked { "walks" } else { "falls" }
            ),
            whole,
            format!("{:.0} runs/s/core", 1.0 / whole),
        ));
    }
    Ok(rows)
}

/// The event-based PI layer's cost at an impact (#18's target: < 5 µs, nothing per tick): the
/// law and the rebuild of the controller on the updated gait, for `ctpd` and `mpc-plus`.
fn stride_rows(batches: usize, target: f64, model: &Model) -> Result<Vec<(String, f64, String)>> {
    use walker_control::controllers::schedule::GaitSchedule;
    use walker_control::controllers::stride::{self, StridePi};
    use walker_physics::Controller;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/gaits/hzd-0.5.json");
    let gait = Gait::load(std::path::Path::new(path))?;
    let d = stride::direction(model, &gait)
        .ok_or_else(|| Error::Analysis("hzd-0.5 does not walk a step".into()))?;
    let (c, _) = d
        .choose(5.0, 2.0)
        .ok_or_else(|| Error::Analysis("no admissible coefficient".into()))?;
    let post = model.impact(&gait.x_minus).post;
    let mut rows = Vec::new();
    for name in ["ctpd", "mpc-plus"] {
        let mut schedule = GaitSchedule::new(name, model, &gait, &MpcOptions::default())?;
        schedule.set_stride(StridePi::new(
            5.0,
            2.0,
            0.5,
            0,
            gait.alpha,
            stride::delta_alpha(&c),
        ));
        let mut t = 0.0;
        let per_impact = median_seconds(batches, target, || {
            // Steps of 0.81 s: the law sees a rate of 0.49 m/s and keeps moving w.
            t += 0.81;
            schedule.on_impact(t, black_box(&post));
        });
        rows.push((
            format!("event-based PI at an impact (book 7.26), {name}"),
            per_impact,
            "target < 5 µs; nothing per tick".into(),
        ));
    }
    // Both stride layers at an impact that keeps the gait (the state at hzd-0.5's fixed point):
    // the library's nearest-σ search, then the PI law.
    let both = walker_control::scenario::Session::new(
        &Scenario {
            controller: "ctpd".into(),
            gait: Some(path.into()),
            stride: walker_control::scenario::StrideSpec {
                mode: walker_control::scenario::StrideMode::LibraryPi,
                ..Default::default()
            },
            ..Scenario::default()
        },
        walker_control::scenario::Timing::Off,
    )?;
    let mut schedule = both.controller.inner.clone();
    let mut t = 0.0;
    let per_impact = median_seconds(batches, target, || {
        t += 0.81;
        schedule.on_impact(t, black_box(&post));
    });
    rows.push((
        "library + PI at an impact (nearest σ, then 7.26), ctpd".into(),
        per_impact,
        "target < 5 µs; nothing per tick".into(),
    ));
    // The friction check's gentle transition (0.5 → 0.6 m/s from hzd-0.5's fixed point, where
    // the book's step needs 0.62 of μ 0.6): a fresh check each time, so the search is timed
    // whole, as at the first impact that asks for it.
    let faster = Gait::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/gaits/hzd-0.6.json"
    )))?;
    let search = median_seconds(batches.min(5), target, || {
        let mut check = walker_control::gait::transition::FrictionCheck::new(0.6)
            .with_motors(Torques::from(walker_control::THESIS_LIMITS));
        black_box(check.gentle(model, &gait, &faster, black_box(&post)));
    });
    rows.push((
        "gentle transition search at an impact (0.5 → 0.6 m/s, μ 0.6)".into(),
        search,
        "once per refused transition; the book's own step is checked first".into(),
    ));
    // The lean layer acts every tick: the same controller without and with it.
    let mid = State::new(gait.x_minus.q, gait.x_minus.dq * 0.9);
    let tick_cost = |lean: bool| {
        let mut schedule =
            GaitSchedule::new("ctpd", model, &gait, &MpcOptions::default()).expect("ctpd builds");
        if lean {
            schedule.set_lean(Some(walker_control::controllers::lean::Lean::new(
                model,
                Default::default(),
            )));
        }
        let mut t = 0.0;
        median_seconds(batches, target, || {
            t += 1e-3;
            black_box(schedule.control(t, black_box(&mid)));
        })
    };
    let (plain, leaning) = (tick_cost(false), tick_cost(true));
    rows.push(("ctpd tick, no layer".into(), plain, String::new()));
    rows.push((
        "ctpd tick with the lean layer (σ, Σ m x, set_alpha)".into(),
        leaning,
        format!("the layer: {:+.2} µs a tick", (leaning - plain) * 1e6),
    ));
    Ok(rows)
}
