//! The one-step transition gait between two gaits, book §7.2 (7.11)–(7.13); the controller
//! that switches through it at impacts is [`crate::controllers::schedule::GaitSchedule`].
//!
//! From a gait α to a gait β the transition gait `(α→β)` starts where α's steps start and ends
//! where β's end: its first two columns continue α (so `Δ(S ∩ Z_α) ⊂ Z_(α→β)`, 7.12a), its
//! last two are β's (so `S ∩ Z_(α→β) = S ∩ Z_β`, 7.12b), and the middle columns are the
//! average (7.13). One step on `(α→β)` after an impact on α, then β.

use crate::gait::Gait;
use crate::gait::bezier::{Alpha, DEGREE};
/// The transition gait `(α→β)` of book (7.11) and (7.13), all of degree M = 6.
pub fn transition(a: &Gait, b: &Gait) -> Gait {
    let (ta_p, ta_m) = (a.theta_plus, a.theta_minus);
    let (tb_p, tb_m) = (b.theta_plus, b.theta_minus);
    let m = DEGREE;
    let mut alpha = Alpha::zeros();
    for i in 0..4 {
        let (ai, bi) = (a.alpha.row(i), b.alpha.row(i));
        alpha[(i, 0)] = ai[0];
        alpha[(i, 1)] = (tb_m - ta_p) / (ta_m - ta_p) * (ai[1] - ai[0]) + ai[0];
        for k in 2..=m - 2 {
            alpha[(i, k)] = 0.5 * (ai[k] + bi[k]);
        }
        alpha[(i, m - 1)] = (tb_m - ta_p) / (tb_m - tb_p) * (bi[m - 1] - bi[m]) + bi[m];
        alpha[(i, m)] = bi[m];
    }
    Gait {
        name: format!("{} → {}", a.name, b.name),
        alpha,
        theta_plus: ta_p,
        theta_minus: tb_m,
        x_minus: b.x_minus,
        source: Some("transition gait, book (7.11)–(7.13)".into()),
        stats: None,
        phase: a.phase,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::hzd::Outputs;
    use crate::gait::hzd::on_manifold;
    use walker_physics::{Model, State};

    fn library(speed: &str) -> Gait {
        let path = format!(
            "{}/../assets/gaits/hzd-{speed}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        Gait::load(std::path::Path::new(&path)).unwrap()
    }

    /// (7.12a): α's post-impact states lie on Z_(α→β); (7.12b): the end of the transition
    /// step lies on Z_β, with the same velocity direction.
    #[test]
    fn transition_gait_joins_the_two_zero_dynamics_manifolds() {
        let m = Model::rabbit();
        let (a, b) = (library("0.6"), library("1.0"));
        let ab = transition(&a, &b);
        let post = m.impact(&a.x_minus).post;
        let on_a = Outputs::new(&a, &post);
        assert!(on_a.y.norm() < 1e-9 && on_a.dy.norm() < 1e-9);
        let out = Outputs::new(&ab, &post);
        assert!(out.y.norm() < 1e-9, "y = {}", out.y);
        assert!(out.dy.norm() < 1e-9, "y' = {}", out.dy);
        let (q, lambda) = on_manifold(&ab, ab.theta_minus);
        let end = Outputs::new(&b, &State::new(q, lambda));
        assert!(end.y.norm() < 1e-9, "y_β = {}", end.y);
        assert!(end.dy.norm() < 1e-9, "y'_β = {}", end.dy);
    }
}
