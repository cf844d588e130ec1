//! The world drawn in metres: ground with 0.1 m ticks and labels, the walker as capsules
//! (leg 1 red, leg 2 blue, as in the thesis figures), the stance-foot marker, the fading hip
//! trail, the stance ground-reaction arrow, push and drag arrows. The camera follows the hip.

use super::live::Live;
use super::palette::color;
use super::resources::{Layout, OffscreenTarget};
use bevy::camera::visibility::RenderLayers;
use bevy::camera::{CameraOutputMode, RenderTarget, Viewport};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::prelude::*;
use bevy_egui::PrimaryEguiContext;
use walker_sim::physics::Leg;
use walker_sim::picture::palette;

/// Pixels per metre.
pub const PX_PER_M: f32 = 210.0;

pub const LEG1_COLOR: Color = color(palette::LEG1);
pub const LEG2_COLOR: Color = color(palette::LEG2);
const TORSO_COLOR: Color = color(palette::TORSO);
const JOINT_COLOR: Color = color(palette::JOINT);
const GROUND_COLOR: Color = color(palette::GROUND);
const GROUND_FILL: Color = color(palette::GROUND_FILL);
const GRF_COLOR: Color = color(palette::GRF);
const PUSH_COLOR: Color = color(palette::PUSH);
const DRAG_COLOR: Color = color(palette::DRAG);
/// The rapier twin's ghost: translucent, so the analytic walker shows through.
const TWIN_COLOR: Color = color(palette::TWIN);
const SKY_COLOR: Color = color(palette::SKY);
/// egui's dark panel fill (`Visuals::dark().panel_fill`, grey 27): the panels draw none.
const PANEL_COLOR: Color = color(palette::PANEL);

/// Metres of arrow per newton.
const GRF_SCALE: f32 = 0.0012;
const PUSH_SCALE: f32 = 0.004;
/// Longest arrow drawn (m); longer forces are drawn at this length.
const MAX_ARROW: f32 = 1.2;
const LABEL_POOL: usize = 24;

#[derive(Component)]
pub struct MainCamera;

/// One drawn link: a leg segment of a physical leg, or the torso.
#[derive(Component, Clone, Copy, PartialEq)]
enum Segment {
    Femur(Leg),
    Tibia(Leg),
    Torso,
}

#[derive(Component, Clone, Copy)]
enum Joint {
    Knee(Leg),
    Foot(Leg),
    Hip,
    Head,
}

#[derive(Component)]
struct GroundFill;

#[derive(Component)]
struct GroundLabel(usize);

/// Thick lines (ground, arrows).
#[derive(Default, Reflect, GizmoConfigGroup)]
struct ThickGizmos;

pub struct ScenePlugin;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.init_gizmo_group::<ThickGizmos>()
            .add_systems(Startup, (setup_camera, setup_scene, setup_gizmos))
            .add_systems(PreUpdate, fit_viewport)
            .add_systems(
                Update,
                (
                    (place_walker, follow_camera).chain(),
                    (update_labels, move_ground_fill, draw_gizmos).after(follow_camera),
                ),
            );
    }
}

/// Two cameras. The scene's draws only the part of the window the panels leave free (its
/// viewport), and clears the whole target to the panels' colour; egui's covers the whole
/// window, draws no world, and writes the result out. Why not one camera under the panels:
/// with no GPU (lavapipe, as in CI) egui blends every pixel it fills, and the two panels' fills
/// alone cost about a tenth of the frame; a cleared pixel costs next to nothing.
fn setup_camera(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
    target: Option<Res<OffscreenTarget>>,
) {
    let target = target.map(|t| RenderTarget::Image(t.0.clone().into()));
    let mut scene = commands.spawn((
        Camera2d,
        Camera {
            order: 0,
            clear_color: ClearColorConfig::Custom(PANEL_COLOR),
            // egui's camera, later on the same target, writes the shared texture out once.
            output_mode: CameraOutputMode::Skip,
            ..default()
        },
        MainCamera,
        Tonemapping::None,
        Msaa::Off,
        Projection::Orthographic(OrthographicProjection {
            scale: 1.0 / PX_PER_M,
            ..OrthographicProjection::default_2d()
        }),
        Transform::from_xyz(0.0, 0.5, 0.0),
        // The sky, behind everything and moving with the camera.
        children![(
            Mesh2d(meshes.add(Rectangle::new(40.0, 40.0))),
            MeshMaterial2d(materials.add(SKY_COLOR)),
            Transform::from_xyz(0.0, 0.0, -2.0),
        )],
    ));
    if let Some(target) = &target {
        scene.insert(target.clone());
    }
    let mut ui = commands.spawn((
        Camera2d,
        Camera {
            order: 1,
            clear_color: ClearColorConfig::None,
            ..default()
        },
        RenderLayers::none(),
        PrimaryEguiContext,
        Tonemapping::None,
        Msaa::Off,
    ));
    if let Some(target) = target {
        ui.insert(target);
    }
}

/// Keeps the scene camera's viewport on the part of the window the panels leave free.
fn fit_viewport(layout: Res<Layout>, mut cam: Single<&mut Camera, With<MainCamera>>) {
    let scale = cam.target_scaling_factor().unwrap_or(1.0);
    let size = UVec2::new(
        ((layout.width - layout.side_panel) * scale).max(1.0) as u32,
        ((layout.height - layout.bottom_panel) * scale).max(1.0) as u32,
    );
    if cam.viewport.as_ref().map(|v| v.physical_size) != Some(size) {
        cam.viewport = Some(Viewport {
            physical_position: UVec2::ZERO,
            physical_size: size,
            ..default()
        });
    }
}

fn setup_scene(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
    live: Res<Live>,
) {
    let p = &live.sim().plant.params;
    let leg1 = materials.add(LEG1_COLOR);
    let leg2 = materials.add(LEG2_COLOR);
    let torso = materials.add(TORSO_COLOR);
    let joint = materials.add(JOINT_COLOR);
    let femur_mesh = meshes.add(Capsule2d::new(0.038, p.femur.length as f32));
    let tibia_mesh = meshes.add(Capsule2d::new(0.033, p.tibia.length as f32));
    let torso_mesh = meshes.add(Capsule2d::new(0.05, p.torso.length as f32));
    let joint_mesh = meshes.add(Circle::new(0.026));
    let head_mesh = meshes.add(Circle::new(0.075));
    // Leg 2 behind the torso, leg 1 in front.
    for (leg, mat, z) in [(Leg::Two, &leg2, 0.1), (Leg::One, &leg1, 0.3)] {
        for (seg, mesh) in [
            (Segment::Femur(leg), &femur_mesh),
            (Segment::Tibia(leg), &tibia_mesh),
        ] {
            commands.spawn((
                seg,
                Mesh2d(mesh.clone()),
                MeshMaterial2d(mat.clone()),
                Transform::from_xyz(0.0, 0.0, z),
            ));
        }
        for j in [Joint::Knee(leg), Joint::Foot(leg)] {
            commands.spawn((
                j,
                Mesh2d(joint_mesh.clone()),
                MeshMaterial2d(joint.clone()),
                Transform::from_xyz(0.0, 0.0, z + 0.05),
            ));
        }
    }
    commands.spawn((
        Segment::Torso,
        Mesh2d(torso_mesh),
        MeshMaterial2d(torso.clone()),
        Transform::from_xyz(0.0, 0.0, 0.2),
    ));
    commands.spawn((
        Joint::Hip,
        Mesh2d(joint_mesh),
        MeshMaterial2d(joint),
        Transform::from_xyz(0.0, 0.0, 0.4),
    ));
    commands.spawn((
        Joint::Head,
        Mesh2d(head_mesh),
        MeshMaterial2d(torso),
        Transform::from_xyz(0.0, 0.0, 0.2),
    ));
    commands.spawn((
        GroundFill,
        Mesh2d(meshes.add(Rectangle::new(20.0, 3.0))),
        MeshMaterial2d(materials.add(GROUND_FILL)),
        Transform::from_xyz(0.0, -1.5, -1.0),
    ));
    for i in 0..LABEL_POOL {
        commands.spawn((
            GroundLabel(i),
            Text2d::new(""),
            TextFont::from_font_size(13.0),
            TextColor(GROUND_COLOR),
            Transform::from_xyz(0.0, -0.1, 1.0).with_scale(Vec3::splat(1.0 / PX_PER_M)),
        ));
    }
}

fn setup_gizmos(mut store: ResMut<GizmoConfigStore>) {
    let (cfg, _) = store.config_mut::<DefaultGizmoConfigGroup>();
    cfg.line.width = 2.0;
    let (cfg, _) = store.config_mut::<ThickGizmos>();
    cfg.line.width = 4.0;
    cfg.line.joints = GizmoLineJoint::Round(4);
}

fn v2(p: walker_sim::physics::Vec2) -> Vec2 {
    // Non-finite points (never expected: the simulator stops first) are drawn at the origin.
    if p.x.is_finite() && p.y.is_finite() {
        Vec2::new(p.x as f32, p.y as f32)
    } else {
        Vec2::ZERO
    }
}

/// Places a capsule (aligned with +Y) on the segment a-b.
fn segment_transform(tf: &mut Transform, a: Vec2, b: Vec2) {
    let d = b - a;
    let mid = (a + b) * 0.5;
    tf.translation.x = mid.x;
    tf.translation.y = mid.y;
    tf.rotation = Quat::from_rotation_z(Vec2::Y.angle_to(d));
}

fn place_walker(
    live: Res<Live>,
    mut segments: Query<(&Segment, &mut Transform), Without<Joint>>,
    mut joints: Query<(&Joint, &mut Transform), Without<Segment>>,
) {
    let s = live.skeleton();
    let stance = live.stance_leg();
    let (hip, top) = (v2(s.hip), v2(s.torso_top));
    // Which physical leg is which role this step.
    let knee = |leg: Leg| {
        v2(if leg == stance {
            s.stance_knee
        } else {
            s.swing_knee
        })
    };
    let foot = |leg: Leg| {
        v2(if leg == stance {
            s.stance_foot
        } else {
            s.swing_foot
        })
    };
    for (seg, mut tf) in &mut segments {
        match *seg {
            Segment::Femur(leg) => segment_transform(&mut tf, hip, knee(leg)),
            Segment::Tibia(leg) => segment_transform(&mut tf, knee(leg), foot(leg)),
            Segment::Torso => segment_transform(&mut tf, hip, top),
        }
    }
    let head = top + (top - hip).normalize_or_zero() * 0.1;
    for (j, mut tf) in &mut joints {
        let p = match *j {
            Joint::Knee(leg) => knee(leg),
            Joint::Foot(leg) => foot(leg),
            Joint::Hip => hip,
            Joint::Head => head,
        };
        tf.translation.x = p.x;
        tf.translation.y = p.y;
    }
}

/// The camera centre that puts the hip in the middle of the area the panels leave free,
/// with the ground near the bottom of that area.
/// The hip in the middle of the scene's viewport, the ground at 88 % of its height.
fn camera_centre(live: &Live, layout: &Layout) -> Vec2 {
    let hip_x = v2(live.skeleton().hip).x;
    let free_h = layout.height - layout.bottom_panel;
    Vec2::new(hip_x, 0.38 * free_h / PX_PER_M)
}

fn follow_camera(
    live: Res<Live>,
    layout: Res<Layout>,
    mut cam: Single<&mut Transform, With<MainCamera>>,
) {
    let c = camera_centre(&live, &layout);
    cam.translation.x = c.x;
    cam.translation.y = c.y;
}

fn move_ground_fill(
    cam: Single<&Transform, (With<MainCamera>, Without<GroundFill>)>,
    mut fill: Single<&mut Transform, With<GroundFill>>,
) {
    fill.translation.x = cam.translation.x;
}

/// Horizontal extent of the visible world.
fn visible_x(cam_x: f32, layout: &Layout) -> (f32, f32) {
    let half = 0.5 * (layout.width - layout.side_panel) / PX_PER_M + 0.2;
    (cam_x - half, cam_x + half)
}

fn update_labels(
    layout: Res<Layout>,
    cam: Single<&Transform, (With<MainCamera>, Without<GroundLabel>)>,
    mut labels: Query<(&GroundLabel, &mut Text2d, &mut Transform)>,
) {
    let (x0, _) = visible_x(cam.translation.x, &layout);
    let first = (x0 / 0.5).floor() as i64;
    for (GroundLabel(i), mut text, mut tf) in &mut labels {
        let k = first + *i as i64;
        tf.translation.x = k as f32 * 0.5;
        let s = format!("{:.1} m", k as f32 * 0.5);
        if text.0 != s {
            text.0 = s;
        }
    }
}

/// An arrow from `from` along `force` (N) at `scale` m/N, capped at [`MAX_ARROW`].
fn arrow(g: &mut Gizmos<ThickGizmos>, from: Vec2, force: Vec2, scale: f32, color: Color) {
    let mut d = force * scale;
    if !d.is_finite() || d.length() < 1e-3 {
        return;
    }
    if d.length() > MAX_ARROW {
        d = d.normalize() * MAX_ARROW;
    }
    g.arrow_2d(from, from + d, color).with_tip_length(0.05);
}

/// The `impact` view: velocities (m per m/s) and the impulse (m per N s).
const VELOCITY_SCALE: f32 = 0.25;
const IMPULSE_SCALE: f32 = 0.03;
const IMPACT_PRE_COLOR: Color = color(palette::IMPACT_PRE);
const IMPACT_POST_COLOR: Color = color(palette::IMPACT_POST);
const IMPULSE_COLOR: Color = color(palette::IMPULSE);

/// The desired pose's outline (the `constraints` teaching view).
const DESIRED_COLOR: Color = color(palette::DESIRED);

fn draw_gizmos(
    live: Res<Live>,
    layout: Res<Layout>,
    overlays: Res<super::teach::Overlays>,
    cam: Single<&Transform, With<MainCamera>>,
    mut gizmos: Gizmos,
    mut thick: Gizmos<ThickGizmos>,
) {
    let (x0, x1) = visible_x(cam.translation.x, &layout);
    thick.line_2d(Vec2::new(x0, 0.0), Vec2::new(x1, 0.0), GROUND_COLOR);
    for k in (x0 / 0.1).floor() as i64..=(x1 / 0.1).ceil() as i64 {
        let x = k as f32 * 0.1;
        let len = if k.rem_euclid(5) == 0 { 0.06 } else { 0.03 };
        gizmos.line_2d(Vec2::new(x, 0.0), Vec2::new(x, -len), GROUND_COLOR);
    }

    // Fading hip trail.
    let trail = live.trail_shown();
    let n = trail.len();
    for (i, (_, p)) in trail.iter().enumerate() {
        let alpha = 0.8 * (i + 1) as f32 / n as f32;
        gizmos
            .circle_2d(
                Isometry2d::from_translation(v2(*p)),
                0.008,
                LEG2_COLOR.with_alpha(alpha),
            )
            .resolution(10);
    }

    if overlays.constraints
        && let Some(d) = super::teach::desired_pose(&live)
    {
        // The pose the virtual constraints ask for, as a thin outline.
        let p = |v| v2(v);
        for (a, b) in [
            (d.hip, d.torso_top),
            (d.hip, d.stance_knee),
            (d.stance_knee, d.stance_foot),
            (d.hip, d.swing_knee),
            (d.swing_knee, d.swing_foot),
        ] {
            gizmos.line_2d(p(a), p(b), DESIRED_COLOR);
        }
    }
    if overlays.impact
        && let Some(iv) = super::teach::recent_impact(&live)
    {
        // The landing foot's velocity before (it then stops), the hip's before and after, and
        // the impulse the ground gives the landing foot.
        let (foot, hip) = (v2(iv.foot), v2(iv.hip));
        let v = |w: walker_sim::physics::Vec2| Vec2::new(w.x as f32, w.y as f32);
        arrow(
            &mut thick,
            foot,
            v(iv.foot_velocity_pre),
            VELOCITY_SCALE,
            IMPACT_PRE_COLOR,
        );
        arrow(
            &mut thick,
            hip,
            v(iv.hip_velocity_pre),
            VELOCITY_SCALE,
            IMPACT_PRE_COLOR,
        );
        arrow(
            &mut thick,
            hip,
            v(iv.hip_velocity_post),
            VELOCITY_SCALE,
            IMPACT_POST_COLOR,
        );
        arrow(
            &mut thick,
            foot,
            v(iv.impulse),
            IMPULSE_SCALE,
            IMPULSE_COLOR,
        );
    }
    if let Some(t) = live.twin_skeleton() {
        let p = |v| v2(v);
        for (a, b) in [
            (t.stance_foot, t.stance_knee),
            (t.stance_knee, t.hip),
            (t.hip, t.swing_knee),
            (t.swing_knee, t.swing_foot),
            (t.hip, t.torso_top),
        ] {
            thick.line_2d(p(a), p(b), TWIN_COLOR);
        }
        for j in [t.stance_knee, t.hip, t.swing_knee] {
            gizmos
                .circle_2d(Isometry2d::from_translation(p(j)), 0.018, TWIN_COLOR)
                .resolution(12);
        }
        gizmos
            .circle_2d(
                Isometry2d::from_translation(p(t.torso_top)),
                0.05,
                TWIN_COLOR,
            )
            .resolution(20);
    }

    let s = live.skeleton();
    let stance_color = match live.stance_leg() {
        Leg::One => LEG1_COLOR,
        Leg::Two => LEG2_COLOR,
    };
    // Stance-foot marker: a ring and a small pin into the ground.
    let foot = v2(s.stance_foot);
    gizmos
        .circle_2d(Isometry2d::from_translation(foot), 0.045, stance_color)
        .resolution(24);
    gizmos.line_2d(
        foot + Vec2::new(-0.04, -0.07),
        foot + Vec2::new(0.04, -0.07),
        stance_color,
    );
    gizmos.line_2d(foot + Vec2::new(-0.04, -0.07), foot, stance_color);
    gizmos.line_2d(foot + Vec2::new(0.04, -0.07), foot, stance_color);

    if let Some(sample) = live
        .viewed()
        .or(live.sim().trajectory.samples.last())
        .filter(|_| live.viewed().is_some() || live.outcome().is_none())
    {
        let grf = Vec2::new(sample.grf.tangential as f32, sample.grf.normal as f32);
        arrow(&mut thick, foot, grf, GRF_SCALE, GRF_COLOR);
    }
    // Pushes acting now (scenario, panel button, recorded ones), each at the point it acts
    // at; the mouse spring is drawn below.
    let push = live.push_shown();
    for (at, f) in [(v2(live.torso_com().0), push.torso), (v2(s.hip), push.hip)] {
        arrow(
            &mut thick,
            at,
            Vec2::new(f.x as f32, f.y as f32),
            PUSH_SCALE,
            PUSH_COLOR,
        );
    }
    if let Some(anchor) = live.drag_anchor {
        let (com, _) = live.torso_com();
        let (a, b) = (v2(com), v2(anchor));
        // The mouse spring as a zig-zag from the torso to the cursor.
        let d = b - a;
        let normal = d.perp().normalize_or_zero() * 0.025;
        let mut prev = a;
        for i in 1..=12 {
            let t = i as f32 / 12.0;
            let wiggle = if i == 12 {
                0.0
            } else if i % 2 == 0 {
                1.0
            } else {
                -1.0
            };
            let p = a + d * t + normal * wiggle;
            gizmos.line_2d(prev, p, DRAG_COLOR);
            prev = p;
        }
        gizmos
            .circle_2d(Isometry2d::from_translation(b), 0.02, DRAG_COLOR)
            .resolution(16);
        let f = Vec2::new(live.drag.x as f32, live.drag.y as f32);
        arrow(&mut thick, a, f, PUSH_SCALE, DRAG_COLOR);
    }
}
