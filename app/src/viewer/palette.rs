//! The window's colours come from `walker_sim::picture::palette` (one place for the window,
//! its banner and the in-process frames of the Python package); these convert them to
//! Bevy's and egui's colour types.

use bevy::prelude::Color;
use bevy_egui::egui;
use walker_sim::picture::palette::Rgba;

/// A palette colour as Bevy's (sRGB, straight alpha).
pub const fn color(c: Rgba) -> Color {
    Color::srgba(c.r, c.g, c.b, c.a)
}

/// An opaque palette colour as egui's.
pub const fn color32(c: Rgba) -> egui::Color32 {
    let [r, g, b, _] = c.to_u8();
    egui::Color32::from_rgb(r, g, b)
}
