//! The window's inputs: click and drag on the torso (a spring pulls the torso's centre of mass
//! toward the cursor), and the timeline's keys. The display-side system ([`read_pointer`])
//! turns the cursor into a world position; the systems that change the run ([`drag_torso`],
//! [`timeline_keys`]) read only that and the button state, so a script can drive them
//! without a display (tests do).

use super::live::Live;
use super::scene::MainCamera;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::EguiContexts;

/// How close to the torso (m) a press must be to grab it.
const GRAB_RADIUS: f64 = 0.15;

/// The pointer in world coordinates, and whether the panels have the pointer or the keyboard.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct Pointer {
    pub world: Option<walker_sim::physics::Vec2>,
    pub over_ui: bool,
    pub ui_wants_keys: bool,
}

/// The window's systems that change the run, in order (the window registers these; so does
/// a scripted test).
pub fn add_input_systems(app: &mut App) {
    app.init_resource::<Pointer>()
        .add_systems(Update, (drag_torso::<Live>, timeline_keys).chain());
}

/// Reads the cursor through the camera (the window only).
pub fn read_pointer(
    mut contexts: EguiContexts,
    window: Single<&Window, With<PrimaryWindow>>,
    camera: Single<(&Camera, &GlobalTransform), With<MainCamera>>,
    mut pointer: ResMut<Pointer>,
) {
    let ctx = contexts.ctx_mut().ok();
    let (cam, cam_tf) = *camera;
    *pointer = Pointer {
        world: window
            .cursor_position()
            .and_then(|c| cam.viewport_to_world_2d(cam_tf, c).ok())
            .map(|w| walker_sim::physics::Vec2::new(w.x as f64, w.y as f64)),
        over_ui: ctx
            .as_ref()
            .is_some_and(|c| c.is_pointer_over_egui() || c.egui_wants_pointer_input()),
        ui_wants_keys: ctx.as_ref().is_some_and(|c| c.egui_wants_keyboard_input()),
    };
}

/// A walker the mouse spring can pull (RABBIT's run, a walker with feet's).
pub trait Grabbable: Resource + Component<Mutability = bevy::ecs::component::Mutable> {
    /// The torso in the world, hip to top (m), at the tick shown.
    fn torso(&self) -> (walker_sim::physics::Vec2, walker_sim::physics::Vec2);
    /// Whether a press may grab it now.
    fn can_grab(&self) -> bool;
    /// Whether the spring holds it.
    fn dragging(&self) -> bool;
    /// Sets the spring's anchor (world, m), or releases it.
    fn set_drag(&mut self, anchor: Option<walker_sim::physics::Vec2>);
}

impl Grabbable for Live {
    fn torso(&self) -> (walker_sim::physics::Vec2, walker_sim::physics::Vec2) {
        let s = self.skeleton();
        (s.hip, s.torso_top)
    }
    /// A fallen walker can be grabbed at a tick looked back at, before the fall: the press
    /// branches the run there.
    fn can_grab(&self) -> bool {
        self.outcome().is_none() || self.viewed().is_some()
    }
    fn dragging(&self) -> bool {
        self.drag_anchor.is_some()
    }
    fn set_drag(&mut self, anchor: Option<walker_sim::physics::Vec2>) {
        Live::set_drag(self, anchor);
    }
}

/// A press near the torso grabs it with the spring, dragging moves the spring's anchor, the
/// release lets go.
pub fn drag_torso<L: Grabbable>(
    buttons: Res<ButtonInput<MouseButton>>,
    pointer: Res<Pointer>,
    mut live: ResMut<L>,
) {
    if buttons.just_released(MouseButton::Left) {
        live.set_drag(None);
        return;
    }
    let Some(world) = pointer.world else {
        return;
    };
    if buttons.just_pressed(MouseButton::Left) && !pointer.over_ui && live.can_grab() {
        let (hip, top) = live.torso();
        if distance_to_segment(world, hip, top) < GRAB_RADIUS {
            live.set_drag(Some(world));
        }
    } else if buttons.pressed(MouseButton::Left) && live.dragging() {
        live.set_drag(Some(world));
    }
}

/// Space pauses and runs (running from an earlier tick branches there); ←/→ move one tick,
/// with shift 10 ms (forward from the present simulates); Home and End go to the oldest
/// recorded tick and to the present.
pub fn timeline_keys(
    keys: Res<ButtonInput<KeyCode>>,
    pointer: Res<Pointer>,
    mut live: ResMut<Live>,
) {
    if pointer.ui_wants_keys {
        return;
    }
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    if keys.just_pressed(KeyCode::Space) {
        let paused = live.settings.paused;
        live.set_paused(!paused);
    }
    for (key, sign) in [(KeyCode::ArrowLeft, -1), (KeyCode::ArrowRight, 1)] {
        if keys.just_pressed(key) {
            if shift {
                live.step_seconds(0.01 * sign as f64);
            } else {
                live.step_ticks(sign);
            }
        }
    }
    if keys.just_pressed(KeyCode::Home) {
        let oldest = live.timeline().0;
        live.seek(oldest);
    }
    if keys.just_pressed(KeyCode::End) {
        let now = live.timeline().1;
        live.seek(now);
    }
}

fn distance_to_segment(
    p: walker_sim::physics::Vec2,
    a: walker_sim::physics::Vec2,
    b: walker_sim::physics::Vec2,
) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}
