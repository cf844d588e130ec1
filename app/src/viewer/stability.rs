//! The panel's stability view: the stride map's eigenvalues inside the unit circle and a
//! basin-of-attraction heatmap, each computed on a background thread for the current
//! controller, gait and plant (the window keeps running meanwhile).

use super::live::Live;
use bevy::prelude::Resource;
use bevy_egui::egui;
use egui_plot::{Line, Plot, PlotPoints, Points};
use std::sync::{Arc, Mutex};
use walker_sim::control::Scenario;
use walker_sim::control::stability::basin::BasinSpec;
use walker_sim::poincare::{Method, PoincareRequest};

/// A result that a background thread fills in.
type Slot<T> = Arc<Mutex<Option<Result<T, String>>>>;

/// What the analyses found, for drawing.
#[derive(Debug, Clone)]
pub struct Eigen {
    pub values: Vec<(f64, f64)>,
    pub max_abs: f64,
    pub label: String,
}

#[derive(Debug, Clone)]
pub struct BasinView {
    pub spec: BasinSpec,
    pub steps: Vec<Vec<u32>>,
    pub fraction: f64,
    pub label: String,
}

#[derive(Resource, Default)]
pub struct Stability {
    eigen: Option<Slot<Eigen>>,
    basin: Option<Slot<BasinView>>,
    show_basin: bool,
}

impl Stability {
    /// The stride map's largest eigenvalue modulus, once **eigenvalues** has computed it.
    pub fn max_abs_eigenvalue(&self) -> Option<f64> {
        let slot = self.eigen.as_ref()?;
        let guard = slot.lock().expect("slot lock");
        match guard.as_ref() {
            Some(Ok(e)) => Some(e.max_abs),
            _ => None,
        }
    }
}

fn spawn<T: Send + 'static>(work: impl FnOnce() -> Result<T, String> + Send + 'static) -> Slot<T> {
    let slot: Slot<T> = Arc::new(Mutex::new(None));
    let out = slot.clone();
    std::thread::spawn(move || {
        let r = work();
        *out.lock().expect("slot lock") = Some(r);
    });
    slot
}

fn eigenvalues(s: Scenario) -> Result<Eigen, String> {
    let request = PoincareRequest {
        controller: s.controller.clone(),
        torso_mass_scale: s.torso_mass_scale,
        plant: s.plant,
        gait: s.gait.clone(),
        params: s.params.clone(),
        method: Method::Variational,
        mpc: s.mpc.clone(),
    };
    let report = walker_sim::poincare::poincare(&request).map_err(|e| e.to_string())?;
    Ok(Eigen {
        values: report
            .eigenvalues
            .iter()
            .map(|&[re, im]| (re, im))
            .collect(),
        max_abs: report.max_abs_eigenvalue,
        label: format!("{}, torso ×{:.2}", s.controller, s.torso_mass_scale),
    })
}

fn basin(s: Scenario) -> Result<BasinView, String> {
    let spec = BasinSpec::thesis(25, 25);
    let scenario = Scenario {
        dq5: 0.0,
        dq5dot: 0.0,
        noise_percent: 0.0,
        push: Vec::new(),
        ..s
    };
    let (b, _) = walker_sim::basin::basin(&scenario, &spec, &|| {}).map_err(|e| e.to_string())?;
    Ok(BasinView {
        steps: b.steps_grid(),
        fraction: b.fraction_walked(),
        label: format!(
            "{}, torso ×{:.2}",
            scenario.controller, scenario.torso_mass_scale
        ),
        spec,
    })
}

fn peek<T: Clone>(slot: &Option<Slot<T>>) -> Option<Option<Result<T, String>>> {
    slot.as_ref().map(|s| s.lock().expect("slot lock").clone())
}

/// Steps to the same viridis colours as the basin PNG (`plot::viridis`).
fn colour(v: u32, max: u32) -> egui::Color32 {
    let c = walker_sim::chart::viridis(v as f64 / max.max(1) as f64);
    egui::Color32::from_rgb(c.0, c.1, c.2)
}

/// Shows a background result: a hint before it is asked for, progress while it runs, the
/// error, or the drawing.
fn show_slot<T: Clone>(
    ui: &mut egui::Ui,
    slot: &Option<Slot<T>>,
    idle: &str,
    busy: &str,
    draw: impl FnOnce(&mut egui::Ui, &T),
) {
    match peek(slot) {
        None => {
            ui.small(idle);
        }
        Some(None) => {
            ui.small(busy);
        }
        Some(Some(Err(e))) => {
            ui.colored_label(egui::Color32::from_rgb(220, 70, 70), e);
        }
        Some(Some(Ok(v))) => draw(ui, &v),
    }
}

pub fn panel(ui: &mut egui::Ui, live: &Live, st: &mut Stability) {
    ui.horizontal(|ui| {
        let busy_e = matches!(peek(&st.eigen), Some(None));
        let busy_b = matches!(peek(&st.basin), Some(None));
        if ui
            .add_enabled(!busy_e, egui::Button::new("eigenvalues"))
            .clicked()
        {
            let s = live.current_scenario();
            st.eigen = Some(spawn(move || eigenvalues(s)));
            st.show_basin = false;
        }
        if ui
            .add_enabled(!busy_b, egui::Button::new("basin 25×25"))
            .clicked()
        {
            let s = live.current_scenario();
            st.basin = Some(spawn(move || basin(s)));
            st.show_basin = true;
        }
        ui.selectable_value(&mut st.show_basin, false, "λ");
        ui.selectable_value(&mut st.show_basin, true, "basin");
    });
    let size = egui::vec2(
        ui.available_width(),
        ui.available_height().max(120.0) - 40.0,
    );
    if st.show_basin {
        show_slot(
            ui,
            &st.basin,
            "press “basin” to sweep q5, q5' offsets (6 steps)",
            "computing the basin…",
            |ui, b| draw_basin(ui, b, size),
        );
    } else {
        show_slot(
            ui,
            &st.eigen,
            "press “eigenvalues” for the stride map's spectrum",
            "computing the fixed point and its Jacobian…",
            |ui, e| draw_eigen(ui, e, size),
        );
    }
}

fn draw_eigen(ui: &mut egui::Ui, e: &Eigen, size: egui::Vec2) {
    ui.small(format!("{}: max |λ| = {:.4}", e.label, e.max_abs));
    let circle: PlotPoints = (0..=128)
        .map(|i| {
            let a = i as f64 / 128.0 * std::f64::consts::TAU;
            [a.cos(), a.sin()]
        })
        .collect();
    let points: PlotPoints = e.values.iter().map(|&(re, im)| [re, im]).collect();
    Plot::new("eigen")
        .width(size.x)
        .height(size.y)
        .data_aspect(1.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .include_x(-1.1)
        .include_x(1.1)
        .include_y(-1.1)
        .include_y(1.1)
        .show(ui, |p| {
            p.line(Line::new("unit circle", circle).color(egui::Color32::GRAY));
            p.points(
                Points::new("λ", points)
                    .radius(3.5)
                    .color(egui::Color32::from_rgb(240, 150, 40)),
            );
        });
}

fn draw_basin(ui: &mut egui::Ui, b: &BasinView, size: egui::Vec2) {
    ui.small(format!(
        "{}: {:.0} % walk 6 steps; x: q5 ±0.2 rad, y: q5' ±1.5 rad/s",
        b.label,
        100.0 * b.fraction
    ));
    let side = size.x.min(size.y);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(side, side), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let (nx, ny) = (b.spec.nx as f32, b.spec.ny as f32);
    let (cw, ch) = (rect.width() / nx, rect.height() / ny);
    for (r, row) in b.steps.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            // Row 0 is the lowest q5' offset: draw it at the bottom.
            let min = egui::pos2(
                rect.left() + c as f32 * cw,
                rect.bottom() - (r as f32 + 1.0) * ch,
            );
            painter.rect_filled(
                egui::Rect::from_min_size(min, egui::vec2(cw + 0.5, ch + 0.5)),
                0.0,
                colour(v, b.spec.steps as u32),
            );
        }
    }
    painter.circle_stroke(
        rect.center(),
        4.0,
        egui::Stroke::new(2.0, egui::Color32::WHITE),
    );
}
