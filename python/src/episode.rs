//! `walker.Episode`: a scenario stepped from Python, the motors driven by its controller, by
//! it plus a residual, or by torques given directly. The engine of `walker.envs` (Gymnasium);
//! it is the same `Session` that `walker simulate` runs, so a zero residual is the controller's
//! own run, bit for bit.

use crate::arrays::rows;
use crate::scenario::{Scenario, leg_number, scenario_arg};
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use walker_sim::control::gait::phase;
use walker_sim::control::scenario::{Change, MOTOR_LIMITS, Session, Timing};
use walker_sim::physics::kinematics::{Point, Pose};
use walker_sim::physics::{Outcome, Torques};

/// Length of [`Episode::observation`].
pub const OBSERVATION_LEN: usize = 14;

/// A run stepped tick by tick (1 kHz).
///
/// `drive` is `"controller"` (the scenario's controller alone), `"residual"` (its torques plus
/// the action) or `"direct"` (the action alone); actions are clipped to the motor limits
/// `MOTOR_LIMITS` (N m).
#[pyclass(module = "walker", name = "Episode", unsendable)]
pub struct Episode {
    session: Session,
    drive: Mode,
    /// The action in force (logged as an event when it changes).
    action: [f64; 4],
    outcome: Option<Outcome>,
}

/// What an episode's actions are.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Ignored: the scenario's controller drives.
    Controller,
    /// Added to the controller's torques.
    Residual,
    /// The torques themselves.
    Direct,
}

impl Mode {
    /// The event that sets `action` (none for the controller).
    fn change(self, action: [f64; 4]) -> Option<Change> {
        match self {
            Mode::Controller => None,
            Mode::Residual => Some(Change::Residual(action)),
            Mode::Direct => Some(Change::Torques(action)),
        }
    }
}

#[pymethods]
impl Episode {
    #[new]
    #[pyo3(signature = (scenario = None, drive = "controller"))]
    fn new(scenario: Option<&Bound<'_, PyAny>>, drive: &str) -> PyResult<Episode> {
        let spec = scenario_arg(scenario)?;
        let drive = match drive {
            "controller" => Mode::Controller,
            "residual" => Mode::Residual,
            "direct" => Mode::Direct,
            other => {
                return Err(PyValueError::new_err(format!(
                    "drive: unknown {other:?} (controller, residual, direct)"
                )));
            }
        };
        let mut session = Session::new(&spec, Timing::Latest)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        // The drive from the first tick, in the recording too.
        if let Some(change) = drive.change([0.0; 4]) {
            session.apply(change).map_err(PyValueError::new_err)?;
        }
        Ok(Episode {
            session,
            drive,
            action: [0.0; 4],
            outcome: None,
        })
    }

    /// Advances `ticks` control periods (1 ms each) holding `action` (4 torques, N m; ignored
    /// with `drive="controller"`), or fewer if the run ends. Returns the ticks taken.
    #[pyo3(signature = (action = None, ticks = 1))]
    fn step(&mut self, action: Option<&Bound<'_, PyAny>>, ticks: usize) -> PyResult<usize> {
        if ticks > 1_000_000 {
            return Err(PyValueError::new_err(format!(
                "ticks: {ticks} is more than 1000 s at once"
            )));
        }
        let u = match action {
            None => Torques::zeros(),
            Some(a) => {
                let r = rows::<4>("action", a)?;
                if r.batched {
                    return Err(PyValueError::new_err(
                        "action: expected shape (4,), one torque per joint",
                    ));
                }
                r.rows[0]
            }
        };
        let action = [u[0], u[1], u[2], u[3]];
        if action != self.action
            && self.outcome.is_none()
            && let Some(change) = self.drive.change(action)
        {
            self.session.apply(change).map_err(PyValueError::new_err)?;
            self.action = action;
        }
        let mut taken = 0;
        while taken < ticks && self.outcome.is_none() {
            self.outcome = self.session.tick();
            taken += 1;
        }
        Ok(taken)
    }

    /// The episode so far as a scenario (its actions as `residual` or `torques` events) that
    /// `walker simulate`, `walker headless` and `walker.render` replay bit for bit.
    fn recording(&self) -> Scenario {
        Scenario {
            spec: self.session.recording(),
        }
    }

    /// The walker now as a `height x width x 3` uint8 RGB frame (the window's scene, drawn
    /// in this process; `walker.render` of the recording at this time gives the same pixels).
    #[pyo3(signature = (width = 640, height = 480))]
    fn render<'py>(&self, py: Python<'py>, width: u32, height: u32) -> PyResult<Bound<'py, PyAny>> {
        crate::render::session_frame(py, &self.session, width, height)
    }

    /// `(q (5), dq (5), s, stance leg (1 or 2), push (2))`: the state, the phase s of the
    /// followed gait (0 at the step's start, 1 at its designed end; thesis 3.2), the stance
    /// leg, and the push on the torso during the last tick (N).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let sim = &self.session.sim;
        let x = sim.state();
        let gait = self.session.controller.inner.following();
        let s = (phase(&x.q) - gait.theta_plus) / (gait.theta_minus - gait.theta_plus);
        let push = sim
            .trajectory
            .samples
            .last()
            .map_or([0.0, 0.0], |p| [p.push.x, p.push.y]);
        let mut obs = Vec::with_capacity(OBSERVATION_LEN);
        obs.extend_from_slice(x.q.as_slice());
        obs.extend_from_slice(x.dq.as_slice());
        obs.push(s);
        obs.push(f64::from(leg_number(sim.stance_leg())));
        obs.extend_from_slice(&push);
        obs.into_pyarray(py).into_any()
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.session.sim.time()
    }

    /// Steps completed.
    #[getter]
    fn steps(&self) -> usize {
        self.session.sim.step()
    }

    /// World x of the hip (m): the stance foot's x plus the hip's offset from it.
    #[getter]
    fn hip_x(&self) -> f64 {
        let sim = &self.session.sim;
        let w = sim.plant.geometry.weights(Point::Hip);
        sim.stance_foot_x() + Pose::new(&sim.state().q).position(&w).x
    }

    /// The torques applied in the last tick (N m).
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let u = self
            .session
            .sim
            .trajectory
            .samples
            .last()
            .map_or([0.0; 4], |s| [s.u[0], s.u[1], s.u[2], s.u[3]]);
        u.to_vec().into_pyarray(py).into_any()
    }

    /// `None` while running, then `"walked"` or `"fell"`.
    #[getter]
    fn outcome(&self) -> Option<&'static str> {
        self.outcome
            .map(|o| if o.walked() { "walked" } else { "fell" })
    }

    /// Why it fell (`"scuff"`, `"slip"`, ...), or `None`.
    #[getter]
    fn fall_reason(&self) -> Option<&'static str> {
        match self.outcome {
            Some(Outcome::Fell { reason, .. }) => Some(reason.as_str()),
            _ => None,
        }
    }

    /// The step and time of the fall, or `None`.
    #[getter]
    fn fall(&self) -> Option<(usize, f64)> {
        match self.outcome {
            Some(Outcome::Fell { step, time, .. }) => Some((step, time)),
            _ => None,
        }
    }

    /// The motor limits actions are clipped to (N m): hips, then knees.
    #[classattr]
    #[allow(non_snake_case)]
    fn MOTOR_LIMITS() -> [f64; 4] {
        MOTOR_LIMITS
    }
}
