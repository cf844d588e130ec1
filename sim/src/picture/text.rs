//! Text on a frame: the fonts egui ships (`epaint_default_fonts`, data only, no egui) laid
//! out and rasterised by `ab_glyph`, then blended onto the pixmap. Ubuntu Light is egui's
//! proportional font (the fall banner); Hack is a monospace close to the window's ground
//! labels (Bevy's default Fira Mono).

use super::palette::Rgba;
use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use std::sync::OnceLock;
use tiny_skia::Pixmap;

/// A face of [`epaint_default_fonts`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    /// Ubuntu Light, egui's proportional font.
    Proportional,
    /// Hack, a monospace.
    Mono,
}

fn font(face: Face) -> &'static FontRef<'static> {
    static PROPORTIONAL: OnceLock<FontRef<'static>> = OnceLock::new();
    static MONO: OnceLock<FontRef<'static>> = OnceLock::new();
    let (cell, bytes) = match face {
        Face::Proportional => (&PROPORTIONAL, epaint_default_fonts::UBUNTU_LIGHT),
        Face::Mono => (&MONO, epaint_default_fonts::HACK_REGULAR),
    };
    cell.get_or_init(|| FontRef::try_from_slice(bytes).expect("a font egui ships parses"))
}

/// Text of one size and face.
pub struct Text<'a> {
    pub text: &'a str,
    pub face: Face,
    /// The line's height in pixels (ascent to descent).
    pub px: f32,
    pub color: Rgba,
}

impl Text<'_> {
    /// ab_glyph's scale is the line height, ascent − descent.
    fn scale(&self) -> PxScale {
        PxScale::from(self.px)
    }

    /// Width of the laid-out line (px).
    pub fn width(&self) -> f32 {
        let f = font(self.face).as_scaled(self.scale());
        let mut w = 0.0;
        let mut prev = None;
        for c in self.text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                w += f.kern(p, id);
            }
            w += f.h_advance(id);
            prev = Some(id);
        }
        w
    }

    /// Draws the line centred on `(cx, cy)` (the middle of its ascent-to-descent box).
    pub fn draw_centred(&self, pixmap: &mut Pixmap, cx: f32, cy: f32) {
        let f = font(self.face).as_scaled(self.scale());
        let baseline = cy + 0.5 * (f.ascent() + f.descent());
        let mut x = cx - 0.5 * self.width();
        let mut prev = None;
        let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
        let [r, g, b, _] = self.color.to_u8().map(f32::from);
        let pixels = pixmap.pixels_mut();
        for c in self.text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                x += f.kern(p, id);
            }
            let glyph = id.with_scale_and_position(f.scale(), point(x, baseline));
            x += f.h_advance(id);
            prev = Some(id);
            let Some(outline) = font(self.face).outline_glyph(glyph) else {
                continue; // a space
            };
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                let (px, py) = (
                    bounds.min.x as i32 + gx as i32,
                    bounds.min.y as i32 + gy as i32,
                );
                if px < 0 || py < 0 || px >= w || py >= h {
                    return;
                }
                let a = (coverage * self.color.a).clamp(0.0, 1.0);
                let p = &mut pixels[(py * w + px) as usize];
                let mix = |d: u8, s: f32| (f32::from(d) * (1.0 - a) + s * a + 0.5) as u8;
                // Every pixel under text is opaque (the frame is filled first).
                *p = tiny_skia::PremultipliedColorU8::from_rgba(
                    mix(p.red(), r),
                    mix(p.green(), g),
                    mix(p.blue(), b),
                    255,
                )
                .expect("opaque");
            });
        }
    }
}
