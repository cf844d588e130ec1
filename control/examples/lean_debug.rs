use walker_control::scenario::{Scenario, Session, Timing};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let ctl = std::env::args().nth(2).unwrap();
    let lean = std::env::args().nth(3).is_some();
    let mut s = Scenario::load(std::path::Path::new(&path)).unwrap();
    s.controller = ctl;
    s.lean.enabled = lean;
    let mut sess = Session::new(&s, Timing::Off).unwrap();
    let mut k = 0;
    loop {
        let out = sess.tick();
        if k % 20 == 0 {
            let x = sess.sim.state();
            let sched = &sess.controller.inner;
            let (tq, a) = sched.lean().map(|l| (l.torque(), l.angle())).unwrap_or((0.0, 0.0));
            let sigma = (sess.nominal().mass_matrix(&x.q) * x.dq)[4];
            println!("t {:.3} q5 {:+.3} sigma {:+.2} torque {:+.2} lean {:+.3}", sess.sim.time(), x.q[4], sigma, tq, a);
        }
        k += 1;
        if let Some(o) = out { println!("{:?}", o); break; }
        if k > 3000 { break; }
    }
}
