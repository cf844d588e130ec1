//! The teaching views of a walker with feet (book ch. 10): its zero dynamics in both phases
//! and its stride map, drawn as RABBIT's are (the windows, colours and places of
//! [`super::windows`]), from the gait's orbit ([`walker_sim::control::feet::orbit`]) and the
//! robot's own samples.
//!
//! - `zero-dynamics`: `(θ, ζ = σ²/2)` of the orbit, the flat phase's part (`σ_a` the stance
//!   ankle's momentum, (10.48)) and the roll's (`σ_u`, about the toe, (10.43)) each in its
//!   phase's colour; the switch `ζ_u+ = (δ_a^u)² ζ_a-` (10.49) and the impact
//!   `ζ_a+ = (δ_u^a)² ζ_u-` (10.53) as dashed jumps; the robot's path this step and its point
//!   now.
//! - `stride-map`: `ζ_a-` of each step against the step before's, on the restricted Poincaré
//!   map, affine in `ζ_a-` with the orbit's slope (10.85), (10.89) and its fixed point.

use super::{BOUND_COLOR, LIVE_COLOR, ORBIT_COLOR, Overlays, cobweb, plot_with, view};
use crate::viewer::palette::color32;
use crate::viewer::plot::{finite, legend};
use bevy_egui::egui;
use egui_plot::{Line, LineStyle, Points};
use walker_sim::control::feet::orbit::{Orbit, OrbitSample, zero_dynamics_point};
use walker_sim::physics::feet::hybrid::{FootSample, Landing, split};
use walker_sim::physics::feet::{Feet, Phase};
use walker_sim::picture::palette;

/// What the views read of a run of a walker with feet (the window's `FeetLive` gives it).
pub struct FeetView<'a> {
    pub model: &'a Feet,
    pub orbit: &'a Orbit,
    /// The samples kept, oldest first.
    pub samples: &'a [FootSample],
    /// The landings kept, oldest first.
    pub impacts: &'a [Landing],
    /// The step now.
    pub step: usize,
}

/// The views' windows in the scene (RABBIT's places); the rectangles they cover.
pub fn windows(
    ctx: &egui::Context,
    run: &FeetView,
    overlays: &Overlays,
    scene_width: f32,
) -> Vec<egui::Rect> {
    let mut shown = Vec::new();
    if overlays.zero_dynamics {
        shown.extend(view(ctx, "zero dynamics", egui::pos2(16.0, 272.0), |ui| {
            zero_dynamics_view(ui, run)
        }));
    }
    if overlays.stride_map {
        let right = scene_width - super::WIDTH - 32.0;
        shown.extend(view(ctx, "stride map", egui::pos2(right, 226.0), |ui| {
            stride_map_view(ui, run)
        }));
    }
    shown
}

/// The views a walker with feet has, of `--overlay`'s: the others are refused by name.
pub fn check(overlays: &Overlays) -> anyhow::Result<()> {
    let rabbit_only = [
        ("constraints", overlays.constraints),
        ("impact", overlays.impact),
        ("energy", overlays.energy),
    ];
    let refused: Vec<&str> = rabbit_only
        .iter()
        .filter(|(_, on)| *on)
        .map(|(n, _)| *n)
        .collect();
    if !refused.is_empty() {
        anyhow::bail!(
            "--overlay {}: not yet for a robot with feet (it has zero-dynamics, stride-map)",
            refused.join(",")
        );
    }
    Ok(())
}

/// The orbit's `(θ, ζ)` in one phase.
fn orbit_part(orbit: &Orbit, phase: Phase) -> Vec<[f64; 2]> {
    orbit
        .samples
        .iter()
        .filter(|s| s.phase == phase)
        .map(|s| [s.theta, s.zeta])
        .collect()
}

/// A sample's point `(θ, ζ)` on its phase's zero dynamics ((10.43), (10.48)).
pub fn point(model: &Feet, s: &FootSample) -> [f64; 2] {
    let (q, dq) = split(&s.x);
    let (theta, zeta) = zero_dynamics_point(model, s.phase, &q, &dq);
    [theta, zeta]
}

/// What the zero-dynamics view draws of a gait's orbit, for both front ends (the window's
/// egui view, the page's `views` message): `(θ, ζ)` of each phase, the switch
/// `ζ_u+ = (δ_a^u)² ζ_a-` (10.49) and the impact `ζ_a+ = (δ_u^a)² ζ_u-` (10.53) as jumps
/// (two points each; none for a switch a flat-footed gait does not make).
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitCurves {
    pub flat: Vec<[f64; 2]>,
    pub roll: Vec<[f64; 2]>,
    pub switch: Vec<[f64; 2]>,
    pub impact: Vec<[f64; 2]>,
    /// The gait rolls on its toe (else it is flat-footed, (10.116)).
    pub rolls: bool,
}

impl OrbitCurves {
    pub fn of(o: &Orbit) -> OrbitCurves {
        let first = |p: Phase| o.samples.iter().find(|s| s.phase == p);
        let last = |p: Phase| o.samples.iter().rfind(|s| s.phase == p);
        OrbitCurves {
            flat: orbit_part(o, Phase::Flat),
            roll: orbit_part(o, Phase::Roll),
            // From the flat phase's end to the roll's start, and from the step's last sample
            // to the next step's first.
            switch: jump(last(Phase::Flat), first(Phase::Roll)),
            impact: jump(o.samples.last(), first(Phase::Flat)),
            rolls: o.samples.iter().any(|s| s.phase == Phase::Roll),
        }
    }

    /// The jumps' factors: the switch's and the impact's `δ²`, or the flat-footed impact's.
    pub fn deltas(&self, o: &Orbit) -> String {
        if self.rolls {
            format!(
                "(δ_a^u)² = {:.3}  (δ_u^a)² = {:.3}",
                o.delta_au.powi(2),
                o.delta_ua.powi(2)
            )
        } else {
            format!("(δ_a^a)² = {:.3} (flat-footed)", o.delta_ua.powi(2))
        }
    }
}

/// The robot's path this step on the zero dynamics, oldest first (its last point is now).
pub fn this_step(run: &FeetView) -> Vec<[f64; 2]> {
    run.samples
        .iter()
        .filter(|s| s.step == run.step)
        .map(|s| point(run.model, s))
        .collect()
}

fn zero_dynamics_view(ui: &mut egui::Ui, run: &FeetView) {
    let (flat, roll) = (
        color32(palette::SUPPORT_FLAT),
        color32(palette::SUPPORT_ROLL),
    );
    legend(
        ui,
        "(θ, ζ = σ²/2):",
        &[("flat", flat), ("roll", roll), ("robot", LIVE_COLOR)],
    );
    let c = OrbitCurves::of(run.orbit);
    let trail = this_step(run);
    let now = trail.last().copied();
    plot_with(
        ui,
        "teach-feet-zd",
        vec![
            ("flat".into(), flat, c.flat.clone()),
            ("roll".into(), roll, c.roll.clone()),
        ],
        |p| {
            for (name, pts) in [("switch", c.switch.clone()), ("impact", c.impact.clone())] {
                p.line(
                    Line::new(name, finite(pts))
                        .color(ORBIT_COLOR)
                        .style(LineStyle::dashed_loose()),
                );
            }
            p.line(Line::new("robot", finite(trail)).color(LIVE_COLOR.gamma_multiply(0.6)));
            p.points(
                Points::new("now", finite(now))
                    .radius(3.5)
                    .color(LIVE_COLOR),
            );
        },
    )
    .on_hover_text(
        "flat: dζ_a/dθ_a = I_a (u_A − G) by the ankle's law (10.48); roll: ζ_u = ζ_u+ − V_u(θ) \
         (10.43); the switch scales ζ by (δ_a^u)² (10.49), the impact by (δ_u^a)² (10.53)",
    );
    ui.label(
        egui::RichText::new(format!(
            "{}   ζ_a- = {:.1}   (ζ in (kg m²)²/s²)",
            c.deltas(run.orbit),
            run.orbit.zeta_a_minus
        ))
        .small(),
    );
}

/// The dashed jump from `a` to `b`.
fn jump(a: Option<&OrbitSample>, b: Option<&OrbitSample>) -> Vec<[f64; 2]> {
    a.zip(b).map_or(Vec::new(), |(a, b)| {
        vec![[a.theta, a.zeta], [b.theta, b.zeta]]
    })
}

/// `ζ_a-` of each step the run has kept, in order: the flat phase's momentum where it ends
/// (the Poincaré section of (10.85)), exactly: at the switch, which starts a control period
/// (the first sample of the roll; the state is continuous there, (10.8)), or, for a
/// flat-footed gait, just before the impact.
pub fn zeta_a_minus(model: &Feet, samples: &[FootSample], impacts: &[Landing]) -> Vec<f64> {
    let flat = |x: &walker_sim::physics::feet::hybrid::FootState| {
        let (q, dq) = split(x);
        zero_dynamics_point(model, Phase::Flat, &q, &dq).1
    };
    let switches = samples
        .windows(2)
        .filter(|w| {
            w[0].phase == Phase::Flat && w[1].phase == Phase::Roll && w[0].step == w[1].step
        })
        .map(|w| flat(&w[1].x));
    let rolls = samples.iter().any(|s| s.phase == Phase::Roll);
    if rolls {
        switches.collect()
    } else {
        impacts.iter().map(|l| flat(&l.pre)).collect()
    }
}

/// What the stride map draws, for both front ends: the run's `ζ_a-` of each step kept
/// ([`zeta_a_minus`]), the restricted Poincaré map's fixed point and slope ((10.85),
/// (10.89)), the cobweb of the map from the first step kept, and the plot's range.
#[derive(Debug, Clone, PartialEq)]
pub struct StrideMap {
    pub measured: Vec<f64>,
    pub star: f64,
    pub slope: f64,
    pub web: Vec<[f64; 2]>,
    pub range: (f64, f64),
}

/// The cobweb's iterations of the map.
const WEB_STEPS: usize = 8;

impl StrideMap {
    pub fn of(run: &FeetView) -> StrideMap {
        let o = run.orbit;
        let (slope, star) = (o.slope, o.zeta_a_minus);
        let measured = zeta_a_minus(run.model, run.samples, run.impacts);
        let (lo, hi) = measured
            .iter()
            .chain([star].iter())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let pad = 0.15 * (hi - lo).max(0.05 * star.abs());
        let m = StrideMap {
            web: Vec::new(),
            measured,
            star,
            slope,
            range: (lo - pad, hi + pad),
        };
        let web = m
            .measured
            .first()
            .map_or(Vec::new(), |z| cobweb(|z| m.rho(z), *z, WEB_STEPS));
        StrideMap { web, ..m }
    }

    /// The restricted Poincaré map, affine in `ζ_a-` about its fixed point ((10.85), (10.89)).
    pub fn rho(&self, z: f64) -> f64 {
        self.star + self.slope * (z - self.star)
    }

    /// The robot's `(ζ-_k, ζ-_k+1)`.
    pub fn pairs(&self) -> Vec<[f64; 2]> {
        self.measured.windows(2).map(|w| [w[0], w[1]]).collect()
    }
}

fn stride_map_view(ui: &mut egui::Ui, run: &FeetView) {
    legend(
        ui,
        "ζ_a- of a step against the one before:",
        &[
            ("ρ", ORBIT_COLOR),
            ("identity", BOUND_COLOR),
            ("steps", LIVE_COLOR),
        ],
    );
    let m = StrideMap::of(run);
    let (star, slope, (lo, hi)) = (m.star, m.slope, m.range);
    plot_with(
        ui,
        "teach-feet-stride",
        vec![
            (
                "ρ".into(),
                ORBIT_COLOR,
                vec![[lo, m.rho(lo)], [hi, m.rho(hi)]],
            ),
            ("identity".into(), BOUND_COLOR, vec![[lo, lo], [hi, hi]]),
        ],
        |p| {
            p.line(
                Line::new("cobweb", finite(m.web.clone())).color(LIVE_COLOR.gamma_multiply(0.5)),
            );
            p.points(
                Points::new("steps", finite(m.pairs()))
                    .radius(2.5)
                    .color(LIVE_COLOR),
            );
            p.points(
                Points::new("ζ*", finite(vec![[star, star]]))
                    .radius(3.5)
                    .color(ORBIT_COLOR),
            );
        },
    )
    .on_hover_text(
        "the restricted Poincaré map in ζ_a-, affine: the flat phase's gain times the switch's \
         and the impact's (δ)² ((10.85), (10.89)); dots: the robot's (ζ-_k, ζ-_k+1)",
    );
    ui.label(
        egui::RichText::new(format!(
            "fixed point ζ_a- = {star:.1}, slope {slope:.3} (|slope| < 1: the walk returns to \
             its orbit)"
        ))
        .small(),
    );
}
