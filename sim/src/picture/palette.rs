//! The window's colours, in one place: the Bevy scene (`app/src/viewer/scene.rs`), the egui
//! fall banner (`app/src/viewer/panel.rs`) and the in-process frames of
//! [`crate::picture`] all take them from here, so a frame from Python has the window's look.
//! Every colour is sRGB with straight (not premultiplied) alpha.

/// An sRGB colour, each channel in `0..=1`, alpha straight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgba {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: f32, g: f32, b: f32) -> Rgba {
        Rgba { r, g, b, a: 1.0 }
    }

    /// An opaque colour from 8-bit channels.
    pub const fn rgb_u8(r: u8, g: u8, b: u8) -> Rgba {
        Rgba::rgb(r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0)
    }

    /// A grey of 8-bit level `v` (egui's `Color32::from_gray`).
    pub const fn gray_u8(v: u8) -> Rgba {
        Rgba::rgb_u8(v, v, v)
    }

    /// The same colour with alpha `a`.
    pub const fn with_alpha(self, a: f32) -> Rgba {
        Rgba { a, ..self }
    }

    /// The channels as bytes, rounded: `[r, g, b, a]`.
    pub const fn to_u8(self) -> [u8; 4] {
        const fn byte(v: f32) -> u8 {
            (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
        }
        [byte(self.r), byte(self.g), byte(self.b), byte(self.a)]
    }
}

/// Leg 1 (the stance leg of step 0), red as in the thesis figures.
pub const LEG1: Rgba = Rgba::rgb(0.85, 0.22, 0.20);
/// Leg 2, blue; also the hip trail.
pub const LEG2: Rgba = Rgba::rgb(0.20, 0.42, 0.85);
/// The torso and the head.
pub const TORSO: Rgba = Rgba::rgb(0.50, 0.52, 0.57);
/// Knees, feet and the hip.
pub const JOINT: Rgba = Rgba::rgb(0.14, 0.14, 0.17);
/// The ground line, its ticks and labels.
pub const GROUND: Rgba = Rgba::rgb(0.25, 0.25, 0.28);
/// The earth below the ground line.
pub const GROUND_FILL: Rgba = Rgba::rgb(0.86, 0.82, 0.74);
/// The stance foot's ground reaction.
pub const GRF: Rgba = Rgba::rgb(0.10, 0.60, 0.30);
/// A push (scenario, panel button, recorded).
pub const PUSH: Rgba = Rgba::rgb(0.95, 0.55, 0.05);
/// The mouse spring.
pub const DRAG: Rgba = Rgba::rgb(0.60, 0.20, 0.75);
/// The rapier twin's ghost: translucent, so the analytic walker shows through.
pub const TWIN: Rgba = Rgba {
    r: 0.0,
    g: 0.62,
    b: 0.60,
    a: 0.8,
};
/// Behind the walker.
pub const SKY: Rgba = Rgba::rgb(0.93, 0.95, 0.97);
/// egui's dark panel fill (`Visuals::dark().panel_fill`, grey 27): the panels draw none.
pub const PANEL: Rgba = Rgba::gray_u8(27);
/// Walking with feet: the stance foot's support interval (heel to toe) while it is flat,
/// and while it rolls on its toe.
pub const SUPPORT_FLAT: Rgba = Rgba::rgb(0.92, 0.68, 0.08);
pub const SUPPORT_ROLL: Rgba = Rgba::rgb(0.62, 0.22, 0.78);
/// Walking with feet: the centre of pressure's marker on the ground, and the
/// foot-rotation indicator's ring.
pub const COP: Rgba = Rgba::rgb(0.88, 0.10, 0.52);
pub const FRI: Rgba = Rgba::rgb(0.0, 0.55, 0.70);
/// The `impact` view: velocities before and after, the impulse.
pub const IMPACT_PRE: Rgba = Rgba::rgb(0.55, 0.55, 0.6);
pub const IMPACT_POST: Rgba = Rgba::rgb(0.1, 0.1, 0.12);
pub const IMPULSE: Rgba = Rgba::rgb(0.6, 0.2, 0.75);
/// The desired pose's outline (the `constraints` teaching view).
pub const DESIRED: Rgba = Rgba {
    r: 0.1,
    g: 0.1,
    b: 0.12,
    a: 0.85,
};
/// The end-of-run banner's text: a fall, a finished walk.
pub const BANNER_FELL: Rgba = Rgba::rgb_u8(220, 70, 70);
pub const BANNER_WALKED: Rgba = Rgba::rgb_u8(40, 140, 60);
/// The banner's box: egui's dark popup frame (`Visuals::dark()`: window fill grey 27, a
/// 1 px grey-60 stroke).
pub const BANNER_FILL: Rgba = Rgba::gray_u8(27);
pub const BANNER_STROKE: Rgba = Rgba::gray_u8(60);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_to_the_nearest_level() {
        assert_eq!(PANEL.to_u8(), [27, 27, 27, 255]);
        assert_eq!(BANNER_FELL.to_u8(), [220, 70, 70, 255]);
        // 0.85 * 255 = 216.75, 0.22 * 255 = 56.1, 0.20 * 255 = 51.
        assert_eq!(LEG1.to_u8(), [217, 56, 51, 255]);
        assert_eq!(TWIN.to_u8()[3], 204);
    }
}
