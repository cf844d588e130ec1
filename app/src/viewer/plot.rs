//! The pieces every small plot of the window shares (the bottom panel's and the teaching
//! views'): a fixed, non-interactive plot, a title line with the series named in their
//! colours (a legend would cover the data at this size), and points with NaN dropped.

use bevy_egui::egui;
use egui_plot::{Plot, PlotPoints, PlotResponse, PlotUi};

/// A plot of `w` x `h` that cannot be dragged, zoomed or scrolled, without hover readouts.
pub fn fixed(id: &str, (w, h): (f32, f32)) -> Plot<'_> {
    Plot::new(id)
        .width(w)
        .height(h)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .show_x(false)
        .show_y(false)
}

/// Shows `plot` over the panel's or window's own fill, with its frame but without the darker
/// fill egui_plot draws first. Why: with no GPU (lavapipe, as in CI) every pixel egui fills is
/// blended, and the window's ten plots' fills cost about a tenth of a frame; the panels'
/// grey 27 and the plots' grey 10 were hard to tell apart anyway.
pub fn show<R>(
    ui: &mut egui::Ui,
    plot: Plot<'_>,
    body: impl FnOnce(&mut PlotUi<'_>) -> R,
) -> PlotResponse<R> {
    ui.scope(|ui| {
        ui.visuals_mut().extreme_bg_color = egui::Color32::TRANSPARENT;
        plot.show(ui, body)
    })
    .inner
}

/// `title` followed by each series' name in its colour.
pub fn legend(ui: &mut egui::Ui, title: &str, series: &[(&str, egui::Color32)]) {
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 6.0;
        ui.small(title);
        for (name, color) in series {
            ui.label(egui::RichText::new(*name).small().color(*color));
        }
    });
}

/// The points whose coordinates are both finite.
pub fn finite(points: impl IntoIterator<Item = [f64; 2]>) -> PlotPoints<'static> {
    points
        .into_iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect::<Vec<_>>()
        .into()
}
