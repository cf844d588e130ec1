//! Frames of a run drawn on the CPU, in this process: the window's scene (sky, ground with
//! its ticks and labels, the walker, the stance-foot marker, the hip trail, the ground
//! reaction and every push at the point it acts on, the end-of-run banner) in the window's
//! colours ([`palette`], which the window itself imports), rasterised by tiny-skia with the
//! text of `ab_glyph`. No window, no GPU, no child process: the Python package's
//! `walker.render` and its Gymnasium environment draw with it. `walker headless` stays the
//! way to the full window look (panels, plots, teaching views).
//!
//! ```
//! use walker_sim::picture::{self, Scene};
//! use walker_sim::control::scenario::{Session, Timing};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut session = Session::new(&walker_sim::Scenario::default(), Timing::Off)?;
//! for _ in 0..200 {
//!     session.tick();
//! }
//! let frame = picture::draw(&Scene::of_session(&session), 640, 480)?;
//! assert_eq!(frame.rgb.len(), 640 * 480 * 3);
//! # Ok(())
//! # }
//! ```

mod canvas;
pub mod palette;
mod scene;
mod text;

pub use scene::{Force, Scene, TRAIL_EVERY, TRAIL_S};

use crate::error::{Result, input_error};
use walker_control::Scenario;
use walker_control::scenario::{Session, Timing};

/// The largest frame side (px).
pub const MAX_SIDE: u32 = 8192;
/// The smallest frame side (px).
pub const MIN_SIDE: u32 = 16;

/// One frame: `height` rows of `width` RGB pixels, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Frame {
    /// The frame as a PNG file (8-bit RGB).
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut e = png::Encoder::new(&mut out, self.width, self.height);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        let mut w = e.write_header().expect("a PNG header in memory");
        w.write_image_data(&self.rgb).expect("a PNG in memory");
        w.finish().expect("a PNG in memory");
        out
    }
}

/// Checks a frame size: each side in [`MIN_SIDE`, `MAX_SIDE`] pixels.
pub fn check_size(width: u32, height: u32) -> Result<()> {
    for (name, v) in [("width", width), ("height", height)] {
        if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
            input_error!("{name}: must be {MIN_SIDE} to {MAX_SIDE} pixels (got {v})");
        }
    }
    Ok(())
}

/// `scene` drawn at `width` x `height` pixels.
pub fn draw(scene: &Scene, width: u32, height: u32) -> Result<Frame> {
    check_size(width, height)?;
    let mut pixmap = tiny_skia::Pixmap::new(width, height).expect("a checked size");
    canvas::draw(scene, &mut pixmap);
    // Every pixel is opaque (the sky is drawn first), so premultiplied RGBA is RGB.
    let rgb = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok(Frame { width, height, rgb })
}

/// The frames of `scenario` at the simulated times `times` (s, each finite and >= 0, in any
/// order): one run, advanced to each time in turn (a run that has ended shows its end).
pub fn frames(scenario: &Scenario, times: &[f64], width: u32, height: u32) -> Result<Vec<Frame>> {
    check_size(width, height)?;
    if let Some(t) = times.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
        input_error!("t: must be a finite time >= 0 s (got {t})");
    }
    let mut order: Vec<usize> = (0..times.len()).collect();
    order.sort_by(|&a, &b| times[a].total_cmp(&times[b]));
    let mut session = Session::new(scenario, Timing::Off)?;
    let mut out = vec![None; times.len()];
    for i in order {
        advance_to(&mut session, times[i]);
        out[i] = Some(draw(&Scene::of_session(&session), width, height)?);
    }
    Ok(out
        .into_iter()
        .map(|f| f.expect("every time drawn"))
        .collect())
}

/// Ticks `session` until its time reaches `t` (to a nanosecond) or its run ends, as `walker
/// headless --from` does.
pub fn advance_to(session: &mut Session, t: f64) {
    while session.sim.outcome().is_none() && session.sim.time() + 1e-9 < t {
        session.tick();
    }
}

#[cfg(test)]
mod tests {
    use super::palette::{self, Rgba};
    use super::*;
    use walker_control::scenario::spec::PushSpec;
    use walker_physics::{PushPoint, Vec2};

    const W: u32 = 640;
    const H: u32 = 480;

    fn pixel(f: &Frame, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * f.width + x) * 3) as usize;
        [f.rgb[i], f.rgb[i + 1], f.rgb[i + 2]]
    }

    fn rgb(c: Rgba) -> [u8; 3] {
        let [r, g, b, _] = c.to_u8();
        [r, g, b]
    }

    /// The frame pixel of a world point (the frame's own mapping: the hip at the centre, the
    /// ground at 88 % of the height, 210 px/m per 450 px of height).
    fn at(scene: &Scene, p: Vec2) -> (u32, u32) {
        let ppm = 210.0 * H as f64 / 450.0;
        let x = 0.5 * W as f64 + (p.x - scene.skeleton.hip.x) * ppm;
        let y = 0.88 * H as f64 - p.y * ppm;
        (x.round() as u32, y.round() as u32)
    }

    fn session_at(scenario: &Scenario, t: f64) -> Session {
        let mut s = Session::new(scenario, Timing::Off).unwrap();
        advance_to(&mut s, t);
        s
    }

    /// Pixels of exactly `c` within `r` px of `(x, y)`.
    fn count_near(f: &Frame, (x, y): (u32, u32), r: u32, c: Rgba) -> usize {
        let mut n = 0;
        for yy in y.saturating_sub(r)..(y + r).min(f.height) {
            for xx in x.saturating_sub(r)..(x + r).min(f.width) {
                n += usize::from(pixel(f, xx, yy) == rgb(c));
            }
        }
        n
    }

    #[test]
    fn the_walker_and_the_ground_are_in_the_windows_colours_where_they_stand() {
        let session = session_at(&Scenario::default(), 0.3);
        let scene = Scene::of_session(&session);
        let f = draw(&scene, W, H).unwrap();
        assert_eq!(
            (f.width, f.height, f.rgb.len()),
            (W, H, (W * H * 3) as usize)
        );
        let s = &scene.skeleton;
        assert_eq!(pixel(&f, 5, 5), rgb(palette::SKY));
        assert_eq!(pixel(&f, 5, H - 3), rgb(palette::GROUND_FILL));
        // The ground line, 4 px of the window (about 4.3 px here) around y = 0.88 H.
        assert_eq!(
            pixel(&f, 3, (0.88 * H as f64).round() as u32),
            rgb(palette::GROUND)
        );
        let mid = |a: Vec2, b: Vec2| (a + b) * 0.5;
        assert_eq!(
            pixel_at(&f, &scene, mid(s.hip, s.torso_top)),
            rgb(palette::TORSO)
        );
        assert_eq!(pixel_at(&f, &scene, s.hip), rgb(palette::JOINT));
        // Leg 1 in stance at t = 0.3 s (step 0), in front of leg 2.
        assert_eq!(scene.stance_leg, walker_physics::Leg::One);
        assert_eq!(
            pixel_at(&f, &scene, mid(s.stance_knee, s.stance_foot)),
            rgb(palette::LEG1)
        );
        assert_eq!(
            pixel_at(&f, &scene, mid(s.swing_knee, s.swing_foot)),
            rgb(palette::LEG2)
        );
        // The ground reaction's arrow rises from the stance foot, over the leg.
        let grf = scene.grf.unwrap();
        assert!(grf.y > 100.0, "{grf:?}");
        let up = s.stance_foot + Vec2::new(0.0, 0.15);
        assert!(count_near(&f, at(&scene, up), 4, palette::GRF) > 0);
        assert!(scene.pushes.is_empty() && scene.outcome.is_none());
        assert_eq!(
            f,
            draw(&scene, W, H).unwrap(),
            "the same scene, the same pixels"
        );
    }

    fn pixel_at(f: &Frame, scene: &Scene, p: Vec2) -> [u8; 3] {
        let (x, y) = at(scene, p);
        pixel(f, x, y)
    }

    #[test]
    fn each_push_is_drawn_at_the_point_it_acts_on() {
        for (point, drawn_from) in [(PushPoint::Hip, "hip"), (PushPoint::TorsoCom, "torso")] {
            let scenario = Scenario {
                push: vec![PushSpec {
                    force: 0.0,
                    vertical: 60.0, // straight up, so the arrow leaves its point upward
                    step: Some(0),
                    at: point,
                    ..PushSpec::default()
                }],
                ..Scenario::default()
            };
            let session = session_at(&scenario, 0.2);
            let scene = Scene::of_session(&session);
            let s = &scene.skeleton;
            let (hip, com) = (
                s.hip,
                s.com[walker_physics::kinematics::Link::Torso as usize],
            );
            let expected = if point == PushPoint::Hip { hip } else { com };
            assert_eq!(scene.pushes.len(), 1, "{drawn_from}");
            assert_eq!(scene.pushes[0].at, expected, "{drawn_from}");
            assert_eq!(scene.pushes[0].force, Vec2::new(0.0, 60.0));
            let f = draw(&scene, W, H).unwrap();
            // 60 N at 4 mm/N: a 0.24 m arrow up from its point. Just behind the point (the
            // walker leans forward) the arrow's shaft is orange there and nowhere near the
            // other point.
            let shaft = |p: Vec2| at(&scene, p + Vec2::new(0.0, 0.12));
            let other = if point == PushPoint::Hip { com } else { hip };
            assert!(
                count_near(&f, shaft(expected), 3, palette::PUSH) >= 4,
                "{drawn_from}: no arrow at its point"
            );
            assert_eq!(
                count_near(&f, shaft(other), 3, palette::PUSH),
                0,
                "{drawn_from}: an arrow at the other point"
            );
        }
    }

    #[test]
    fn a_fall_shows_the_windows_banner() {
        let fall = Scenario {
            controller: "ctpd-sat".into(),
            dq5dot: -0.4,
            ..Scenario::default()
        };
        let session = session_at(&fall, 5.0);
        let scene = Scene::of_session(&session);
        let Some(walker_physics::Outcome::Fell { time, .. }) = scene.outcome else {
            panic!("assets/scenarios/fall.toml falls: {:?}", scene.outcome);
        };
        assert!(time < 0.5, "{time}");
        assert_eq!(
            scene.grf, None,
            "no ground reaction after the end, as in the window"
        );
        let f = draw(&scene, W, H).unwrap();
        // The box at 16 px of the window from the corner (17 px here), grey 27 inside.
        assert_eq!(pixel(&f, 24, 24), rgb(palette::BANNER_FILL));
        // Its text in the fall's red: at least a few hundred pixels of glyphs.
        let ui = H as f64 / 450.0;
        let (x1, y1) = ((368.0 * ui) as u32, (16.0 + 6.0 + 18.0 * 1.3 + 6.0) as u32);
        let mut red = 0;
        for y in 17..y1 {
            for x in 17..x1 {
                let [r, g, b] = pixel(&f, x, y);
                red += usize::from(r > 150 && g < 110 && b < 110);
            }
        }
        assert!(red > 200, "{red} red pixels in the banner");
        assert_eq!(pixel(&f, (x1 + 10).min(W - 1), 24), rgb(palette::SKY));
    }

    #[test]
    fn frames_come_in_the_order_asked_and_bad_input_is_named() {
        let s = Scenario::default();
        let a = frames(&s, &[0.5, 0.1], 64, 48).unwrap();
        let b = frames(&s, &[0.1, 0.5], 64, 48).unwrap();
        assert_eq!((&a[0], &a[1]), (&b[1], &b[0]));
        assert_ne!(a[0], a[1]);
        let one = draw(&Scene::of_session(&session_at(&s, 0.5)), 64, 48).unwrap();
        assert_eq!(a[0], one);
        let err = |r: Result<Vec<Frame>>| r.unwrap_err().to_string();
        assert_eq!(
            err(frames(&s, &[0.0], 8, 48)),
            "width: must be 16 to 8192 pixels (got 8)"
        );
        assert_eq!(
            err(frames(&s, &[0.0], 64, 10_000)),
            "height: must be 16 to 8192 pixels (got 10000)"
        );
        assert_eq!(
            err(frames(&s, &[f64::NAN], 64, 48)),
            "t: must be a finite time >= 0 s (got NaN)"
        );
    }

    #[test]
    fn a_png_holds_the_frame() {
        let f = frames(&Scenario::default(), &[0.2], 32, 24)
            .unwrap()
            .remove(0);
        let png = f.png();
        let mut reader = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (32, 24));
        assert_eq!(&buf[..32 * 24 * 3], &f.rgb[..]);
    }
}
