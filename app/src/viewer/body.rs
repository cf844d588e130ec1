//! The walker's body as the scene draws it: one definition of its bones (capsules between two
//! of its points) and joint marks (discs on one), for RABBIT ([`Body::rabbit`]) and for a
//! walker with feet (`viewer/feet.rs` builds one from the robot file). The scene spawns one
//! entity per piece and places it every frame from the points the run gives
//! ([`Shown::points`]); the teaching outline and the twin's ghost draw
//! RABBIT's bones from the same list.

use bevy::prelude::*;
use walker_sim::physics::Leg;
use walker_sim::physics::kinematics::Skeleton;

/// What colour a piece takes: its physical leg's (leg 1 red, leg 2 blue), the torso's, or
/// the joints'.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Leg(Leg),
    Torso,
    Joint,
}

/// A capsule between two points, or a disc on one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// From point `from` to point `to`, `length` apart (the link's length: a rigid body's
    /// points keep their distance).
    Bone {
        from: usize,
        to: usize,
        length: f32,
    },
    Disc {
        at: usize,
    },
}

/// One drawn piece of the body: its shape, radius (m), colour and depth (larger is nearer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    pub shape: Shape,
    pub radius: f32,
    pub part: Part,
    pub z: f32,
}

/// The pieces, in the order they are spawned, over a list of points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Body {
    pub pieces: Vec<Piece>,
}

/// Depths: leg 2 behind the torso, leg 1 in front; a leg's joints just above its bones.
pub const fn leg_z(leg: Leg) -> f32 {
    match leg {
        Leg::One => 0.3,
        Leg::Two => 0.1,
    }
}
pub const TORSO_Z: f32 = 0.2;
pub const HIP_Z: f32 = 0.4;
pub const JOINT_LIFT: f32 = 0.05;
/// Radii (m) of the torso, a femur, a tibia, a joint and the head.
pub const TORSO_RADIUS: f32 = 0.05;
pub const FEMUR_RADIUS: f32 = 0.038;
pub const TIBIA_RADIUS: f32 = 0.033;
pub const JOINT_RADIUS: f32 = 0.026;
pub const HEAD_RADIUS: f32 = 0.075;
/// The head's centre beyond the torso's top, along the torso (m).
pub const HEAD_OFFSET: f32 = 0.1;

/// RABBIT's points, in [`rabbit_points`]' order.
pub mod rabbit {
    use walker_sim::physics::Leg;
    pub const HIP: usize = 0;
    pub const TOP: usize = 1;
    pub const HEAD: usize = 2;
    pub const fn knee(leg: Leg) -> usize {
        match leg {
            Leg::One => 3,
            Leg::Two => 5,
        }
    }
    pub const fn foot(leg: Leg) -> usize {
        knee(leg) + 1
    }
    pub const POINTS: usize = 7;
}

impl Body {
    /// RABBIT: each leg a femur and a tibia with a knee and a foot (leg 2 first, behind), the
    /// torso, the hip and the head.
    pub fn rabbit(femur: f64, tibia: f64, torso: f64) -> Body {
        use rabbit::*;
        let mut pieces = Vec::new();
        for leg in [Leg::Two, Leg::One] {
            let z = leg_z(leg);
            for (from, to, length, radius) in [
                (HIP, knee(leg), femur, FEMUR_RADIUS),
                (knee(leg), foot(leg), tibia, TIBIA_RADIUS),
            ] {
                pieces.push(Piece {
                    shape: Shape::Bone {
                        from,
                        to,
                        length: length as f32,
                    },
                    radius,
                    part: Part::Leg(leg),
                    z,
                });
            }
            for at in [knee(leg), foot(leg)] {
                pieces.push(Piece {
                    shape: Shape::Disc { at },
                    radius: JOINT_RADIUS,
                    part: Part::Joint,
                    z: z + JOINT_LIFT,
                });
            }
        }
        pieces.extend([
            Piece {
                shape: Shape::Bone {
                    from: HIP,
                    to: TOP,
                    length: torso as f32,
                },
                radius: TORSO_RADIUS,
                part: Part::Torso,
                z: TORSO_Z,
            },
            Piece {
                shape: Shape::Disc { at: HIP },
                radius: JOINT_RADIUS,
                part: Part::Joint,
                z: HIP_Z,
            },
            Piece {
                shape: Shape::Disc { at: HEAD },
                radius: HEAD_RADIUS,
                part: Part::Torso,
                z: TORSO_Z,
            },
        ]);
        Body { pieces }
    }

    /// The bones' end points, in order (outlines: the desired pose, the twin).
    pub fn bones(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.pieces.iter().filter_map(|p| match p.shape {
            Shape::Bone { from, to, .. } => Some((from, to)),
            Shape::Disc { .. } => None,
        })
    }
}

/// A point of the simulator's in the scene's coordinates. Non-finite points (never expected:
/// the simulator stops first) are drawn at the origin.
pub fn v2(p: walker_sim::physics::Vec2) -> Vec2 {
    if p.x.is_finite() && p.y.is_finite() {
        Vec2::new(p.x as f32, p.y as f32)
    } else {
        Vec2::ZERO
    }
}

/// The head's centre over a torso from `hip` to `top`.
pub fn head(hip: Vec2, top: Vec2) -> Vec2 {
    top + (top - hip).normalize_or_zero() * HEAD_OFFSET
}

/// RABBIT's points from its skeleton, the stance leg being `stance`.
pub fn rabbit_points(s: &Skeleton, stance: Leg) -> Vec<Vec2> {
    let (hip, top) = (v2(s.hip), v2(s.torso_top));
    let mut p = vec![Vec2::ZERO; rabbit::POINTS];
    p[rabbit::HIP] = hip;
    p[rabbit::TOP] = top;
    p[rabbit::HEAD] = head(hip, top);
    for leg in [Leg::One, Leg::Two] {
        let (knee, foot) = if leg == stance {
            (s.stance_knee, s.stance_foot)
        } else {
            (s.swing_knee, s.swing_foot)
        };
        p[rabbit::knee(leg)] = v2(knee);
        p[rabbit::foot(leg)] = v2(foot);
    }
    p
}

/// What the scene, the camera and the clocks need of a run, whichever walker it is (RABBIT's
/// `Live`, a walker with feet's `FeetLive`).
pub trait Shown: Resource + Component<Mutability = bevy::ecs::component::Mutable> {
    /// Advances the display clock by `dt` seconds of wall or frame time.
    fn advance(&mut self, dt: f64);
    /// Simulated time now (s).
    fn time(&self) -> f64;
    /// The points the body's pieces are placed on, in the world (m), at the tick shown.
    fn points(&self) -> Vec<Vec2>;
    /// Where the camera looks: the hip, at the tick shown.
    fn focus(&self) -> Vec2;
}
