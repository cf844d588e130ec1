//! Property test of the window's timeline (issue #25, point 9): whatever the sequence of
//! ticks, inputs, snapshots and rewinds, the saved recording replays the run bit for bit.
//! The session is driven as `walker window` drives it (`Live`): inputs through
//! [`Session::apply`], a snapshot of the whole session now and then, a rewind from the latest
//! snapshot at or before the tick chosen, and the snapshots after it dropped.

use proptest::prelude::*;
use walker_control::scenario::{Change, Event, PlantScale, Scenario, Session, Timing};
use walker_physics::Vec2;

/// One thing the window's user (or its clock) does.
#[derive(Debug, Clone)]
enum Op {
    /// Simulates this many 1 ms ticks.
    Ticks(u16),
    /// The mouse spring or the push button: a force held from now.
    Push(f64, f64),
    /// The torso-mass slider.
    Mass(f64),
    /// The noise slider.
    Noise(f64),
    /// The controller list: `ctpd-sat` or `ctpd`.
    Controller(bool),
    /// The timeline keeps a snapshot of the session now.
    Snapshot,
    /// Looks back to a tick between the `k`-th snapshot (counted from the latest, modulo how
    /// many there are) and the present, at this fraction of the way, and runs from there.
    Rewind(usize, f64),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (1u16..400).prop_map(Op::Ticks),
        2 => (-60.0..60.0f64, -20.0..20.0f64).prop_map(|(x, y)| Op::Push(x, y)),
        1 => (0.6..1.8f64).prop_map(Op::Mass),
        1 => (0.0..15.0f64).prop_map(Op::Noise),
        1 => any::<bool>().prop_map(Op::Controller),
        2 => Just(Op::Snapshot),
        2 => (0usize..4, 0.0..=1.0f64).prop_map(|(k, f)| Op::Rewind(k, f)),
    ]
}

/// The scenario the window was opened on: its own events, a plant error and noise, so that
/// a rewind has the scenario's events to keep or drop as well as the inputs.
fn opened() -> Scenario {
    Scenario {
        steps: 100_000,
        seed: 11,
        noise_percent: 2.0,
        plant: PlantScale {
            torso: 1.1,
            femur: 0.9,
            tibia: 1.1,
        },
        events: vec![
            Event::at(0.15, Change::Push(Vec2::new(25.0, 0.0))),
            Event::at(0.3, Change::Push(Vec2::zeros())),
            Event::at(0.7, Change::TorsoMassScale(1.2)),
            Event::at(1.1, Change::NoisePercent(6.0)),
            Event::at(1.6, Change::Controller("ctpd-sat".into())),
        ],
        ..Scenario::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn any_sequence_of_inputs_and_rewinds_replays_bit_for_bit(
        ops in proptest::collection::vec(op(), 1..40)
    ) {
        let mut s = Session::new(&opened(), Timing::Off).unwrap();
        let mut snapshots = vec![s.snapshot()];
        let mut rewinds = 0;
        for op in &ops {
            match *op {
                Op::Ticks(n) => {
                    for _ in 0..n {
                        if s.tick().is_some() {
                            break;
                        }
                    }
                }
                Op::Push(x, y) => s.apply(Change::Push(Vec2::new(x, y))).unwrap(),
                Op::Mass(m) => s.apply(Change::TorsoMassScale(m)).unwrap(),
                Op::Noise(p) => s.apply(Change::NoisePercent(p)).unwrap(),
                Op::Controller(sat) => {
                    let name = if sat { "ctpd-sat" } else { "ctpd" };
                    s.apply(Change::Controller(name.into())).unwrap()
                }
                Op::Snapshot => snapshots.push(s.snapshot()),
                Op::Rewind(k, f) => {
                    let from = &snapshots[snapshots.len() - 1 - k % snapshots.len()];
                    let (t0, now) = (from.sim.time(), s.sim.time());
                    let at = t0 + f * (now - t0);
                    // The latest snapshot at or before the tick, as the window takes it.
                    let snapshot = snapshots
                        .iter()
                        .rev()
                        .find(|x| x.sim.time() <= at)
                        .unwrap()
                        .clone();
                    s.rewind(&snapshot, at);
                    snapshots.retain(|x| x.sim.time() <= at);
                    prop_assert!(s.events().iter().all(|e| e.t <= s.sim.time()));
                    let (end, fell) = (s.sim.time(), s.sim.outcome().is_some());
                    prop_assert!(end >= at);
                    prop_assert!(
                        s.sim.trajectory.samples.last().is_none_or(|x| x.t < end || fell),
                        "samples after the rewind point"
                    );
                    rewinds += 1;
                }
            }
        }
        let recording = s.recording();
        let back = Scenario::parse(&recording.to_toml().unwrap()).unwrap();
        prop_assert_eq!(&back, &recording);
        let (replay, outcome) = Session::new(&back, Timing::Off).unwrap().run();
        let window = &s.sim.trajectory;
        prop_assert_eq!(replay.samples.len(), window.samples.len(), "{} rewinds", rewinds);
        prop_assert!(replay.samples == window.samples, "the replay differs ({} rewinds)", rewinds);
        prop_assert!(replay.impacts == window.impacts);
        if let Some(o) = s.sim.outcome() {
            prop_assert_eq!(outcome, o);
        }
    }
}
