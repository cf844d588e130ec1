//! Typed vectors of the pinned five-link model (thesis eq. 2.6).
//!
//! `q = (q1, q2, q3, q4, q5)`: stance hip, swing hip (femur relative to torso), stance knee,
//! swing knee (tibia relative to femur), torso angle from the upward vertical (absolute).

use nalgebra::{SMatrix, SVector, Vector2};

/// Configuration `q` (rad).
pub type Config = SVector<f64, 5>;
/// Joint rates `q'` (rad/s).
pub type Rates = SVector<f64, 5>;
/// Actuator torques `u = (u1, u2, u3, u4)` on q1..q4 (N m).
pub type Torques = SVector<f64, 4>;
/// A 5x5 matrix over the configuration (D, C, ...).
pub type Mat5 = SMatrix<f64, 5, 5>;
/// A planar vector (x forward, y up).
pub type Vec2 = Vector2<f64>;

/// The stance-phase state `x = (q; q')` of thesis (2.13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub q: Config,
    pub dq: Rates,
}

impl State {
    pub fn new(q: Config, dq: Rates) -> State {
        State { q, dq }
    }

    /// From the thesis' 10-vector ordering `(q1..q5, q1'..q5')`.
    pub fn from_array(x: [f64; 10]) -> State {
        State {
            q: Config::from_column_slice(&x[..5]),
            dq: Rates::from_column_slice(&x[5..]),
        }
    }

    pub fn to_array(&self) -> [f64; 10] {
        let mut x = [0.0; 10];
        x[..5].copy_from_slice(self.q.as_slice());
        x[5..].copy_from_slice(self.dq.as_slice());
        x
    }

    pub fn to_vector(&self) -> SVector<f64, 10> {
        SVector::<f64, 10>::from_column_slice(&self.to_array())
    }

    pub fn from_vector(x: &SVector<f64, 10>) -> State {
        State {
            q: x.fixed_rows::<5>(0).into_owned(),
            dq: x.fixed_rows::<5>(5).into_owned(),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.dq.iter()).all(|v| v.is_finite())
    }
}

/// Relabelling of thesis (2.22): the legs swap roles at impact, the torso angle is kept.
pub fn relabel(q: &Config) -> Config {
    Config::new(q[1], q[0], q[3], q[2], q[4])
}
