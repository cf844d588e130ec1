//! Click and drag on the torso: a spring pulls the torso's centre of mass toward the cursor.

use super::live::Live;
use super::scene::MainCamera;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::EguiContexts;

/// How close to the torso (m) a press must be to grab it.
const GRAB_RADIUS: f64 = 0.15;

pub fn drag_torso(
    mut contexts: EguiContexts,
    buttons: Res<ButtonInput<MouseButton>>,
    window: Single<&Window, With<PrimaryWindow>>,
    camera: Single<(&Camera, &GlobalTransform), With<MainCamera>>,
    mut live: ResMut<Live>,
) {
    let live: &mut Live = &mut live;
    let over_ui = contexts
        .ctx_mut()
        .is_ok_and(|c| c.is_pointer_over_egui() || c.egui_wants_pointer_input());
    if buttons.just_released(MouseButton::Left) {
        live.set_drag(None);
        return;
    }
    let Some(cursor) = window.cursor_position() else {
        return;
    };
    let (cam, cam_tf) = *camera;
    let Ok(world) = cam.viewport_to_world_2d(cam_tf, cursor) else {
        return;
    };
    let world = walker_sim::physics::Vec2::new(world.x as f64, world.y as f64);
    if buttons.just_pressed(MouseButton::Left) && !over_ui && live.outcome().is_none() {
        let s = live.skeleton();
        if distance_to_segment(world, s.hip, s.torso_top) < GRAB_RADIUS {
            live.set_drag(Some(world));
        }
    } else if buttons.pressed(MouseButton::Left) && live.drag_anchor.is_some() {
        live.set_drag(Some(world));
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
