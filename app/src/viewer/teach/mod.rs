//! The teaching views (`--overlay NAME,...` and the panel's *teach* section): quantities of
//! hybrid-zero-dynamics walking that the walker alone does not show, computed from the same
//! model and trajectory as the rest of the window.
//!
//! - `constraints`: the virtual-constraint outputs `y = h(q) − h_d(θ)` (thesis (3.3), book
//!   (5.4)) against time, the phase θ and its normalised `s` (thesis (3.29)) as a progress
//!   bar along the step, and in the scene the desired pose `h_d(θ)` as an outline over the
//!   robot: the configuration on the gait's constraint surface at the robot's own phase.
//! - `energy`: kinetic, potential and total mechanical energy against time, and the account
//!   of the last step ([`walker_sim::physics::energy`]): motor work, friction, pushes, the
//!   impact's loss, and the residual of the balance.

pub mod feet;
pub mod quantities;

pub use quantities::*;

use super::live::Live;
use super::plot::{finite, fixed, legend};
use anyhow::{Result, bail};
use bevy::prelude::Resource;
use bevy_egui::egui;
use egui_plot::Line;
use walker_sim::control::gait::hzd::Outputs;
use walker_sim::control::gait::zero_dynamics::ZeroDynamics;
use walker_sim::physics::Sample;

/// The views built so far, by `--overlay` name.
pub const NAMES: &[&str] = &[
    "constraints",
    "zero-dynamics",
    "stride-map",
    "impact",
    "energy",
];
/// The views the teaching issue (#15) asks for that are not built yet.
pub const PLANNED: &[&str] = &[];
/// The window's speed while an impact is shown, when slow motion is on.
pub const IMPACT_SLOW: f64 = 0.1;

/// Which views are shown.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Overlays {
    pub constraints: bool,
    pub zero_dynamics: bool,
    pub stride_map: bool,
    pub impact: bool,
    pub energy: bool,
    /// The window slows to 0.1x for 0.3 s after each impact (the `impact` view's toggle).
    pub slow_impacts: bool,
}

impl Overlays {
    /// Parses `--overlay`: names separated by commas, or `all`.
    pub fn parse(list: &str) -> Result<Overlays> {
        let mut o = Overlays::default();
        for name in list.split(',').map(str::trim) {
            match name {
                "constraints" => o.constraints = true,
                "zero-dynamics" => o.zero_dynamics = true,
                "stride-map" => o.stride_map = true,
                "impact" => {
                    o.impact = true;
                    o.slow_impacts = true;
                }
                "energy" => o.energy = true,
                "all" => {
                    o = Overlays {
                        constraints: true,
                        zero_dynamics: true,
                        stride_map: true,
                        impact: true,
                        energy: true,
                        slow_impacts: true,
                    }
                }
                n if PLANNED.contains(&n) => bail!(
                    "--overlay {n}: this view is not built yet (built: {}, all)",
                    NAMES.join(", ")
                ),
                n => bail!(
                    "--overlay: unknown view `{n}` (views: {}, all)",
                    NAMES.join(", ")
                ),
            }
        }
        Ok(o)
    }
}

const OUTPUT_COLORS: [egui::Color32; 4] = [
    egui::Color32::from_rgb(215, 60, 50),
    egui::Color32::from_rgb(50, 105, 215),
    egui::Color32::from_rgb(240, 150, 40),
    egui::Color32::from_rgb(60, 170, 200),
];
const WIDTH: f32 = 310.0;
/// Points per plotted line.
const POINTS: usize = 150;

/// The views' windows in the scene's upper corners: the constraints on the left (below the
/// fall banner's place), the energy on the right; the walker stays in the middle. Returns
/// the rectangles they cover (a lesson's caption keeps clear of them).
pub fn windows(
    ctx: &egui::Context,
    live: &Live,
    overlays: &Overlays,
    scene_width: f32,
    eigenvalue: Option<f64>,
) -> Vec<egui::Rect> {
    let samples = live.history_shown();
    let stride = (samples.len() / POINTS).max(1);
    let thinned: Vec<Sample> = samples.iter().step_by(stride).copied().collect();
    let mut shown = Vec::new();
    if overlays.constraints {
        shown.extend(view(
            ctx,
            "virtual constraints",
            egui::pos2(16.0, 84.0),
            |ui| constraints(ui, live, &thinned),
        ));
    }
    let right = scene_width - WIDTH - 32.0;
    if overlays.energy {
        shown.extend(view(ctx, "energy", egui::pos2(right, 16.0), |ui| {
            energy(ui, live, &thinned)
        }));
    }
    if overlays.zero_dynamics || overlays.stride_map {
        let zd = zero_dynamics(live);
        if overlays.zero_dynamics {
            shown.extend(view(ctx, "zero dynamics", egui::pos2(16.0, 272.0), |ui| {
                zero_dynamics_view(ui, live, &zd, &thinned)
            }));
        }
        if overlays.stride_map {
            shown.extend(view(ctx, "stride map", egui::pos2(right, 226.0), |ui| {
                stride_map_view(ui, live, &zd, eigenvalue)
            }));
        }
    }
    shown
}

/// A fixed window at `at`; the rectangle it covers.
fn view(
    ctx: &egui::Context,
    title: &str,
    at: egui::Pos2,
    body: impl FnOnce(&mut egui::Ui),
) -> Option<egui::Rect> {
    // No shadow: a blurred shadow is many translucent pixels for a CPU rasteriser.
    let frame = egui::Frame::window(&ctx.global_style()).shadow(egui::Shadow::NONE);
    egui::Window::new(title)
        .frame(frame)
        .fixed_pos(at)
        .resizable(false)
        .collapsible(false)
        .default_width(WIDTH)
        .show(ctx, |ui| {
            ui.set_width(WIDTH);
            body(ui)
        })
        .map(|r| r.response.rect)
}

fn plot(ui: &mut egui::Ui, id: &str, lines: Vec<(String, egui::Color32, Vec<[f64; 2]>)>) {
    let _ = plot_with(ui, id, lines, |_| {});
}

/// A line plot with more drawn on it by `extra` (points, dashed lines).
fn plot_with(
    ui: &mut egui::Ui,
    id: &str,
    lines: Vec<(String, egui::Color32, Vec<[f64; 2]>)>,
    extra: impl FnOnce(&mut egui_plot::PlotUi),
) -> egui::Response {
    super::plot::show(ui, fixed(id, (WIDTH, 80.0)), |p| {
        for (name, color, points) in lines {
            p.line(Line::new(name, finite(points)).color(color));
        }
        extra(p);
    })
    .response
}

const ORBIT_COLOR: egui::Color32 = egui::Color32::from_rgb(150, 150, 160);
const BOUND_COLOR: egui::Color32 = egui::Color32::from_rgb(220, 70, 70);
const LIVE_COLOR: egui::Color32 = egui::Color32::from_rgb(240, 150, 40);

fn zero_dynamics_view(ui: &mut egui::Ui, live: &Live, zd: &ZeroDynamics, samples: &[Sample]) {
    legend(
        ui,
        "(θ, ζ = σ²/2):",
        &[
            ("HZD orbit", ORBIT_COLOR),
            ("V_max bound", BOUND_COLOR),
            ("robot", LIVE_COLOR),
        ],
    );
    let model = &live.sim().plant;
    // The robot's path this step (earlier steps would cover the orbit).
    let step = live.viewed().map_or(live.sim().step(), |s| s.step);
    let trail: Vec<[f64; 2]> = samples
        .iter()
        .filter(|s| s.step == step)
        .map(|s| phase_point(model, &s.state))
        .collect();
    let x = live.viewed().map_or(*live.sim().state(), |s| s.state);
    let now = phase_point(model, &x);
    let jump = vec![
        [zd.theta_minus, zd.zeta_star],
        [zd.theta_plus, zd.delta_zero_sq * zd.zeta_star],
    ];
    plot_with(
        ui,
        "teach-zd",
        vec![("HZD orbit".into(), ORBIT_COLOR, orbit(zd))],
        |p| {
            p.line(
                Line::new("impact", finite(jump))
                    .color(ORBIT_COLOR)
                    .style(egui_plot::LineStyle::dashed_loose()),
            );
            p.line(
                Line::new("V_max bound", finite(existence_bound(zd)))
                    .color(BOUND_COLOR)
                    .style(egui_plot::LineStyle::dashed_dense()),
            );
            p.line(Line::new("robot", finite(trail)).color(LIVE_COLOR.gamma_multiply(0.6)));
            p.points(
                egui_plot::Points::new("now", finite(vec![now]))
                    .radius(3.5)
                    .color(LIVE_COLOR),
            );
        },
    )
    .on_hover_text(
        "θ' = κ1(θ) σ, σ' = κ2(θ) (thesis 3.24); along a step ζ = ζ+ − V_zero(θ); \
         the impact scales ζ by δ²; ζ+ must exceed V_max to finish a step (3.52)",
    );
    ui.label(
        egui::RichText::new(format!(
            "δ² = {:.3}   ζ* = {:.1}   V_max = {:.1}   (ζ in (kg m²)²/s²)",
            zd.delta_zero_sq, zd.zeta_star, zd.v_zero_max
        ))
        .small(),
    );
}

fn stride_map_view(ui: &mut egui::Ui, live: &Live, zd: &ZeroDynamics, eigenvalue: Option<f64>) {
    legend(
        ui,
        "ζ- of a step against the one before:",
        &[
            ("ρ", ORBIT_COLOR),
            ("identity", BOUND_COLOR),
            ("steps", LIVE_COLOR),
        ],
    );
    let measured = zeta_minus_shown(live);
    let measured = measured.as_slice();
    let (lo, hi) = measured
        .iter()
        .chain([zd.zeta_star].iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let pad = 0.15 * (hi - lo).max(0.05 * zd.zeta_star.abs());
    let (lo, hi) = (lo - pad, hi + pad);
    let web = measured
        .first()
        .map_or(Vec::new(), |z| cobweb(|z| zd.rho(z), *z, 8));
    let pairs: Vec<[f64; 2]> = measured.windows(2).map(|w| [w[0], w[1]]).collect();
    plot_with(
        ui,
        "teach-stride",
        vec![
            (
                "ρ".into(),
                ORBIT_COLOR,
                vec![[lo, zd.rho(lo)], [hi, zd.rho(hi)]],
            ),
            ("identity".into(), BOUND_COLOR, vec![[lo, lo], [hi, hi]]),
        ],
        |p| {
            p.line(Line::new("cobweb", finite(web)).color(LIVE_COLOR.gamma_multiply(0.5)));
            p.points(
                egui_plot::Points::new("steps", finite(pairs))
                    .radius(2.5)
                    .color(LIVE_COLOR),
            );
            p.points(
                egui_plot::Points::new("ζ*", finite(vec![[zd.zeta_star, zd.zeta_star]]))
                    .radius(3.5)
                    .color(ORBIT_COLOR),
            );
        },
    )
    .on_hover_text(
        "the restricted Poincaré map ρ(ζ) = δ² ζ − V_zero(θ-) (thesis 3.49, book Theorem 5.5); \
         dots: the robot's (ζ-_k, ζ-_k+1); the cobweb iterates ρ from the first",
    );
    let lambda = eigenvalue.map_or("press “eigenvalues”".into(), |l| format!("{l:.4}"));
    ui.label(
        egui::RichText::new(format!(
            "fixed point ζ* = {:.1}, slope δ² = {:.3}; full map's max |λ| = {lambda}",
            zd.zeta_star, zd.delta_zero_sq
        ))
        .small(),
    );
}

fn constraints(ui: &mut egui::Ui, live: &Live, samples: &[Sample]) {
    let gait = live.session.controller.inner.following();
    let outputs = constraint_outputs(gait, samples);
    let names = ["y1", "y2", "y3", "y4"];
    legend(
        ui,
        "y = h(q) − h_d(θ) (rad):",
        &std::array::from_fn::<_, 4, _>(|i| (names[i], OUTPUT_COLORS[i])),
    );
    plot(
        ui,
        "teach-outputs",
        (0..4)
            .map(|j| {
                (
                    names[j].to_string(),
                    OUTPUT_COLORS[j],
                    outputs.iter().map(|(t, y)| [*t, y[j]]).collect(),
                )
            })
            .collect(),
    );
    let x = live.viewed().map_or(*live.sim().state(), |s| s.state);
    let o = Outputs::new(gait, &x);
    ui.add(
        egui::ProgressBar::new(o.s.clamp(0.0, 1.0) as f32)
            .desired_width(WIDTH)
            .text(format!(
                "step phase s = {:.2}   θ = {:.3} rad",
                o.s, o.theta
            )),
    );
    ui.label(
        egui::RichText::new(format!(
            "outline: the pose h_d(θ) the controller drives to ({}); |y| max {:.4} rad",
            gait.name,
            o.y.amax()
        ))
        .small(),
    );
}

fn energy(ui: &mut egui::Ui, live: &Live, samples: &[Sample]) {
    let model = &live.sim().plant;
    let colors = [
        egui::Color32::from_rgb(215, 60, 50),
        egui::Color32::from_rgb(50, 105, 215),
        egui::Color32::from_rgb(230, 230, 230),
    ];
    legend(
        ui,
        "energy (J):",
        &[
            ("kinetic", colors[0]),
            ("potential", colors[1]),
            ("total", colors[2]),
        ],
    );
    let series = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(|s| [s.t, f(s)]).collect();
    plot(
        ui,
        "teach-energy",
        vec![
            (
                "kinetic".into(),
                colors[0],
                series(&|s| model.kinetic_energy(&s.state)),
            ),
            (
                "potential".into(),
                colors[1],
                series(&|s| model.potential_energy(&s.state.q)),
            ),
            (
                "total".into(),
                colors[2],
                series(&|s| model.energy(&s.state)),
            ),
        ],
    );
    let text = match last_step_energy(live) {
        Some(e) => format!(
            "step {}: ΔE {:+.2} J = motors {:+.2} − friction {:.2} + pushes {:+.2} \
             (residual {:.1e} J); the impact then lost {:.2} J",
            e.step,
            e.end - e.start,
            e.motor_work,
            e.friction_loss,
            e.push_work,
            e.residual(),
            e.impact_loss
        ),
        None => "the balance of a step appears at its impact".into(),
    };
    ui.label(egui::RichText::new(text).small());
}
