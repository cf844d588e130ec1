//! The egui panels: controls and status on the right, plots along the bottom, and the fall
//! banner over the scene.

use super::live::{self, Live};
use super::palette::color32;
use super::plot::{finite, fixed, legend};
use super::resources::{GaitFiles, Headless, Layout, RobotChoice};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use egui_plot::{HLine, Line, LineStyle, Points};
use walker_sim::control::CONTROLLERS;
use walker_sim::control::controllers::ctpd::THESIS_LIMITS;
use walker_sim::control::controllers::schedule::Phase;
use walker_sim::control::scenario::StrideMode;
use walker_sim::physics::{Outcome, Sample};
use walker_sim::picture::palette;

pub const JOINT_COLORS: [egui::Color32; 5] = [
    egui::Color32::from_rgb(215, 60, 50),
    egui::Color32::from_rgb(50, 105, 215),
    egui::Color32::from_rgb(240, 150, 40),
    egui::Color32::from_rgb(60, 170, 200),
    egui::Color32::from_rgb(120, 120, 130),
];
pub const LIMIT_COLOR: egui::Color32 = egui::Color32::from_rgb(220, 70, 70);
const KNEE_LIMIT_COLOR: egui::Color32 = egui::Color32::from_rgb(230, 150, 90);
const JOINT_NAMES: [&str; 5] = ["q1", "q2", "q3", "q4", "q5"];
/// Points per plotted line (the 1 kHz history is thinned to this).
const PLOT_POINTS: usize = 150;

/// The teaching views and the lessons, as the panel sees them.
#[derive(bevy::ecs::system::SystemParam)]
pub struct Teach<'w> {
    overlays: ResMut<'w, super::teach::Overlays>,
    lesson: ResMut<'w, super::lesson::ActiveLesson>,
    lessons: Res<'w, super::lesson::LessonFiles>,
}

/// Where the panels are shown, for either walker: the layout, whether headless, and the
/// window's robot picker (absent headless).
#[derive(bevy::ecs::system::SystemParam)]
pub struct Shell<'w> {
    pub layout: Res<'w, Layout>,
    pub headless: Option<Res<'w, Headless>>,
    pub choice: Option<ResMut<'w, RobotChoice>>,
}

pub fn panels(
    mut contexts: EguiContexts,
    mut live: ResMut<Live>,
    gaits: Res<GaitFiles>,
    mut stability: ResMut<super::stability::Stability>,
    mut teach: Teach,
    shell: Shell,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let live: &mut Live = &mut live;
    let Shell {
        layout,
        headless,
        choice,
    } = shell;
    side_and_bottom(
        ctx,
        &layout,
        live,
        |ui, live| {
            robot_picker(ui, choice);
            controls(ui, live, &gaits, headless.is_some());
            ui.separator();
            super::stability::panel(ui, live, &mut stability);
            teach_section(ui, live, &mut teach);
        },
        plots,
    );
    let scene = egui::vec2(
        layout.width - layout.side_panel,
        layout.height - layout.bottom_panel,
    );
    let views = super::teach::windows(
        ctx,
        live,
        &teach.overlays,
        scene.x,
        stability.max_abs_eigenvalue(),
    );
    if let Some(l) = &teach.lesson.0 {
        super::lesson::caption(ctx, l, live.view_time(), scene, &views);
    }
    if let Some(outcome) = live.outcome().filter(|_| live.viewed().is_none())
        && banner(ctx, outcome)
    {
        live.reset();
    }
    Ok(())
}

/// The control panel on the right (`side`, scrolling when it outgrows the window) and the
/// plot panel along the bottom (`bottom`), both unfilled over the scene camera's clear
/// colour, with the settings every frame needs (the window's and the headless renderer's
/// alike, whichever walker is shown).
pub fn side_and_bottom<S: ?Sized>(
    ctx: &egui::Context,
    layout: &Layout,
    state: &mut S,
    side: impl FnOnce(&mut egui::Ui, &mut S),
    bottom: impl FnOnce(&mut egui::Ui, &mut S),
) {
    // Lavapipe rasterises on the CPU: egui's anti-aliasing fringe doubles the triangles of
    // every plotted line and costs a third of the frame rate; at plot scale it is not missed.
    ctx.tessellation_options_mut(|t| t.feathering = false);
    // One bitmap per glyph: with sub-pixel binning egui rasterises a glyph anew for each of
    // four horizontal offsets, so a digit after a new neighbour (the "3" of "0.300") was a new
    // atlas entry, uploaded a frame late and missing from that headless frame; the warm-up
    // below can only cover every glyph if each has one bitmap.
    if ctx.global_style().visuals.text_options.subpixel_binning {
        ctx.all_styles_mut(|s| s.visuals.text_options.subpixel_binning = false);
    }
    let mut root = egui::Ui::new(
        ctx.clone(),
        "root".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    // The scene camera clears what it leaves free to the panels' colour (scene.rs).
    let frame = egui::Frame::side_top_panel(&ctx.global_style()).fill(egui::Color32::TRANSPARENT);
    egui::Panel::right("controls")
        .frame(frame)
        .exact_size(layout.side_panel)
        .resizable(false)
        .show(&mut root, |ui| {
            // The panel scrolls when it outgrows the window (the twin's readout and the
            // teaching section together do at 720 px), with a bar that shows it does.
            ui.spacing_mut().scroll = egui::style::ScrollStyle::solid();
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show(ui, |ui| side(ui, state));
            // Laid out below the visible panel: invisible, and no cause to scroll.
            warm_glyphs(ui);
        });
    egui::Panel::bottom("plots")
        .frame(frame)
        .exact_size(layout.bottom_panel)
        .resizable(false)
        .show(&mut root, |ui| bottom(ui, state));
}

fn status(ui: &mut egui::Ui, live: &Live, headless: bool) {
    let t = live.view_time();
    let impacts = &live.sim().trajectory.impacts;
    let impacts = &impacts[..impacts.partition_point(|i| i.t <= t)];
    let last_speed = impacts.iter().rev().take(2).collect::<Vec<_>>();
    let speed = match last_speed.as_slice() {
        [b, a] => format!("{:.3} m/s", b.step_vector.x / (b.t - a.t)),
        [b] if b.step == 0 => format!("{:.3} m/s", b.step_vector.x / b.t),
        _ => "—".into(),
    };
    // The window forgets old impacts: the count is the last one's step.
    let steps = impacts.last().map_or(0, |i| i.step + 1);
    let compute = if headless {
        "— (headless)".into()
    } else {
        format!("{:.1} µs", live.compute.as_secs_f64() * 1e6)
    };
    egui::Grid::new("status").num_columns(2).show(ui, |ui| {
        ui.label("time");
        ui.monospace(format!("{t:.3} s"));
        ui.end_row();
        ui.label("steps");
        ui.monospace(format!("{steps}"));
        ui.end_row();
        ui.label("speed (last step)");
        ui.monospace(speed);
        ui.end_row();
        ui.label("controller / tick");
        ui.monospace(compute);
        ui.end_row();
    });
}

fn slider(ui: &mut egui::Ui, value: &mut f64, range: (f64, f64), text: &str) -> bool {
    ui.add(
        egui::Slider::new(value, range.0..=range.1)
            .clamping(egui::SliderClamping::Always)
            .text(text),
    )
    .changed()
}

/// The layers over the controller: a stride-to-stride one (book ch. 7) and the lean, each
/// applied from now on and recorded as an event.
fn layers(ui: &mut egui::Ui, live: &mut Live) {
    let mut mode = live.settings.stride;
    egui::ComboBox::from_label("stride layer")
        .selected_text(mode.name())
        .show_ui(ui, |ui| {
            for m in StrideMode::ALL {
                ui.selectable_value(&mut mode, m, m.name())
                    .on_hover_text(match m {
                        StrideMode::Off => "the gait as designed",
                        StrideMode::Pi => {
                            "event-based PI of the walking rate: the gait updated at each impact (book 7.3)"
                        }
                        StrideMode::Library => {
                            "at each impact, a step toward the library gait nearest the state (book 7.2)"
                        }
                        StrideMode::LibraryPi => "both",
                    });
            }
        });
    if mode != live.settings.stride {
        live.set_stride(mode);
    }
    if let Some(pi) = live.session.controller.inner.stride() {
        ui.label(
            egui::RichText::new(format!(
                "PI toward {:.2} m/s: w = {:+.3} rad, e = {:+.3} m/s",
                pi.target, pi.w, pi.e
            ))
            .small(),
        );
    }
    let mut lean = live.settings.lean;
    if ui
        .checkbox(&mut lean, "lean: turn the torso against a push")
        .on_hover_text("the torque about the stance foot estimated every tick (docs/stride.md)")
        .changed()
    {
        live.set_lean(lean);
    }
    if let Some(l) = live.session.controller.inner.lean() {
        ui.label(
            egui::RichText::new(format!(
                "push torque about the foot {:+.0} N·m; torso turned {:+.2} rad (+ forward)",
                l.torque(),
                l.angle()
            ))
            .small(),
        );
    }
}

/// The library's speeds; a choice switches gait at the next impact through transition steps
/// (book 7.11–7.13), one library speed per step, without a restart.
fn speed_selector(ui: &mut egui::Ui, live: &mut Live, gaits: &GaitFiles) {
    if gaits.speeds.is_empty() {
        return;
    }
    let target = live.settings.gait.clone();
    let label = |v: f64| format!("{v:.1} m/s");
    // By file, not by spelling: a scenario's gait is named from its own folder.
    let current = gaits.position(target.as_deref());
    let selected = current.map_or("—".to_string(), |i| label(gaits.speeds[i].speed));
    let mut pick = None;
    egui::ComboBox::from_label("speed (at next impact)")
        .selected_text(selected)
        .show_ui(ui, |ui| {
            for (i, g) in gaits.speeds.iter().enumerate() {
                if ui
                    .selectable_label(current == Some(i), label(g.speed))
                    .clicked()
                {
                    pick = Some(i);
                }
            }
        });
    if let Some(j) = pick.filter(|j| Some(*j) != current) {
        live.request_speed(gaits.speeds[j].speed);
    }
    let text = match live.gait_phase() {
        Phase::Steady(g) => format!("on {g}"),
        Phase::Pending { from, to } => format!("{from} -> {to} from the next impact"),
        Phase::Transition { from, to, target } if to == target => {
            format!("transition step {from} -> {to}")
        }
        Phase::Transition { from, to, target } => {
            format!("transition step {from} -> {to} (to {target})")
        }
    };
    ui.label(egui::RichText::new(text).small());
    // The gait file's own walk check, for the controller in charge: warn before the fall.
    let check = current
        .and_then(|i| gaits.speeds[i].walk_check.as_ref())
        .zip(walk_check_label(live))
        .and_then(|(c, name)| Some((name, c.get(name)?.as_str()?.to_string())));
    if let Some((name, result)) = check.filter(|(_, r)| !r.starts_with("walked")) {
        ui.colored_label(
            LIMIT_COLOR,
            egui::RichText::new(format!("walk check: {name} {result} on this gait")).small(),
        );
    }
}

/// The walk-check entry of `walker optimize` that describes the window's controller.
fn walk_check_label(live: &Live) -> Option<&'static str> {
    use walker_sim::control::controllers::mpc::InnerInput;
    match (live.settings.controller.as_str(), live.base.mpc.inner) {
        ("ctpd", _) => Some("ctpd"),
        ("mpc", Some(InnerInput::FeedbackLinearising)) => Some("mpc --mpc-inner u-star"),
        ("mpc", _) => Some("mpc"),
        _ => None,
    }
}

/// The teaching views' switches (`--overlay`) and the lessons: picking one opens its
/// scenario with its views and captions.
fn teach_section(ui: &mut egui::Ui, live: &mut Live, teach: &mut Teach) {
    let Teach {
        overlays,
        lesson,
        lessons,
    } = teach;
    ui.separator();
    let mut pick = None;
    ui.horizontal(|ui| {
        ui.label("teach");
        if lessons.0.is_empty() {
            return;
        }
        let current = lesson.0.as_ref().map(|l| l.path.clone());
        let selected = lesson
            .0
            .as_ref()
            .map_or("a lesson…".to_string(), |l| l.title.clone());
        egui::ComboBox::from_id_salt("lesson")
            .selected_text(selected)
            .width(250.0)
            .show_ui(ui, |ui| {
                for (path, title) in &lessons.0 {
                    if ui
                        .selectable_label(current.as_ref() == Some(path), title)
                        .clicked()
                    {
                        pick = Some(path.clone());
                    }
                }
            });
    });
    if let Some(path) = pick {
        match super::lesson::Lesson::load(&path) {
            Ok(l) => {
                live.open(l.scenario.clone());
                **overlays = l.overlays;
                lesson.0 = Some(l);
            }
            Err(e) => live.error = Some(format!("{e:#}")),
        }
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut overlays.constraints, "virtual constraints")
            .on_hover_text("y = h(q) − h_d(θ) against time, the desired pose as an outline");
        ui.checkbox(&mut overlays.energy, "energy")
            .on_hover_text("K, V and K + V; each step's balance of work and losses");
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut overlays.zero_dynamics, "zero dynamics")
            .on_hover_text("the (θ, ζ) plane: the HZD orbit, the impact, the V_max bound");
        ui.checkbox(&mut overlays.stride_map, "stride map")
            .on_hover_text("ζ- step to step, the restricted Poincaré map and its cobweb");
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut overlays.impact, "impact").on_hover_text(
            "at each impact: the landing foot's and the hip's velocities before (grey) and after \
             (black), the impulse F2 (purple, thesis 2.18)",
        );
        ui.add_enabled(
            overlays.impact,
            egui::Checkbox::new(&mut overlays.slow_impacts, "slow motion (0.1x for 0.3 s)"),
        );
    });
    if overlays.impact
        && let Some(iv) = super::teach::recent_impact(live)
    {
        ui.label(
            egui::RichText::new(format!(
                "impact of step {}: kinetic energy lost {:.2} J; impulse F2 ({:+.1}, {:+.1}) N·s",
                iv.step, iv.kinetic_lost, iv.impulse.x, iv.impulse.y
            ))
            .small(),
        );
    }
}

/// While paused: a slider over the recorded ticks of the last 30 s. Running again from an
/// earlier tick branches the run there.
fn timeline(ui: &mut egui::Ui, live: &mut Live) {
    if !live.settings.paused {
        return;
    }
    let (oldest, now) = live.timeline();
    let mut t = live.view_time();
    let response = ui.add(
        egui::Slider::new(&mut t, oldest..=now.max(oldest + 1e-3))
            .clamping(egui::SliderClamping::Always)
            .fixed_decimals(3)
            .suffix(" s")
            .text("timeline"),
    );
    if response.changed() {
        live.seek(t);
    }
    let hint = if live.viewed().is_some() {
        "looking back: ▶ run branches here (later events are discarded)"
    } else {
        "arrow keys: a tick (shift: 10 ms); Home/End; space runs"
    };
    ui.label(egui::RichText::new(hint).small());
}

fn controls(ui: &mut egui::Ui, live: &mut Live, gaits: &GaitFiles, headless: bool) {
    ui.add_space(4.0);
    ui.heading("RABBIT walker");
    status(ui, live, headless);
    if let Some(e) = &live.error {
        ui.colored_label(LIMIT_COLOR, e);
    }
    ui.separator();

    let mut name = live.settings.controller.clone();
    egui::ComboBox::from_label("controller")
        .selected_text(name.clone())
        .show_ui(ui, |ui| {
            for c in CONTROLLERS {
                ui.selectable_value(&mut name, c.name.to_string(), c.name)
                    .on_hover_text(c.summary);
            }
        });
    if name != live.settings.controller {
        live.set_controller(&name);
    }
    layers(ui, live);
    let current = live.settings.gait.clone();
    let label = |p: &Option<std::path::PathBuf>| match p {
        Some(p) => p
            .file_stem()
            .map_or("?".into(), |s| s.to_string_lossy().into_owned()),
        None => "thesis (built in)".to_string(),
    };
    let mut chosen = current.clone();
    egui::ComboBox::from_label("gait")
        .selected_text(label(&current))
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut chosen, None, label(&None));
            for f in &gaits.files {
                ui.selectable_value(&mut chosen, Some(f.clone()), label(&Some(f.clone())));
            }
        });
    if chosen != current {
        live.settings.gait = chosen;
        live.reset();
    }
    speed_selector(ui, live, gaits);

    ui.separator();
    ui.label("plant (live; the controller keeps the nominal model)");
    let s = &mut live.settings;
    let mut plant_changed = slider(
        ui,
        &mut s.torso_mass_scale,
        live::MASS_SCALE_RANGE,
        "torso mass ×",
    );
    plant_changed |= slider(ui, &mut s.noise_percent, live::NOISE_RANGE, "input noise %");
    ui.label("initial offsets (on reset)");
    slider(ui, &mut s.dq5, live::OFFSET_Q5_RANGE, "q5 offset rad");
    slider(
        ui,
        &mut s.dq5dot,
        live::OFFSET_DQ5_RANGE,
        "q5' offset rad/s",
    );
    if plant_changed {
        live.apply_plant_settings();
    }

    ui.separator();
    let s = &mut live.settings;
    ui.add(
        egui::Slider::new(&mut s.speed, live::SPEED_RANGE.0..=live::SPEED_RANGE.1)
            .logarithmic(true)
            .clamping(egui::SliderClamping::Always)
            .text("speed ×"),
    );
    ui.horizontal(|ui| {
        let label = if live.settings.paused {
            "▶ run"
        } else {
            "⏸ pause"
        };
        if ui.button(label).clicked() {
            live.set_paused(!live.settings.paused);
        }
        if ui
            .add_enabled(live.settings.paused, egui::Button::new("step 10 ms"))
            .clicked()
        {
            live.run_for(0.01);
        }
        if ui.button("⟲ reset").clicked() {
            live.reset();
        }
    });
    timeline(ui, live);
    ui.horizontal(|ui| {
        if ui
            .button("💾 save run")
            .on_hover_text("write the run so far as a scenario that replays it bit for bit")
            .clicked()
        {
            let path = live.record_path.clone();
            if let Err(e) = live.save(&path) {
                live.error = Some(format!("{e:#}"));
            }
        }
        if !live.base.events.is_empty()
            && ui
                .button("⏮ restart scenario")
                .on_hover_text("play the opened scenario again, its events included")
                .clicked()
        {
            live.restart();
        }
    });
    ui.horizontal(|ui| {
        let busy = live.clip.is_some();
        let seconds = &mut live.settings.clip_seconds;
        ui.add(
            egui::Slider::new(seconds, live::CLIP_RANGE.0..=live::CLIP_RANGE.1)
                .clamping(egui::SliderClamping::Always)
                .fixed_decimals(0)
                .suffix(" s"),
        );
        if ui
            .add_enabled(!busy, egui::Button::new("🎞 record GIF"))
            .on_hover_text("render the last seconds of the run to walker-clip.gif (25 fps)")
            .clicked()
        {
            let size = (
                ui.ctx().content_rect().width() as u32,
                ui.ctx().content_rect().height() as u32,
            );
            let s = live.settings.clip_seconds;
            if let Err(e) = live.record_gif(s, size) {
                live.error = Some(format!("{e:#}"));
            }
        }
    });
    live.poll_clip();
    if let Some(n) = &live.notice {
        ui.label(egui::RichText::new(n).small());
    }
    ui.checkbox(
        &mut live.settings.auto_reset,
        "reset automatically after a fall",
    );

    let mut twin = live.ghost.is_some();
    if ui
        .checkbox(&mut twin, "rapier twin (ghost, same controller)")
        .changed()
    {
        live.set_twin(twin);
    }
    if let Some(d) = live.divergence() {
        let q = d
            .joint_angles
            .map_or("— (steps differ)".to_string(), |v| format!("{v:.4} rad"));
        egui::Grid::new("twin").num_columns(2).show(ui, |ui| {
            ui.label("max |Δq|");
            ui.monospace(q);
            ui.end_row();
            ui.label("hip x twin − analytic");
            ui.monospace(format!("{:+.4} m", d.hip_x));
            ui.end_row();
            ui.label("steps analytic / twin");
            ui.monospace(format!("{} / {}", d.analytic_steps, d.twin_steps));
            ui.end_row();
        });
        if let Some(why) = &d.twin_fell {
            ui.label(egui::RichText::new(format!("twin fell: {why}")).small());
        }
    }

    ui.separator();
    let s = &mut live.settings;
    if push_controls(
        ui,
        &mut s.push_force,
        &mut s.push_direction_deg,
        &mut s.push_duration,
    ) {
        live.push_now();
    }
}

/// The robot picker (the window's only: a headless render shows one robot): picking one
/// closes the window and opens one on it.
pub fn robot_picker(ui: &mut egui::Ui, choice: Option<ResMut<RobotChoice>>) {
    let Some(mut choice) = choice else {
        return;
    };
    let mut picked = choice.current.clone();
    ui.horizontal(|ui| {
        egui::ComboBox::from_id_salt("robot")
            .selected_text(&picked)
            .show_ui(ui, |ui| {
                for n in &choice.names {
                    ui.selectable_value(&mut picked, n.clone(), n);
                }
            });
        ui.label("robot (opens a new window)");
    });
    if picked != choice.current {
        choice.picked = Some(picked);
    }
}

/// The push button and its force, direction and duration (either walker's panel); whether
/// it was clicked.
pub fn push_controls(
    ui: &mut egui::Ui,
    force: &mut f64,
    direction_deg: &mut f64,
    duration: &mut f64,
) -> bool {
    ui.label("push the torso (or drag it with the mouse)");
    ui.add(
        egui::Slider::new(force, 0.0..=live::DRAG_MAX_N)
            .logarithmic(true)
            .clamping(egui::SliderClamping::Always)
            .text("force N"),
    );
    slider(ui, direction_deg, (-180.0, 180.0), "direction °");
    slider(ui, duration, (0.01, 1.0), "duration s");
    ui.button("push").clicked()
}

/// Lays out every glyph the panels can show, invisibly, from the first frame: egui adds a
/// glyph to its font atlas the first time it is laid out, and the atlas upload lands a frame
/// late, so a digit seen for the first time would be missing from that headless frame.
fn warm_glyphs(ui: &mut egui::Ui) {
    const GLYPHS: &str = "0123456789.,:;-+−×·±°%µ()[]/|' ms Ns kWJ abcdefghijklmnopqrstuvwxyz ABCDEFGHIJKLMNOPQRSTUVWXYZ";
    let clear = egui::Color32::TRANSPARENT;
    ui.label(egui::RichText::new(GLYPHS).monospace().color(clear));
    ui.label(egui::RichText::new(GLYPHS).small().color(clear));
    ui.label(egui::RichText::new(GLYPHS).color(clear));
    ui.label(egui::RichText::new(GLYPHS).size(18.0).strong().color(clear));
}

/// The samples of the history window, thinned to about [`PLOT_POINTS`].
fn recent(live: &Live) -> impl Iterator<Item = &Sample> {
    let samples = live.history_shown();
    let stride = (samples.len() / PLOT_POINTS).max(1);
    samples.iter().step_by(stride)
}

/// A small fixed plot with a title line whose series names are drawn in their colours (a
/// legend would cover the data at this size).
pub fn small_plot(
    ui: &mut egui::Ui,
    id: &str,
    title: &str,
    series: &[(&str, egui::Color32)],
    (w, h): (f32, f32),
    body: impl FnOnce(&mut egui_plot::PlotUi),
) {
    ui.vertical(|ui| {
        ui.set_width(w);
        legend(ui, title, series);
        super::plot::show(ui, fixed(id, (w, h)), body);
    });
}

/// One line per joint over time, in the joint colours.
fn per_joint(
    p: &mut egui_plot::PlotUi,
    samples: &[&Sample],
    names: &[&str],
    value: impl Fn(&Sample, usize) -> f64,
) {
    for (j, (name, color)) in names.iter().zip(JOINT_COLORS).enumerate() {
        let pts = finite(samples.iter().map(|s| [s.t, value(s, j)]));
        p.line(Line::new(*name, pts).color(color));
    }
}

fn plots(ui: &mut egui::Ui, live: &mut Live) {
    let live: &Live = live;
    let size = (
        (ui.available_width() - 16.0) / 3.0,
        (ui.available_height() - 44.0) / 2.0,
    );
    let samples: Vec<&Sample> = recent(live).collect();
    let c = JOINT_COLORS;
    let joints = |names: &'static [&'static str]| -> Vec<(&'static str, egui::Color32)> {
        names.iter().copied().zip(c).collect()
    };
    ui.horizontal(|ui| {
        small_plot(
            ui,
            "angles",
            "angles (rad) vs t (s):",
            &joints(&JOINT_NAMES),
            size,
            |p| per_joint(p, &samples, &JOINT_NAMES, |s, j| s.state.q[j]),
        );
        let limits = [("hip ±75", LIMIT_COLOR), ("knee ±50", KNEE_LIMIT_COLOR)];
        let mut series = joints(&["u1", "u2", "u3", "u4"]);
        series.extend(limits);
        small_plot(ui, "torques", "torques (N·m):", &series, size, |p| {
            per_joint(p, &samples, &["u1", "u2", "u3", "u4"], |s, j| s.u[j]);
            for ((name, color), lim) in limits.into_iter().zip([THESIS_LIMITS[0], THESIS_LIMITS[2]])
            {
                for sign in [1.0, -1.0] {
                    p.hline(
                        HLine::new(name, sign * lim)
                            .color(color)
                            .style(LineStyle::dashed_loose()),
                    );
                }
            }
        });
        let series = [("|F_T/F_N|", c[3]), ("mu", LIMIT_COLOR)];
        small_plot(
            ui,
            "friction",
            "stance friction ratio:",
            &series,
            size,
            |p| {
                let pts = finite(
                    samples
                        .iter()
                        .map(|s| [s.t, s.grf.friction_ratio().min(2.0)]),
                );
                p.line(Line::new("|F_T/F_N|", pts).color(c[3]));
                let mu = live.sim().config.mu;
                p.hline(
                    HLine::new("mu", mu)
                        .color(LIMIT_COLOR)
                        .style(LineStyle::dashed_loose()),
                );
            },
        );
    });
    ui.horizontal(|ui| {
        small_plot(
            ui,
            "power",
            "joint power u·q' (W):",
            &joints(&["P1", "P2", "P3", "P4"]),
            size,
            |p| {
                per_joint(p, &samples, &["P1", "P2", "P3", "P4"], |s, j| {
                    s.u[j] * s.state.dq[j]
                })
            },
        );
        let series = [("orbit", c[4]), ("now", c[0])];
        small_plot(ui, "phase", "torso (q5, q5'):", &series, size, |p| {
            let pts = finite(samples.iter().map(|s| [s.state.q[4], s.state.dq[4]]));
            p.line(Line::new("orbit", pts).color(c[4]));
            let x = live.viewed().map_or(*live.sim().state(), |s| s.state);
            let now = finite(std::iter::once([x.q[4], x.dq[4]]));
            p.points(Points::new("now", now).radius(3.5).color(c[0]));
        });
        let series = [
            ("length m", c[0]),
            ("duration s", c[2]),
            ("speed m/s", c[3]),
        ];
        small_plot(ui, "steps", "per step:", &series, size, |p| {
            // The steps the window keeps (its timeline's), each timed from the impact before
            // (the first step from t = 0).
            let shown = live.view_time();
            let impacts = &live.sim().trajectory.impacts;
            let impacts = &impacts[..impacts.partition_point(|imp| imp.t <= shown)];
            let start = impacts.first().filter(|i| i.step == 0).map(|_| 0.0);
            let starts = start.into_iter().chain(impacts.iter().map(|i| i.t));
            let ends = impacts.iter().skip(usize::from(start.is_none()));
            let rows: Vec<[f64; 4]> = starts
                .zip(ends)
                .map(|(from, imp)| {
                    let d = imp.t - from;
                    [imp.step as f64, imp.step_vector.x, d, imp.step_vector.x / d]
                })
                .collect();
            for (k, (name, color)) in series.into_iter().enumerate() {
                let pts = || finite(rows.iter().map(|r| [r[0], r[k + 1]]));
                p.line(Line::new(name, pts()).color(color));
                p.points(Points::new(name, pts()).radius(2.5).color(color));
            }
        });
    });
}

/// Over the top-left of the scene: the fall's reason (or the steps walked) and a reset
/// button; whether it was pressed.
pub fn banner(ctx: &egui::Context, outcome: Outcome) -> bool {
    let mut reset = false;
    let text = match outcome {
        Outcome::Fell { step, time, reason } => {
            format!("Fell: {reason} in step {step} at t = {time:.2} s")
        }
        Outcome::Walked { steps } => format!("Walked {steps} steps"),
    };
    egui::Area::new("banner".into())
        .fixed_pos(egui::pos2(16.0, 16.0))
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_width(340.0);
                ui.vertical_centered(|ui| {
                    let color = if outcome.walked() {
                        color32(palette::BANNER_WALKED)
                    } else {
                        color32(palette::BANNER_FELL)
                    };
                    ui.label(egui::RichText::new(text).size(18.0).color(color).strong());
                    reset = ui.button("⟲ reset").clicked();
                });
            });
        });
    reset
}
