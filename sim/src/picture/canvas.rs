//! A [`Scene`] drawn with tiny-skia (anti-aliased paths on the CPU) in the window's look: the
//! scene of `app/src/viewer/scene.rs` at the window's scale (210 px/m in its 450 px tall scene
//! area at 1280x720, scaled with the frame's height), the hip in the middle, the ground at
//! 88 % of the height, and the end-of-run banner of `app/src/viewer/panel.rs` at the top left.

use super::palette::{self, Rgba};
use super::scene::{Force, Scene};
use super::text::{Face, Text};
use tiny_skia::{
    FillRule, LineCap, LineJoin, Paint, Path, PathBuilder, Pixmap, Rect, Stroke, Transform,
};
use walker_physics::{Leg, Outcome, Vec2};

/// The window's scale (`PX_PER_M` of `app/src/viewer/scene.rs`) in the height of its scene
/// area at 1280x720 (720 px less the 270 px plot panel).
const WINDOW_PX_PER_M: f32 = 210.0;
const WINDOW_SCENE_HEIGHT: f32 = 450.0;

/// Link and joint sizes (m), the window's capsules and circles.
const FEMUR_RADIUS: f32 = 0.038;
const TIBIA_RADIUS: f32 = 0.033;
const TORSO_RADIUS: f32 = 0.05;
const JOINT_RADIUS: f32 = 0.026;
const HEAD_RADIUS: f32 = 0.075;
/// The head's centre beyond the torso's top (m).
const HEAD_OFFSET: f32 = 0.1;
/// Gizmo line widths (window px): thin, and thick (ground, arrows).
const THIN: f32 = 2.0;
const THICK: f32 = 4.0;
/// Metres of arrow per newton, the longest arrow (m) and its tip (m).
const GRF_SCALE: f32 = 0.0012;
const PUSH_SCALE: f32 = 0.004;
const MAX_ARROW: f32 = 1.2;
const TIP: f32 = 0.05;
/// Ground labels every 0.5 m, 13 px tall, 0.1 m under the ground; ticks every 0.1 m.
const LABEL_PX: f32 = 13.0;
/// The banner: 16 px from the corner, 340 px wide inside a 6 px margin, 18 px text.
const BANNER_AT: f32 = 16.0;
const BANNER_WIDTH: f32 = 340.0;
const BANNER_MARGIN: f32 = 6.0;
const BANNER_PX: f32 = 18.0;
const BANNER_RADIUS: f32 = 6.0;

/// World to pixels: the hip centred, the ground at 88 % of the height.
struct View {
    width: f32,
    height: f32,
    /// Pixels per metre.
    ppm: f32,
    /// Window pixels to frame pixels.
    ui: f32,
    centre_x: f32,
}

impl View {
    fn new(width: u32, height: u32, hip_x: f64) -> View {
        let ui = height as f32 / WINDOW_SCENE_HEIGHT;
        View {
            width: width as f32,
            height: height as f32,
            ppm: WINDOW_PX_PER_M * ui,
            ui,
            centre_x: finite(hip_x),
        }
    }

    fn px(&self, p: Vec2) -> (f32, f32) {
        (
            0.5 * self.width + (finite(p.x) - self.centre_x) * self.ppm,
            0.88 * self.height - finite(p.y) * self.ppm,
        )
    }

    /// The visible world x range, with a margin.
    fn visible_x(&self) -> (f32, f32) {
        let half = 0.5 * self.width / self.ppm + 0.2;
        (self.centre_x - half, self.centre_x + half)
    }
}

/// Non-finite coordinates (never expected: the simulator stops first) are drawn at 0.
fn finite(v: f64) -> f32 {
    if v.is_finite() { v as f32 } else { 0.0 }
}

fn paint(c: Rgba) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(color(c));
    p.anti_alias = true;
    p
}

fn stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    }
}

/// Draws into `pixmap`, which must be the frame's size.
pub fn draw(scene: &Scene, pixmap: &mut Pixmap) {
    let v = View::new(pixmap.width(), pixmap.height(), scene.skeleton.hip.x);
    let c = Canvas { v, pixmap };
    c.draw(scene);
}

struct Canvas<'a> {
    v: View,
    pixmap: &'a mut Pixmap,
}

impl Canvas<'_> {
    fn draw(mut self, scene: &Scene) {
        self.pixmap.fill(color(palette::SKY));
        self.ground();
        self.walker(scene);
        self.trail(&scene.trail);
        let foot = scene.skeleton.stance_foot;
        self.stance_marker(foot, leg_color(scene.stance_leg));
        if let Some(grf) = scene.grf {
            self.arrow(
                Force {
                    force: grf,
                    at: foot,
                },
                GRF_SCALE,
                palette::GRF,
            );
        }
        for push in &scene.pushes {
            self.arrow(*push, PUSH_SCALE, palette::PUSH);
        }
        if let Some(outcome) = scene.outcome {
            self.banner(outcome);
        }
    }

    /// A line between world points, `width` window px wide.
    fn line(&mut self, a: Vec2, b: Vec2, width: f32, c: Rgba) {
        let (pa, pb) = (self.v.px(a), self.v.px(b));
        self.polyline(&[pa, pb], width * self.v.ui, c);
    }

    /// A polyline in frame pixels, `width` frame px wide, round caps and joints.
    fn polyline(&mut self, points: &[(f32, f32)], width: f32, c: Rgba) {
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in points.iter().enumerate() {
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        if let Some(path) = pb.finish() {
            self.stroke_path(&path, width, c);
        }
    }

    fn stroke_path(&mut self, path: &Path, width: f32, c: Rgba) {
        self.pixmap
            .stroke_path(path, &paint(c), &stroke(width), Transform::identity(), None);
    }

    fn fill_path(&mut self, path: &Path, c: Rgba) {
        self.pixmap.fill_path(
            path,
            &paint(c),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }

    /// A filled disc of `r` m at world `p`.
    fn disc(&mut self, p: Vec2, r: f32, c: Rgba) {
        let (x, y) = self.v.px(p);
        if let Some(path) = PathBuilder::from_circle(x, y, r * self.v.ppm) {
            self.fill_path(&path, c);
        }
    }

    /// A circle outline of `r` m at world `p`, `width` window px.
    fn ring(&mut self, p: Vec2, r: f32, width: f32, c: Rgba) {
        let (x, y) = self.v.px(p);
        if let Some(path) = PathBuilder::from_circle(x, y, r * self.v.ppm) {
            self.stroke_path(&path, width * self.v.ui, c);
        }
    }

    /// A capsule of radius `r` m around the segment a-b (the window's `Capsule2d`).
    fn capsule(&mut self, a: Vec2, b: Vec2, r: f32, c: Rgba) {
        let (pa, pb) = (self.v.px(a), self.v.px(b));
        self.polyline(&[pa, pb], 2.0 * r * self.v.ppm, c);
    }

    /// The earth, the ground line with its ticks, and the labels every 0.5 m.
    fn ground(&mut self) {
        let v = &self.v;
        let top = v.px(Vec2::zeros()).1;
        if let Some(r) = Rect::from_ltrb(0.0, top, v.width, v.height.max(top + 1.0)) {
            self.pixmap
                .fill_rect(r, &paint(palette::GROUND_FILL), Transform::identity(), None);
        }
        let (x0, x1) = self.v.visible_x();
        let labels_from = (x0 / 0.5).floor() as i64;
        let labels_to = (x1 / 0.5).ceil() as i64;
        for k in labels_from..=labels_to {
            let x = k as f32 * 0.5;
            let (cx, cy) = self.v.px(Vec2::new(f64::from(x), -0.1));
            Text {
                text: &format!("{x:.1} m"),
                face: Face::Mono,
                px: LABEL_PX * self.v.ui,
                color: palette::GROUND,
            }
            .draw_centred(self.pixmap, cx, cy);
        }
        let (a, b) = (Vec2::new(f64::from(x0), 0.0), Vec2::new(f64::from(x1), 0.0));
        self.line(a, b, THICK, palette::GROUND);
        for k in (x0 / 0.1).floor() as i64..=(x1 / 0.1).ceil() as i64 {
            let x = f64::from(k as f32 * 0.1);
            let len = if k.rem_euclid(5) == 0 { 0.06 } else { 0.03 };
            self.line(Vec2::new(x, 0.0), Vec2::new(x, -len), THIN, palette::GROUND);
        }
    }

    /// Leg 2 behind the torso, leg 1 in front, the hip on top (the window's depth order).
    fn walker(&mut self, scene: &Scene) {
        let s = &scene.skeleton;
        let stance = scene.stance_leg;
        let knee = |leg: Leg| {
            if leg == stance {
                s.stance_knee
            } else {
                s.swing_knee
            }
        };
        let foot = |leg: Leg| {
            if leg == stance {
                s.stance_foot
            } else {
                s.swing_foot
            }
        };
        let leg = |c: &mut Self, leg: Leg| {
            let color = leg_color(leg);
            c.capsule(s.hip, knee(leg), FEMUR_RADIUS, color);
            c.capsule(knee(leg), foot(leg), TIBIA_RADIUS, color);
            c.disc(knee(leg), JOINT_RADIUS, palette::JOINT);
            c.disc(foot(leg), JOINT_RADIUS, palette::JOINT);
        };
        leg(self, Leg::Two);
        self.capsule(s.hip, s.torso_top, TORSO_RADIUS, palette::TORSO);
        let up = s.torso_top - s.hip;
        let up = if up.norm() > 0.0 {
            up / up.norm()
        } else {
            Vec2::zeros()
        };
        self.disc(
            s.torso_top + up * f64::from(HEAD_OFFSET),
            HEAD_RADIUS,
            palette::TORSO,
        );
        leg(self, Leg::One);
        self.disc(s.hip, JOINT_RADIUS, palette::JOINT);
    }

    /// The hip's recent path, fading out toward its oldest point.
    fn trail(&mut self, trail: &[Vec2]) {
        let n = trail.len();
        for (i, p) in trail.iter().enumerate() {
            let alpha = 0.8 * (i + 1) as f32 / n as f32;
            self.ring(*p, 0.008, THIN, palette::LEG2.with_alpha(alpha));
        }
    }

    /// A ring around the stance foot and a small pin into the ground.
    fn stance_marker(&mut self, foot: Vec2, c: Rgba) {
        self.ring(foot, 0.045, THIN, c);
        let (l, r) = (
            foot + Vec2::new(-0.04, -0.07),
            foot + Vec2::new(0.04, -0.07),
        );
        self.line(l, r, THIN, c);
        self.line(l, foot, THIN, c);
        self.line(r, foot, THIN, c);
    }

    /// An arrow from the force's point along it at `scale` m/N, capped at [`MAX_ARROW`], with
    /// the window's two-stroke tip.
    fn arrow(&mut self, f: Force, scale: f32, c: Rgba) {
        let mut d = f.force * f64::from(scale);
        if !(d.x.is_finite() && d.y.is_finite()) || d.norm() < 1e-3 {
            return;
        }
        if d.norm() > f64::from(MAX_ARROW) {
            d *= f64::from(MAX_ARROW) / d.norm();
        }
        let end = f.at + d;
        let back = -d / d.norm() * f64::from(TIP);
        let side = Vec2::new(-back.y, back.x);
        let tip = |s: f64| end + (back + side * s) / std::f64::consts::SQRT_2;
        let w = THICK * self.v.ui;
        let (pa, pe) = (self.v.px(f.at), self.v.px(end));
        self.polyline(&[pa, pe], w, c);
        self.polyline(&[self.v.px(tip(1.0)), pe, self.v.px(tip(-1.0))], w, c);
    }

    /// The window's banner over the top left: how the run ended.
    fn banner(&mut self, outcome: Outcome) {
        let (message, color) = match outcome {
            Outcome::Fell { step, time, reason } => (
                format!("Fell: {reason} in step {step} at t = {time:.2} s"),
                palette::BANNER_FELL,
            ),
            Outcome::Walked { steps } => (format!("Walked {steps} steps"), palette::BANNER_WALKED),
        };
        let ui = self.v.ui;
        let (x, y) = (BANNER_AT * ui, BANNER_AT * ui);
        let w = (BANNER_WIDTH + 2.0 * BANNER_MARGIN) * ui;
        let h = (BANNER_PX * 1.3 + 2.0 * BANNER_MARGIN) * ui;
        if let Some(path) = rounded_rect(x, y, w, h, BANNER_RADIUS * ui) {
            self.fill_path(&path, palette::BANNER_FILL);
            self.stroke_path(&path, ui, palette::BANNER_STROKE);
        }
        Text {
            text: &message,
            face: Face::Proportional,
            px: BANNER_PX * ui,
            color,
        }
        .draw_centred(self.pixmap, x + 0.5 * w, y + 0.5 * h);
    }
}

fn color(c: Rgba) -> tiny_skia::Color {
    let [r, g, b, a] = c.to_u8();
    tiny_skia::Color::from_rgba8(r, g, b, a)
}

fn leg_color(leg: Leg) -> Rgba {
    match leg {
        Leg::One => palette::LEG1,
        Leg::Two => palette::LEG2,
    }
}

/// A rectangle with corners rounded to `r` (cubic quarter circles).
fn rounded_rect(x: f32, y: f32, w: f32, h: f32, r: f32) -> Option<Path> {
    let r = r.min(0.5 * w).min(0.5 * h);
    // The cubic that best follows a quarter circle: control points at 0.5523 r.
    let k = 0.552_284_8 * r;
    let (x1, y1) = (x + w, y + h);
    let mut pb = PathBuilder::new();
    pb.move_to(x + r, y);
    pb.line_to(x1 - r, y);
    pb.cubic_to(x1 - r + k, y, x1, y + r - k, x1, y + r);
    pb.line_to(x1, y1 - r);
    pb.cubic_to(x1, y1 - r + k, x1 - r + k, y1, x1 - r, y1);
    pb.line_to(x + r, y1);
    pb.cubic_to(x + r - k, y1, x, y1 - r + k, x, y1 - r);
    pb.line_to(x, y + r);
    pb.cubic_to(x, y + r - k, x + r - k, y, x + r, y);
    pb.close();
    pb.finish()
}
