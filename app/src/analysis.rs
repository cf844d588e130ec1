//! The analysis commands: zero dynamics, Poincaré map, basin of attraction, gain search.

use crate::chart::{self, Marker, Panel, Series};
use anyhow::{Context, Result, bail};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};
use walker_control::basin::{Basin, BasinSpec};
use walker_control::poincare::{Linearization, ReturnMap};
use walker_control::{Gait, Scenario, ZeroDynamics, controllers};
use walker_physics::{Model, Params};

fn load_gait(path: &Option<PathBuf>) -> Result<Gait> {
    Ok(match path {
        Some(p) => Gait::load(p)?,
        None => Gait::thesis(),
    })
}

fn load_model(path: &Option<PathBuf>) -> Result<Model> {
    let params = match path {
        Some(p) => Params::load(p)?,
        None => Params::RABBIT,
    };
    Ok(Model::new(params)?)
}

/// `walker zero-dynamics`.
pub fn zero_dynamics(
    gait: &Option<PathBuf>,
    params: &Option<PathBuf>,
    as_json: bool,
    png: Option<&Path>,
    out: &mut dyn Write,
) -> Result<()> {
    let gait = load_gait(gait)?;
    let model = load_model(params)?;
    let zd = ZeroDynamics::new(&model, &gait, 2001);
    if let Some(path) = png {
        zero_dynamics_png(&zd, &gait.name, path)?;
    }
    if as_json {
        let v = json!({
            "gait": gait.name,
            "theta_plus": zd.theta_plus,
            "theta_minus": zd.theta_minus,
            "delta_zero_sq": zd.delta_zero_sq,
            "v_zero_minus": zd.v_zero_minus,
            "v_zero_max": zd.v_zero_max,
            "zeta_star": zd.zeta_star,
            "exists": zd.exists,
            "stable": zd.stable,
            "step_time_s": zd.step_time_s,
            "inertia_range": [min(&zd.inertia), max(&zd.inertia)],
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        writeln!(out, "hybrid zero dynamics of gait `{}`", gait.name)?;
        writeln!(
            out,
            "  theta+ .. theta-        {:.4} .. {:.4} rad",
            zd.theta_plus, zd.theta_minus
        )?;
        writeln!(
            out,
            "  I(theta)                {:.3} .. {:.3} kg m²",
            min(&zd.inertia),
            max(&zd.inertia)
        )?;
        writeln!(
            out,
            "  delta_zero²             {:.4}   (stable if 0 < δ² < 1, thesis 3.51)",
            zd.delta_zero_sq
        )?;
        writeln!(out, "  V_zero(theta-)          {:.2}", zd.v_zero_minus)?;
        writeln!(out, "  V_zero max              {:.2}", zd.v_zero_max)?;
        writeln!(
            out,
            "  zeta*                   {:.2}   (ρ(ζ*) = ζ*, thesis 3.50)",
            zd.zeta_star
        )?;
        writeln!(
            out,
            "  exists (3.53)           {}   (ζ* > V_max/δ² = {:.2})",
            zd.exists,
            zd.v_zero_max / zd.delta_zero_sq
        )?;
        writeln!(out, "  stable (3.51)           {}", zd.stable)?;
        match zd.step_time_s {
            Some(t) => writeln!(out, "  step time on the orbit  {t:.4} s")?,
            None => writeln!(out, "  step time on the orbit  — (no periodic orbit)")?,
        }
    }
    Ok(())
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

fn eigen_json(l: &Linearization) -> serde_json::Value {
    json!({
        "eigenvalues": l.eigenvalues.iter().map(|e| [e.re, e.im]).collect::<Vec<_>>(),
        "max_abs_eigenvalue": l.max_abs_eigenvalue(),
        "simulations": l.simulations,
    })
}

/// `walker poincare`.
pub fn poincare(a: &crate::cli::PoincareArgs, out: &mut dyn Write) -> Result<()> {
    if !(a.torso_mass_scale.is_finite() && a.torso_mass_scale > 0.0) {
        bail!(
            "--torso-mass-scale must be a finite number above 0 (got {})",
            a.torso_mass_scale
        );
    }
    let (stencil, variational) = match a.method.as_str() {
        "both" => (true, true),
        "stencil" => (true, false),
        "variational" => (false, true),
        m => bail!("unknown --method `{m}` (available: both, stencil, variational)"),
    };
    let gait = load_gait(&a.gait)?;
    let nominal = load_model(&a.params)?;
    let options = a.mpc.options(&Default::default())?;
    controllers::build_with(&a.controller, &nominal, &gait, &options)?;
    let plant = Model::new(nominal.params.with_torso_mass_scale(a.torso_mass_scale))?;
    let factory = || {
        controllers::build_with(&a.controller, &nominal, &gait, &options).expect("checked above")
    };
    let map = ReturnMap::new(plant, &factory);
    let fp = map.fixed_point(&gait.x_minus.to_vector())?;
    let var = variational
        .then(|| map.jacobian_variational(&fp.x))
        .transpose()?
        .map(|v| v.0);
    let sten = stencil.then(|| map.jacobian_stencil(&fp.x)).transpose()?;
    let main = var.as_ref().or(sten.as_ref()).expect("at least one method");
    let agreement = match (&var, &sten) {
        (Some(v), Some(s)) => Some((v.jacobian - s.jacobian).amax()),
        _ => None,
    };
    if a.json {
        let mut v = json!({
            "controller": a.controller,
            "torso_mass_scale": a.torso_mass_scale,
            "fixed_point": fp.x.iter().copied().collect::<Vec<_>>(),
            "fixed_point_residual": fp.residual,
            "newton_iterations": fp.iterations,
            "step_time_s": fp.step_time_s,
            "method": if variational { "variational" } else { "stencil" },
            "eigenvalues": main.eigenvalues.iter().map(|e| [e.re, e.im]).collect::<Vec<_>>(),
            "max_abs_eigenvalue": main.max_abs_eigenvalue(),
            "jacobian_max_abs_difference": agreement,
        });
        if let Some(l) = &var {
            v["variational"] = eigen_json(l);
        }
        if let Some(l) = &sten {
            v["stencil"] = eigen_json(l);
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "stride-to-stride map of `{}` (torso mass x{}), gait `{}`",
        a.controller, a.torso_mass_scale, gait.name
    )?;
    writeln!(
        out,
        "fixed point x- (Newton, {} iterations, |P(x) - x| = {:.1e}):",
        fp.iterations, fp.residual
    )?;
    let x: Vec<String> = fp.x.iter().map(|v| format!("{v:.4}")).collect();
    writeln!(out, "  q  = [{}]", x[..5].join(", "))?;
    writeln!(out, "  q' = [{}]", x[5..].join(", "))?;
    writeln!(out, "  step time {:.4} s", fp.step_time_s)?;
    for (name, l) in [("variational", &var), ("stencil (6.2)-(6.3)", &sten)] {
        if let Some(l) = l {
            let eig: Vec<String> = l
                .eigenvalues
                .iter()
                .map(|e| {
                    if e.im.abs() < 1e-9 {
                        format!("{:.4}", e.re)
                    } else {
                        format!("{:.4}{:+.4}i", e.re, e.im)
                    }
                })
                .collect();
            writeln!(
                out,
                "{name}: max |lambda| = {:.4} ({} simulations)",
                l.max_abs_eigenvalue(),
                l.simulations
            )?;
            writeln!(out, "  eigenvalues: {}", eig.join(", "))?;
        }
    }
    if let Some(d) = agreement {
        writeln!(out, "max |J_variational - J_stencil| = {d:.2e}")?;
    }
    Ok(())
}

fn zero_dynamics_png(zd: &ZeroDynamics, name: &str, path: &Path) -> Result<()> {
    let v: Vec<(f64, f64)> = zd
        .theta
        .iter()
        .copied()
        .zip(zd.v_zero.iter().copied())
        .collect();
    let blue = (40, 90, 200);
    let red = (200, 60, 50);
    let grey = (120, 120, 120);
    let zmax = if zd.zeta_star.is_finite() && zd.zeta_star > 0.0 {
        2.0 * zd.zeta_star
    } else {
        1000.0
    };
    let zs: Vec<f64> = (0..=100).map(|i| zmax * i as f64 / 100.0).collect();
    let rho: Vec<(f64, f64)> = zs.iter().map(|&z| (z, zd.rho(z))).collect();
    let identity: Vec<(f64, f64)> = zs.iter().map(|&z| (z, z)).collect();
    let mut markers = vec![];
    if zd.zeta_star.is_finite() && zd.zeta_star > 0.0 {
        markers.push(Marker {
            x: zd.zeta_star,
            y: zd.zeta_star,
            label: format!("ζ* = {:.1}", zd.zeta_star),
        });
    }
    let panels = [
        Panel {
            title: format!(
                "V_zero(θ), gait {name}: V(θ-) = {:.1}, V_max = {:.1}",
                zd.v_zero_minus, zd.v_zero_max
            ),
            x_label: "phase θ (rad)".into(),
            y_label: "V_zero".into(),
            series: vec![Series {
                name: "V_zero".into(),
                points: v,
                color: blue,
                markers: false,
            }],
            markers: vec![],
        },
        Panel {
            title: format!(
                "restricted map ρ(ζ) = δ²ζ − V(θ-), δ² = {:.4}",
                zd.delta_zero_sq
            ),
            x_label: "ζ at step k (pre-impact)".into(),
            y_label: "ζ at step k+1".into(),
            series: vec![
                Series {
                    name: "ρ(ζ)".into(),
                    points: rho,
                    color: red,
                    markers: false,
                },
                Series {
                    name: "ζ (identity)".into(),
                    points: identity,
                    color: grey,
                    markers: false,
                },
            ],
            markers,
        },
    ];
    chart::line_charts_png(path, &panels, 1400, 560)
        .with_context(|| format!("--png {}", path.display()))
}

fn parse_pair(s: &str, flag: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b] = parts.as_slice() else {
        bail!("{flag} must be two numbers a,b (got `{s}`)");
    };
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| anyhow::anyhow!("{flag} must be two numbers a,b (got `{s}`)"))
    };
    Ok((num(a)?, num(b)?))
}

fn parse_grid(s: &str) -> Result<(usize, usize)> {
    let err = || anyhow::anyhow!("--grid must look like 41x41 (got `{s}`)");
    let (a, b) = s.split_once(['x', 'X']).ok_or_else(err)?;
    Ok((
        a.trim().parse().map_err(|_| err())?,
        b.trim().parse().map_err(|_| err())?,
    ))
}

/// `walker basin`.
pub fn basin(a: &crate::cli::BasinArgs, out: &mut dyn Write) -> Result<()> {
    let (nx, ny) = parse_grid(&a.grid)?;
    let spec = BasinSpec {
        q5_range: parse_pair(&a.q5_range, "--q5-range")?,
        dq5dot_range: parse_pair(&a.dq5dot_range, "--dq5dot-range")?,
        nx,
        ny,
        steps: a.steps,
    };
    spec.validate().map_err(anyhow::Error::msg)?;
    let scenario = Scenario {
        controller: a.controller.clone(),
        gait: a.gait.clone(),
        params: a.params.clone(),
        torso_mass_scale: a.torso_mass_scale,
        pinned_stance_foot: a.pinned_foot,
        mpc: a.mpc.options(&Default::default())?,
        ..Scenario::default()
    };
    scenario.validate()?;
    let bar = indicatif::ProgressBar::new((nx * ny) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "basin {bar:40} {pos}/{len} cells  {elapsed} (eta {eta})",
        )
        .expect("valid template"),
    );
    let started = std::time::Instant::now();
    let result = Basin::compute(&scenario, &spec, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    if let Some(path) = &a.csv {
        let mut csv = String::from("q5_offset,dq5dot_offset,steps,fall\n");
        for c in result.cells.iter().flatten() {
            let fall = c.fall.map_or("", |r| r.as_str());
            csv.push_str(&format!("{},{},{},{}\n", c.dq5, c.dq5dot, c.steps, fall));
        }
        crate::atomic::write(path, csv.as_bytes())
            .with_context(|| format!("--csv {}", path.display()))?;
    }
    if let Some(path) = &a.png {
        let heat = chart::Heatmap {
            title: format!(
                "Basin of attraction: {}, {} steps ({:.0} % walk)",
                a.controller,
                a.steps,
                100.0 * result.fraction_walked()
            ),
            x_label: "q5 offset (rad)".into(),
            y_label: "q5' offset (rad/s)".into(),
            x_range: spec.q5_range,
            y_range: spec.dq5dot_range,
            cells: result.steps_grid(),
            max_value: a.steps as u32,
            colorbar_label: "steps before fall".into(),
            highlight: Some((0.0, 0.0)),
        };
        chart::heatmap_png(path, &heat, 900, 700)
            .with_context(|| format!("--png {}", path.display()))?;
    }
    if a.json {
        let v = json!({
            "controller": a.controller,
            "grid": [nx, ny],
            "q5_range": [spec.q5_range.0, spec.q5_range.1],
            "dq5dot_range": [spec.dq5dot_range.0, spec.dq5dot_range.1],
            "steps": a.steps,
            "fraction_walked": result.fraction_walked(),
            "seconds": seconds,
            "cells": result.steps_grid(),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        writeln!(
            out,
            "basin of `{}` over q5 in [{}, {}] rad x q5' in [{}, {}] rad/s ({nx}x{ny}, {} steps): {:.1} % walk; {:.1} s",
            a.controller,
            spec.q5_range.0,
            spec.q5_range.1,
            spec.dq5dot_range.0,
            spec.dq5dot_range.1,
            a.steps,
            100.0 * result.fraction_walked(),
            seconds
        )?;
    }
    Ok(())
}

/// `walker tune-pd`.
pub fn tune_pd(a: &crate::cli::TunePdArgs, out: &mut dyn Write) -> Result<()> {
    if !(a.start.is_finite() && a.start > 0.0 && a.delta.is_finite() && a.delta > 0.0) {
        bail!(
            "--start and --delta must be positive numbers (got {} and {})",
            a.start,
            a.delta
        );
    }
    let gait = load_gait(&a.gait)?;
    let model = Model::rabbit();
    let fmt = |g: &walker_control::Gains| {
        format!(
            "Kp = diag({:.0}, {:.0}, {:.0}, {:.0}), Kd = diag({:.0}, {:.0}, {:.0}, {:.0})",
            g.kp[0], g.kp[1], g.kp[2], g.kp[3], g.kd[0], g.kd[1], g.kd[2], g.kd[3]
        )
    };
    let mut lines = Vec::new();
    let path = walker_control::tune::tune_pd(
        &model,
        &model,
        &gait,
        walker_control::Gains::uniform(a.start, a.start),
        a.delta,
        a.max_sweeps,
        &mut |i, s| {
            let line = format!(
                "sweep {i:>2}: {}  cost {:.4}  max |lambda| {:.4}",
                fmt(&s.gains),
                s.cost,
                s.max_abs_eigenvalue
            );
            if !a.json {
                eprintln!("{line}");
            }
            lines.push(line);
        },
    );
    let best = path
        .iter()
        .min_by(|x, y| x.cost.total_cmp(&y.cost))
        .expect("non-empty path");
    if a.json {
        let v = json!({
            "path": path.iter().map(|s| json!({
                "kp": s.gains.kp.iter().copied().collect::<Vec<_>>(),
                "kd": s.gains.kd.iter().copied().collect::<Vec<_>>(),
                "cost": s.cost,
                "max_abs_eigenvalue": s.max_abs_eigenvalue,
            })).collect::<Vec<_>>(),
            "kp": best.gains.kp.iter().copied().collect::<Vec<_>>(),
            "kd": best.gains.kd.iter().copied().collect::<Vec<_>>(),
            "cost": best.cost,
            "max_abs_eigenvalue": best.max_abs_eigenvalue,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        for l in &lines {
            writeln!(out, "{l}")?;
        }
        writeln!(
            out,
            "result: {}  (cost {:.4}, max |lambda| {:.4})",
            fmt(&best.gains),
            best.cost,
            best.max_abs_eigenvalue
        )?;
        let thesis = walker_control::Gains::thesis();
        let (c, m) = walker_control::tune::cost(&model, &model, &gait, &thesis);
        writeln!(
            out,
            "thesis:  {}  (cost {c:.4}, max |lambda| {m:.4})",
            fmt(&thesis)
        )?;
    }
    Ok(())
}
