//! The world drawn in metres: ground with 0.1 m ticks and labels, the walker as capsules
//! (leg 1 red, leg 2 blue, as in the thesis figures), the stance-foot marker, the fading hip
//! trail, the stance ground-reaction arrow, push and drag arrows. The camera follows the hip.

use super::body::{Body, Part, Shape, Shown, rabbit_points, v2};
use super::live::Live;
use super::palette::color;
use super::resources::{Layout, OffscreenTarget};
use bevy::camera::visibility::RenderLayers;
use bevy::camera::{CameraOutputMode, RenderTarget, Viewport};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::ecs::system::ScheduleSystem;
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
pub const GROUND_COLOR: Color = color(palette::GROUND);
const GROUND_FILL: Color = color(palette::GROUND_FILL);
pub const GRF_COLOR: Color = color(palette::GRF);
pub const PUSH_COLOR: Color = color(palette::PUSH);
const DRAG_COLOR: Color = color(palette::DRAG);
/// The rapier twin's ghost: translucent, so the analytic walker shows through.
const TWIN_COLOR: Color = color(palette::TWIN);
const SKY_COLOR: Color = color(palette::SKY);
/// egui's dark panel fill (`Visuals::dark().panel_fill`, grey 27): the panels draw none.
const PANEL_COLOR: Color = color(palette::PANEL);

/// Metres of arrow per newton.
pub const GRF_SCALE: f32 = 0.0012;
pub const PUSH_SCALE: f32 = 0.004;
/// Longest arrow drawn (m); longer forces are drawn at this length.
pub const MAX_ARROW: f32 = 1.2;
const LABEL_POOL: usize = 24;

#[derive(Component)]
pub struct MainCamera;

/// One piece of the body (a bone or a joint's disc), placed on the run's points.
#[derive(Component, Clone, Copy, PartialEq)]
struct Placed(Shape);

#[derive(Component)]
struct GroundFill;

#[derive(Component)]
struct GroundLabel(usize);

/// Thick lines (ground, arrows).
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct ThickGizmos;

/// RABBIT's scene.
pub struct ScenePlugin;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        add_scene::<Live, _, _>(app, setup_scene, draw_gizmos);
    }
}

/// The scene of a walker `L`: the cameras, the ground and its labels, the body placed on
/// `L`'s points and the camera following it; `setup` spawns the body (with
/// [`spawn_body`]) and the ground ([`spawn_ground`]), `draw` the gizmos over it (the ground
/// line with [`draw_ground`] first).
pub fn add_scene<L: Shown, M1, M2>(
    app: &mut App,
    setup: impl IntoScheduleConfigs<ScheduleSystem, M1>,
    draw: impl IntoScheduleConfigs<ScheduleSystem, M2>,
) {
    app.init_gizmo_group::<ThickGizmos>()
        .add_systems(Startup, (setup_camera, setup, setup_gizmos))
        .add_systems(PreUpdate, fit_viewport)
        .add_systems(
            Update,
            (
                (place_body::<L>, follow_camera::<L>).chain(),
                (update_labels, move_ground_fill, draw).after(follow_camera::<L>),
            ),
        );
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

/// RABBIT's body with the run's plant's lengths.
fn rabbit_body(live: &Live) -> Body {
    let p = &live.sim().plant.params;
    Body::rabbit(p.femur.length, p.tibia.length, p.torso.length)
}

fn setup_scene(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
    live: Res<Live>,
) {
    spawn_body(
        &mut commands,
        &mut meshes,
        &mut materials,
        &rabbit_body(&live),
    );
    spawn_ground(&mut commands, &mut meshes, &mut materials);
}

/// The material of each [`Part`].
pub fn part_color(part: Part) -> Color {
    match part {
        Part::Leg(Leg::One) => LEG1_COLOR,
        Part::Leg(Leg::Two) => LEG2_COLOR,
        Part::Torso => TORSO_COLOR,
        Part::Joint => JOINT_COLOR,
    }
}

/// One entity per piece of `body`, in its order (a capsule per bone, a disc per joint).
pub fn spawn_body(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<ColorMaterial>,
    body: &Body,
) {
    let parts = [
        Part::Leg(Leg::One),
        Part::Leg(Leg::Two),
        Part::Torso,
        Part::Joint,
    ];
    let mats: Vec<_> = parts
        .iter()
        .map(|&p| (p, materials.add(part_color(p))))
        .collect();
    // One mesh per shape and size, shared by the pieces that have it.
    let mut cache: Vec<((bool, u32, u32), Handle<Mesh>)> = Vec::new();
    for piece in &body.pieces {
        let key = match piece.shape {
            Shape::Bone { length, .. } => (true, piece.radius.to_bits(), length.to_bits()),
            Shape::Disc { .. } => (false, piece.radius.to_bits(), 0),
        };
        let mesh = match cache.iter().find(|(k, _)| *k == key) {
            Some((_, m)) => m.clone(),
            None => {
                let m = match piece.shape {
                    Shape::Bone { length, .. } => meshes.add(Capsule2d::new(piece.radius, length)),
                    Shape::Disc { .. } => meshes.add(Circle::new(piece.radius)),
                };
                cache.push((key, m.clone()));
                m
            }
        };
        let mat = mats
            .iter()
            .find(|(p, _)| *p == piece.part)
            .map(|(_, m)| m.clone())
            .expect("every part has a material");
        commands.spawn((
            Placed(piece.shape),
            Mesh2d(mesh),
            MeshMaterial2d(mat),
            Transform::from_xyz(0.0, 0.0, piece.z),
        ));
    }
}

/// The earth below the ground line and the pool of the ground's labels.
pub fn spawn_ground(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<ColorMaterial>,
) {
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

/// Places a capsule (aligned with +Y) on the segment a-b.
fn segment_transform(tf: &mut Transform, a: Vec2, b: Vec2) {
    let d = b - a;
    let mid = (a + b) * 0.5;
    tf.translation.x = mid.x;
    tf.translation.y = mid.y;
    tf.rotation = Quat::from_rotation_z(Vec2::Y.angle_to(d));
}

/// Places every piece of the body on the run's points.
fn place_body<L: Shown>(live: Res<L>, mut pieces: Query<(&Placed, &mut Transform)>) {
    let p = live.points();
    let at = |i: usize| p.get(i).copied().unwrap_or(Vec2::ZERO);
    for (Placed(shape), mut tf) in &mut pieces {
        match *shape {
            Shape::Bone { from, to, .. } => segment_transform(&mut tf, at(from), at(to)),
            Shape::Disc { at: i } => {
                let c = at(i);
                tf.translation.x = c.x;
                tf.translation.y = c.y;
            }
        }
    }
}

/// The camera centre that puts the hip in the middle of the area the panels leave free,
/// with the ground near the bottom of that area.
/// The hip in the middle of the scene's viewport, the ground at 88 % of its height.
fn camera_centre(live: &impl Shown, layout: &Layout) -> Vec2 {
    let hip_x = live.focus().x;
    let free_h = layout.height - layout.bottom_panel;
    Vec2::new(hip_x, 0.38 * free_h / PX_PER_M)
}

fn follow_camera<L: Shown>(
    live: Res<L>,
    layout: Res<Layout>,
    mut cam: Single<&mut Transform, With<MainCamera>>,
) {
    let c = camera_centre(&*live, &layout);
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
pub fn visible_x(cam_x: f32, layout: &Layout) -> (f32, f32) {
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
pub fn arrow(g: &mut Gizmos<ThickGizmos>, from: Vec2, force: Vec2, scale: f32, color: Color) {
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

/// The ground line over the visible world, with ticks every 0.1 m (longer every 0.5 m).
pub fn draw_ground(
    gizmos: &mut Gizmos,
    thick: &mut Gizmos<ThickGizmos>,
    cam_x: f32,
    layout: &Layout,
) {
    let (x0, x1) = visible_x(cam_x, layout);
    thick.line_2d(Vec2::new(x0, 0.0), Vec2::new(x1, 0.0), GROUND_COLOR);
    for k in (x0 / 0.1).floor() as i64..=(x1 / 0.1).ceil() as i64 {
        let x = k as f32 * 0.1;
        let len = if k.rem_euclid(5) == 0 { 0.06 } else { 0.03 };
        gizmos.line_2d(Vec2::new(x, 0.0), Vec2::new(x, -len), GROUND_COLOR);
    }
}

/// The hip's fading trail: (simulated time, world point), oldest first.
pub fn draw_trail(gizmos: &mut Gizmos, trail: &[(f64, walker_sim::physics::Vec2)]) {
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
}

fn draw_gizmos(
    live: Res<Live>,
    layout: Res<Layout>,
    overlays: Res<super::teach::Overlays>,
    cam: Single<&Transform, With<MainCamera>>,
    mut gizmos: Gizmos,
    mut thick: Gizmos<ThickGizmos>,
) {
    draw_ground(&mut gizmos, &mut thick, cam.translation.x, &layout);
    draw_trail(&mut gizmos, live.trail_shown());

    if overlays.constraints
        && let Some(d) = super::teach::desired_pose(&live)
    {
        // The pose the virtual constraints ask for, as a thin outline of the body's bones.
        let p = rabbit_points(&d, live.stance_leg());
        for (a, b) in rabbit_body(&live).bones() {
            gizmos.line_2d(p[a], p[b], DESIRED_COLOR);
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
        // One colour for both legs: which physical leg the twin stands on does not matter.
        let bones = rabbit_points(&t, live.stance_leg());
        for (a, b) in rabbit_body(&live).bones() {
            thick.line_2d(bones[a], bones[b], TWIN_COLOR);
        }
        let p = |v| v2(v);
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
        draw_spring(&mut gizmos, a, b);
        let f = Vec2::new(live.drag.x as f32, live.drag.y as f32);
        arrow(&mut thick, a, f, PUSH_SCALE, DRAG_COLOR);
    }
}

/// The mouse spring as a zig-zag from the torso's centre of mass `a` to the cursor `b`.
pub fn draw_spring(gizmos: &mut Gizmos, a: Vec2, b: Vec2) {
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
}
