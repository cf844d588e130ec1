//! The teaching views on the page (constraints, zero dynamics, stride map, energy): the
//! window's quantities ([`crate::viewer::teach::quantities`]) as JSON for the page to plot.
//!
//! Three kinds of data, by how often they change:
//! - each sample carries its own values ([`sample_values`]): the virtual-constraint outputs
//!   `y` and the step phase `s` on the gait followed (thesis (3.3), (3.29)), the point
//!   `(θ, ζ = σ²/2)` (thesis (3.13)) and the kinetic and potential energy on the plant;
//! - each frame carries the steps the stride map draws and the energy account of the last
//!   step ([`Steps`]);
//! - the curves of the gait followed (the HZD orbit, the `V_max` bound, the restricted
//!   Poincaré map) change only with the gait: a `views` message when they do ([`Curves`]).
//!
//! A walker with feet has the window's two views of it ([`crate::viewer::teach::feet`]): its
//! samples carry `(θ, ζ)` and its frames the stride map's steps ([`crate::serve::feet`]); its
//! `views` message the orbit of both phases and the map's fixed point and slope
//! ([`feet_curves`]).

use crate::serve::feet::FeetSession;
use crate::viewer::live::{Live, STRIDE_MAP_STEPS};
use crate::viewer::teach::feet::OrbitCurves;
use crate::viewer::teach::quantities::{
    existence_bound, impacts_before, orbit, phase_point, zero_dynamics,
};
use serde_json::{Value, json};
use walker_sim::control::Gait;
use walker_sim::control::gait::bezier::Alpha;
use walker_sim::control::gait::hzd::Outputs;
use walker_sim::physics::energy::step_energy;
use walker_sim::physics::{Model, Sample, Trajectory};

/// The teaching values of one sample: `y` (rad) and `s` on `gait`, `zd = [θ, ζ]` and
/// `kv = [K, V]` (J) on `plant`.
pub fn sample_values(plant: &Model, gait: &Gait, s: &Sample) -> Value {
    let o = Outputs::new(gait, &s.state);
    json!({
        "y": o.y.as_slice(),
        "s": o.s,
        "zd": phase_point(plant, &s.state),
        "kv": [plant.kinetic_energy(&s.state), plant.potential_energy(&s.state.q)],
    })
}

/// The curves of the gait followed, on the controller's model, as a `views` message: the
/// HZD orbit in `(θ, ζ)` and the impact's jump on it (thesis (3.46)–(3.50)), the slowest
/// step still completed (`V_max`, (3.52)), and the restricted Poincaré map
/// `ρ(ζ) = δ² ζ − V_zero(θ-)` ((3.49), book Theorem 5.5) as its slope and offset.
pub fn curves(live: &Live) -> Value {
    let gait = live.session.controller.inner.following();
    let zd = zero_dynamics(live);
    json!({
        "type": "views",
        "gait": gait.name,
        "orbit": orbit(&zd),
        "bound": existence_bound(&zd),
        "jump": [[zd.theta_minus, zd.zeta_star], [zd.theta_plus, zd.delta_zero_sq * zd.zeta_star]],
        "zeta_star": zd.zeta_star,
        "delta_sq": zd.delta_zero_sq,
        "v_minus": zd.v_zero_minus,
        "v_max": zd.v_zero_max,
        "exists": zd.exists,
    })
}

/// The curves of a walker with feet's gait, as a `views` message: the orbit's `(θ, ζ)` in
/// both phases, the switch (10.49) and the impact (10.53) as jumps ([`OrbitCurves`]), the
/// restricted Poincaré map's fixed point `ζ_a-` and slope ((10.85), (10.89)).
pub fn feet_curves(feet: &FeetSession) -> Value {
    let o = &feet.live.orbit;
    let c = OrbitCurves::of(o);
    json!({
        "type": "views",
        "gait": feet.live.gait_label(),
        "feet": {
            "flat": c.flat,
            "roll": c.roll,
            "switch": c.switch,
            "impact": c.impact,
            "rolls": c.rolls,
            "zeta_star": o.zeta_a_minus,
            "slope": o.slope,
            "deltas": c.deltas(o),
        },
    })
}

/// What the curves are drawn from: the gait followed and the controller (its model); for a
/// walker with feet, its gait and its orbit's fixed point.
#[derive(Debug, Clone, PartialEq)]
enum Key {
    Point {
        controller: String,
        gait: String,
        // (Boxed: the variants' sizes.)
        alpha: Box<Alpha>,
        theta: (f64, f64),
    },
    Feet {
        gait: String,
        zeta_star: u64,
    },
}

/// Sends the curves again only when what they are drawn from changes.
#[derive(Debug, Default)]
pub struct Curves {
    key: Option<Key>,
}

impl Curves {
    /// The `views` message, when the gait followed (or the controller) changed since the last.
    pub fn changed(&mut self, live: &Live) -> Option<Value> {
        let gait = live.session.controller.inner.following();
        let key = Key::Point {
            controller: live.settings.controller.clone(),
            gait: gait.name.clone(),
            alpha: Box::new(gait.alpha),
            theta: (gait.theta_plus, gait.theta_minus),
        };
        self.fresh(key).then(|| curves(live))
    }

    /// The same for a walker with feet: when its gait (its orbit) changed.
    pub fn changed_feet(&mut self, feet: &FeetSession) -> Option<Value> {
        let key = Key::Feet {
            gait: feet.live.gait_label(),
            zeta_star: feet.live.orbit.zeta_a_minus.to_bits(),
        };
        self.fresh(key).then(|| feet_curves(feet))
    }

    /// Whether `key` is not the last one's (and keeps it).
    fn fresh(&mut self, key: Key) -> bool {
        if self.key.as_ref() == Some(&key) {
            return false;
        }
        self.key = Some(key);
        true
    }
}

/// The stride map's steps and the last step's energy account at a time; the account (an
/// integral over the step's samples) is computed once per step.
#[derive(Debug, Default)]
pub struct Steps {
    account: Option<(u64, Value)>,
}

impl Steps {
    /// `zeta`: `ζ-` of the last [`STRIDE_MAP_STEPS`] steps completed by `t`, on `plant`;
    /// `account`: the energy balance of the last of them ([`walker_sim::physics::energy`]),
    /// or null before the first impact.
    pub fn at(&mut self, plant: &Model, trajectory: &Trajectory, t: f64) -> Value {
        let shown = impacts_before(trajectory, t, STRIDE_MAP_STEPS);
        let zeta: Vec<f64> = shown
            .iter()
            .map(|i| phase_point(plant, &i.pre)[1])
            .collect();
        let account = match shown.last() {
            None => Value::Null,
            Some(imp) => {
                let bits = imp.t.to_bits();
                match &self.account {
                    Some((b, v)) if *b == bits => v.clone(),
                    _ => {
                        let v = step_energy(plant, trajectory, imp).map_or(Value::Null, |e| {
                            json!({
                                "step": e.step,
                                "change": e.end - e.start,
                                "motors": e.motor_work,
                                "friction": e.friction_loss,
                                "pushes": e.push_work,
                                "residual": e.residual(),
                                "impact": e.impact_loss,
                            })
                        });
                        self.account = Some((bits, v.clone()));
                        v
                    }
                }
            }
        };
        json!({"zeta": zeta, "account": account})
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use walker_sim::control::Scenario;

    fn walked(seconds: f64) -> Live {
        let mut live = Live::new(Scenario {
            steps: 100,
            ..Scenario::default()
        })
        .unwrap();
        live.run_for(seconds);
        live
    }

    /// The page's curves are the window's: the orbit starts at `δ² ζ*` at θ+ and ends at
    /// ζ* at θ- (it closes through the impact), and ρ has ζ* as its fixed point.
    #[test]
    fn the_curves_close_the_orbit_through_the_impact_and_rho_fixes_zeta_star() {
        let live = walked(0.1);
        let v = curves(&live);
        let orbit = v["orbit"].as_array().unwrap();
        let (first, last) = (&orbit[0], orbit.last().unwrap());
        let jump = &v["jump"];
        let zeta_star = v["zeta_star"].as_f64().unwrap();
        let delta_sq = v["delta_sq"].as_f64().unwrap();
        assert!((first[1].as_f64().unwrap() - delta_sq * zeta_star).abs() < 1e-9 * zeta_star);
        assert!((last[1].as_f64().unwrap() - zeta_star).abs() < 1e-6 * zeta_star);
        assert_eq!(jump[0][0], last[0]);
        assert_eq!(jump[1][0], first[0]);
        let rho = delta_sq * zeta_star - v["v_minus"].as_f64().unwrap();
        assert!(
            (rho - zeta_star).abs() < 1e-9 * zeta_star,
            "{rho} {zeta_star}"
        );
        // The thesis gait is stable and exists: 0 < δ² < 1, ζ* above the bound.
        assert!(0.0 < delta_sq && delta_sq < 1.0);
        assert!(v["exists"].as_bool().unwrap());
    }

    /// Sent once per gait, again when the gait followed changes.
    #[test]
    fn the_curves_are_sent_again_only_when_the_gait_changes() {
        let mut live = walked(0.1);
        let mut curves = Curves::default();
        assert!(curves.changed(&live).is_some());
        live.run_for(0.5);
        assert!(curves.changed(&live).is_none());
        live.set_controller("mpc");
        assert!(curves.changed(&live).is_some());
    }

    /// A walker with feet's curves: sent once per gait, again for another gait (its orbit),
    /// not for a reset on the same one.
    #[test]
    fn a_walker_with_feet_gets_its_curves_again_only_for_another_gait() {
        let robot = walker_sim::physics::robot::find("feet7");
        let mut feet = FeetSession::start(&robot, &Scenario::default()).unwrap();
        let mut curves = Curves::default();
        let first = curves.changed_feet(&feet).unwrap();
        feet.live.run_for(0.5);
        assert!(curves.changed_feet(&feet).is_none());
        feet.live.reset_to(None);
        assert!(curves.changed_feet(&feet).is_none());
        let other = feet
            .live
            .gaits
            .iter()
            .find(|g| g.to_string_lossy().ends_with("feet7-0.8.json"))
            .unwrap()
            .clone();
        feet.live.reset_to(Some(other));
        let again = curves.changed_feet(&feet).unwrap();
        assert_eq!(again["gait"], "feet7-0.8");
        let star = |v: &Value| v["feet"]["zeta_star"].as_f64().unwrap();
        assert!(
            star(&again) < 0.8 * star(&first),
            "{} {}",
            star(&again),
            star(&first)
        );
    }

    /// On the walk the outputs stay small and the stride map's steps sit near ζ*; the energy
    /// account of a step balances to the integration error.
    #[test]
    fn the_walk_sits_on_the_orbit_and_its_steps_balance() {
        let live = walked(4.0);
        let sim = live.sim();
        let s = sim.trajectory.samples.last().unwrap();
        let gait = live.session.controller.inner.following();
        let v = sample_values(&sim.plant, gait, s);
        for y in v["y"].as_array().unwrap() {
            assert!(y.as_f64().unwrap().abs() < 0.02, "{v}");
        }
        let [k, p] = [0, 1].map(|i| v["kv"][i].as_f64().unwrap());
        assert!((k + p - sim.plant.energy(&s.state)).abs() < 1e-9);
        let steps = Steps::default().at(&sim.plant, &sim.trajectory, s.t);
        let zeta = steps["zeta"].as_array().unwrap();
        assert_eq!(
            zeta.len(),
            STRIDE_MAP_STEPS.min(sim.trajectory.impacts.len())
        );
        let zeta_star = curves(&live)["zeta_star"].as_f64().unwrap();
        let last = zeta.last().unwrap().as_f64().unwrap();
        assert!(
            (last - zeta_star).abs() < 0.02 * zeta_star,
            "{last} {zeta_star}"
        );
        let a = &steps["account"];
        assert!(a["residual"].as_f64().unwrap().abs() < 1e-3, "{a}");
        assert!(a["impact"].as_f64().unwrap() > 0.0);
    }
}
