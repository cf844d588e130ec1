//! `walker.Model`: the exact Lagrangian plant of thesis chapter 2 as numpy functions. Every
//! method takes one state (`(5,)` arrays) or `n` of them (`(n, 5)`) and computes in Rust; the
//! numbers are the Rust crate's own (`walker_physics::Model`), bit for bit.

use crate::arrays::{
    at, common_len, flat, map_rows, matrices_out, row_major, rows, scalars_out, vectors_out,
};
use crate::convert::toml_value;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use walker_sim::physics::feet::Feet;
use walker_sim::physics::kinematics::{Link, Point, Pose};
use walker_sim::physics::rnea::inverse_dynamics;
use walker_sim::physics::{Model as Plant, Params, State, Torques, Vec2};

/// The named points of `Model.position` / `velocity` / `jacobian`.
pub const POINTS: [(&str, Point); 11] = [
    ("stance_foot", Point::StanceFoot),
    ("stance_knee", Point::StanceKnee),
    ("hip", Point::Hip),
    ("swing_knee", Point::SwingKnee),
    ("swing_foot", Point::SwingFoot),
    ("torso_top", Point::TorsoTop),
    ("com_stance_femur", Point::Com(Link::StanceFemur)),
    ("com_swing_femur", Point::Com(Link::SwingFemur)),
    ("com_stance_tibia", Point::Com(Link::StanceTibia)),
    ("com_swing_tibia", Point::Com(Link::SwingTibia)),
    ("com_torso", Point::Com(Link::Torso)),
];

/// The five-link walker's plant: RABBIT (thesis Table 2.1) or another parameter set.
///
/// `Model()` is RABBIT; `Model("params.toml")` reads a parameter file (the layout of
/// `assets/params/rabbit.toml`); `Model({"torso": {...}, ...})` takes the same as a dict.
/// Coordinates (thesis Fig. 2.1, `docs/model.md`): `q = (q1, q2, q3, q4, q5)`, hips q1 (stance) and
/// q2 (swing) relative to the torso, knees q3, q4, torso angle q5 from the vertical; the
/// stance foot at the origin. Torques `u` act on q1..q4 (N m).
///
/// `Model("feet7")` (or `"rabbit-feet"`, or the file of any robot with feet) is a walker
/// with feet (book ch. 10): seven coordinates `coordinates`, six torques, the stance toe at
/// the origin, and a `phase=` (`"flat"` or `"roll"`) where the stance foot's contact matters;
/// `coriolis`, `inverse_dynamics` and `params` are the five-link model's only.
#[pyclass(module = "walker", name = "Model", frozen)]
pub struct Model {
    body: Body,
}

/// The model behind a `Model`.
enum Body {
    FiveLink(Box<Plant>),
    Feet(Box<Feet>),
}

impl Model {
    /// The five-link plant, or an error naming `what` for a walker with feet.
    fn plant(&self, what: &str) -> PyResult<&Plant> {
        match &self.body {
            Body::FiveLink(p) => Ok(p),
            Body::Feet(f) => Err(PyValueError::new_err(format!(
                "Model.{what} is the five-link model's; robot `{}` has feet (its dynamics: \
                 mass_matrix, gravity, forward_dynamics, ground_reaction, centre_of_pressure, \
                 impact; C q' is RobotTree.coriolis)",
                f.name
            ))),
        }
    }

    fn feet(&self) -> Option<&Feet> {
        match &self.body {
            Body::Feet(f) => Some(f),
            Body::FiveLink(_) => None,
        }
    }
}

/// `phase=` is for a walker with feet.
fn no_phase(phase: Option<&str>) -> PyResult<()> {
    match phase {
        None => Ok(()),
        Some(_) => Err(PyValueError::new_err(
            "phase: only a walker with feet has a stance foot's phase (Model(\"feet7\"))",
        )),
    }
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (params = None))]
    fn new(params: Option<&Bound<'_, PyAny>>) -> PyResult<Model> {
        let params = match params {
            None => Params::RABBIT,
            Some(p) if p.is_instance_of::<pyo3::types::PyDict>() => {
                let value = toml_value(p, "")?;
                let params = value
                    .try_into::<Params>()
                    .map_err(|e| PyValueError::new_err(format!("params: {}", e.message())))?;
                params
                    .validate()
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                params
            }
            Some(p) => {
                let path: std::path::PathBuf = p.extract().map_err(|_| {
                    PyTypeError::new_err(
                        "params: expected None (RABBIT), a path to a parameter file, or a dict",
                    )
                })?;
                if let Some(feet) = walker_sim::feet::footed(&path)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?
                {
                    return Ok(Model {
                        body: Body::Feet(Box::new(feet)),
                    });
                }
                walker_sim::physics::robot::load_params(Some(&path))
                    .map_err(|e| PyValueError::new_err(e.to_string()))?
            }
        };
        let plant = Plant::new(params).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Model {
            body: Body::FiveLink(Box::new(plant)),
        })
    }

    /// The coordinates' names: `q1 .. q5` (thesis Fig. 2.1), or a robot with feet's.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        match &self.body {
            Body::FiveLink(_) => (1..=5).map(|i| format!("q{i}")).collect(),
            Body::Feet(f) => f.tree.coordinates.clone(),
        }
    }

    /// The names `position`, `velocity` and `jacobian` take for this model (`POINTS` for
    /// the five-link model; `hip` and each toe and heel for a robot with feet).
    #[getter]
    fn points(&self) -> Vec<String> {
        match &self.body {
            Body::FiveLink(_) => POINTS.iter().map(|p| p.0.to_string()).collect(),
            Body::Feet(f) => crate::feet::points(f),
        }
    }

    /// The stance foot's centre of pressure and foot-rotation indicator (10.24), m from the
    /// stance toe (walking toward +x: between `-sole` and 0 for a flat foot to stay flat),
    /// under torques `u` and an optional torso push: `(2,)` or `(n, 2)`. Robots with feet.
    #[pyo3(signature = (q, dq, u, push = None, phase = "flat"))]
    fn centre_of_pressure<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        push: Option<&Bound<'py, PyAny>>,
        phase: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Some(f) = self.feet() else {
            return Err(PyValueError::new_err(
                "Model.centre_of_pressure is for a robot with feet (Model(\"feet7\")); a point \
                 foot's centre of pressure is the foot",
            ));
        };
        crate::feet::each_motion(f, (q, dq, u, push), phase, |m| [m.cop, m.fri])
    }

    /// The parameters as a dict (the layout of a parameter file).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_python(py, &self.plant("params")?.params)
    }

    /// Total mass (kg).
    #[getter]
    fn total_mass(&self) -> f64 {
        match &self.body {
            Body::FiveLink(p) => p.total_mass(),
            Body::Feet(f) => f.tree.mass(),
        }
    }

    /// Mass-inertia matrix D(q), thesis (2.9): `(5, 5)`, or `(n, 5, 5)` for `(n, 5)` q.
    fn mass_matrix<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            return crate::feet::mass_matrix(f, q);
        }
        let plant = self.plant("mass_matrix")?;
        let py = q.py();
        let q = rows::<5>("q", q)?;
        let out = map_rows::<25>(py, q.len(), |i| row_major(&plant.mass_matrix(&q.rows[i])));
        Ok(matrices_out(py, out, (5, 5), q.batched))
    }

    /// Coriolis-centrifugal matrix C(q, q'), thesis (2.11): `(5, 5)` or `(n, 5, 5)`.
    fn coriolis<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let plant = self.plant("coriolis")?;
        let py = q.py();
        let (q, dq) = (rows::<5>("q", q)?, rows::<5>("dq", dq)?);
        let (n, batched) = common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
        let out = map_rows::<25>(py, n, |i| row_major(&plant.coriolis(at(&q, i), at(&dq, i))));
        Ok(matrices_out(py, out, (5, 5), batched))
    }

    /// Gravity vector G(q), thesis (2.10): `(5,)` or `(n, 5)`.
    fn gravity<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            return crate::feet::of_q(q, "q", |q| f.tree.gravity(q));
        }
        let plant = self.plant("gravity")?;
        let py = q.py();
        let q = rows::<5>("q", q)?;
        let out = map_rows::<5>(py, q.len(), |i| flat(&plant.gravity(&q.rows[i])));
        Ok(vectors_out(py, out, 5, q.batched))
    }

    /// Viscous joint friction F q' on q1..q4 (N m; 0 on q5).
    fn friction<'py>(&self, dq: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            return crate::feet::of_q(dq, "dq", |dq| f.tree.friction.component_mul(dq));
        }
        let plant = self.plant("friction")?;
        let py = dq.py();
        let dq = rows::<5>("dq", dq)?;
        let out = map_rows::<5>(py, dq.len(), |i| flat(&plant.friction(&dq.rows[i])));
        Ok(vectors_out(py, out, 5, dq.batched))
    }

    /// Accelerations q'' of the stance phase, thesis (2.12):
    /// `D q'' + C q' + G + F q' = B u + J_torso^T push`, with `push` an optional force (N,
    /// `(2,)` or `(n, 2)`, world x forward and y up) on the torso's centre of mass. A robot
    /// with feet takes `phase` (`"flat"`, the default: `q_N'' = 0`, book (10.3); `"roll"`:
    /// (10.1)).
    #[pyo3(signature = (q, dq, u, push = None, phase = None))]
    fn forward_dynamics<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        push: Option<&Bound<'py, PyAny>>,
        phase: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            let phase = phase.unwrap_or("flat");
            return crate::feet::each_motion::<7>(f, (q, dq, u, push), phase, |m| {
                std::array::from_fn(|k| m.ddq[k])
            });
        }
        no_phase(phase)?;
        let plant = self.plant("forward_dynamics")?;
        let py = q.py();
        let args = Driven::read(q, dq, u, push)?;
        let (n, batched) = (args.n, args.batched);
        let out = map_rows::<5>(py, n, |i| {
            let (x, u, f) = args.at(i);
            flat(&plant.forward_dynamics(&x, u, f.as_ref()))
        });
        Ok(vectors_out(py, out, 5, batched))
    }

    /// Inverse dynamics by Newton–Euler recursion over the links (an oracle independent of
    /// the Lagrangian terms): the generalised forces `D q'' + C q' + G` (no friction) that
    /// produce `ddq` at `(q, dq)` with the stance foot pinned. `(5,)` or `(n, 5)`.
    fn inverse_dynamics<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        ddq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = &self.plant("inverse_dynamics")?.params;
        let py = q.py();
        let (q, dq, ddq) = (
            rows::<5>("q", q)?,
            rows::<5>("dq", dq)?,
            rows::<5>("ddq", ddq)?,
        );
        let (n, batched) = common_len(&[
            ("q", q.len(), q.batched),
            ("dq", dq.len(), dq.batched),
            ("ddq", ddq.len(), ddq.batched),
        ])?;
        let out = map_rows::<5>(py, n, |i| {
            flat(&inverse_dynamics(p, at(&q, i), at(&dq, i), at(&ddq, i)))
        });
        Ok(vectors_out(py, out, 5, batched))
    }

    /// The impact of the swing foot with the ground, thesis (2.18)–(2.20): returns
    /// `(q_plus, dq_plus, impulse)`, the post-impact state relabelled (the old swing leg is
    /// the new stance leg) and the impulse F2 on the landing foot (N s, tangential and
    /// normal). Shapes `(5,), (5,), (2,)` or `(n, 5), (n, 5), (n, 2)`.
    fn impact<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        if let Some(f) = self.feet() {
            return crate::feet::impact(f, q, dq);
        }
        let plant = self.plant("impact")?;
        let py = q.py();
        let (q, dq) = (rows::<5>("q", q)?, rows::<5>("dq", dq)?);
        let (n, batched) = common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
        let out = map_rows::<12>(py, n, |i| {
            let imp = plant.impact(&State::new(*at(&q, i), *at(&dq, i)));
            let mut row = [0.0; 12];
            row[..5].copy_from_slice(imp.post.q.as_slice());
            row[5..10].copy_from_slice(imp.post.dq.as_slice());
            row[10] = imp.impulse.tangential;
            row[11] = imp.impulse.normal;
            row
        });
        let split = |lo: usize, hi: usize| -> Vec<f64> {
            out.chunks_exact(12)
                .flat_map(|r| r[lo..hi].to_vec())
                .collect()
        };
        Ok((
            vectors_out(py, split(0, 5), 5, batched),
            vectors_out(py, split(5, 10), 5, batched),
            vectors_out(py, split(10, 12), 2, batched),
        ))
    }

    /// Accelerations of the flight phase, book (3.85): `(ddq, com_acceleration)`, `(5,), (2,)`
    /// or `(n, 5), (n, 2)`. A flight state is the pinned model's angles `q` and rates `dq`
    /// about leg end 1 (the leg that took off) and the world position `com` and velocity
    /// `com_velocity` of the centre of mass (m, m/s). The centre of mass is ballistic,
    /// `(0, -g)`; `A(q) q'' + C_A q' + F q' = B u` moves the angles about it.
    fn flight_acceleration<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        com: &Bound<'py, PyAny>,
        com_velocity: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let plant = self.plant("flight_acceleration")?;
        crate::running::flight_acceleration(plant, (q, dq, com, com_velocity), u)
    }

    /// The landing impact of leg end 2 at the end of a flight, book (3.95)–(3.98): rigid,
    /// inelastic, the landing point at rest after it. A dict of arrays: `dq` the post-impact
    /// rates in the pre-impact labels, `com_velocity` the post-impact centre-of-mass velocity,
    /// `impulse` the ground's impulse on leg end 2 (N s; tangential, normal), `point` the
    /// landing point and `other_leg_end` leg end 1 (m, world), `q_plus` and `dq_plus` the
    /// stance state after relabelling (the landing leg is the stance leg). One state or `n`.
    fn landing<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        com: &Bound<'py, PyAny>,
        com_velocity: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let plant = self.plant("landing")?;
        crate::running::landing(plant, (q, dq, com, com_velocity))
    }

    /// The angular momentum about the centre of mass `σ_cm` (kg m²/s, counter-clockwise), of
    /// the angles and rates alone: a float, or `(n,)`. Constant in flight (book 9.18).
    fn centroidal_momentum<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let plant = self.plant("centroidal_momentum")?;
        crate::running::centroidal_momentum(plant, q, dq)
    }

    /// The stance foot's ground reaction (N; tangential, normal) under torques `u` and an
    /// optional torso push, from the extended model with the foot pinned (thesis 2.14–2.16).
    /// A robot with feet takes `phase` (default `"flat"`); its reaction is the ground's on
    /// the stance foot, `m (p''_cm + g)` less the push.
    #[pyo3(signature = (q, dq, u, push = None, phase = None))]
    fn ground_reaction<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        push: Option<&Bound<'py, PyAny>>,
        phase: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            let phase = phase.unwrap_or("flat");
            return crate::feet::each_motion(f, (q, dq, u, push), phase, |m| {
                [m.force.x, m.force.y]
            });
        }
        no_phase(phase)?;
        let plant = self.plant("ground_reaction")?;
        let py = q.py();
        let args = Driven::read(q, dq, u, push)?;
        let (n, batched) = (args.n, args.batched);
        let out = map_rows::<2>(py, n, |i| {
            let (x, u, f) = args.at(i);
            let r = plant.ground_reaction(&x, u, f.as_ref());
            [r.tangential, r.normal]
        });
        Ok(vectors_out(py, out, 2, batched))
    }

    /// Position (m) of a named point (`Model.POINTS`), stance foot at the origin.
    fn position<'py>(&self, point: &str, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            let name = feet_point(f, point)?;
            return feet_rows::<2>(q, |q| flat(&crate::feet::point(f, name, q).expect("named")));
        }
        let w = self.plant("position")?.geometry.weights(named(point)?);
        let py = q.py();
        let q = rows::<5>("q", q)?;
        let out = map_rows::<2>(py, q.len(), |i| flat(&Pose::new(&q.rows[i]).position(&w)));
        Ok(vectors_out(py, out, 2, q.batched))
    }

    /// Velocity (m/s) of a named point.
    fn velocity<'py>(
        &self,
        point: &str,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = q.py();
        if let Some(f) = self.feet() {
            let name = feet_point(f, point)?;
            let (q, dq) = (rows::<7>("q", q)?, rows::<7>("dq", dq)?);
            let (n, batched) =
                common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
            let out = map_rows::<2>(py, n, |i| {
                let (q, dq) = (dvec(at(&q, i)), dvec(at(&dq, i)));
                let v = crate::feet::jacobian(f, name, &q).expect("named") * dq;
                [v[0], v[1]]
            });
            return Ok(vectors_out(py, out, 2, batched));
        }
        let w = self.plant("velocity")?.geometry.weights(named(point)?);
        let (q, dq) = (rows::<5>("q", q)?, rows::<5>("dq", dq)?);
        let (n, batched) = common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
        let out = map_rows::<2>(py, n, |i| {
            flat(&Pose::new(at(&q, i)).velocity(&w, at(&dq, i)))
        });
        Ok(vectors_out(py, out, 2, batched))
    }

    /// Jacobian d(position)/dq of a named point: `(2, 5)` or `(n, 2, 5)`.
    fn jacobian<'py>(&self, point: &str, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.feet() {
            let name = feet_point(f, point)?;
            let py = q.py();
            let q = rows::<7>("q", q)?;
            let out = map_rows::<14>(py, q.len(), |i| {
                let j = crate::feet::jacobian(f, name, &dvec(&q.rows[i])).expect("named");
                std::array::from_fn(|k| j[(k / 7, k % 7)])
            });
            return Ok(matrices_out(py, out, (2, 7), q.batched));
        }
        let w = self.plant("jacobian")?.geometry.weights(named(point)?);
        let py = q.py();
        let q = rows::<5>("q", q)?;
        let out = map_rows::<10>(py, q.len(), |i| {
            row_major(&Pose::new(&q.rows[i]).jacobian(&w))
        });
        Ok(matrices_out(py, out, (2, 5), q.batched))
    }

    /// Kinetic energy (J), `q'^T D(q) q' / 2`: a float, or `(n,)`.
    fn kinetic_energy<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = q.py();
        if let Some(f) = self.feet() {
            let (q, dq) = (rows::<7>("q", q)?, rows::<7>("dq", dq)?);
            let (n, batched) =
                common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
            let out = map_rows::<1>(py, n, |i| {
                let (q, dq) = (dvec(at(&q, i)), dvec(at(&dq, i)));
                [0.5 * dq.dot(&(f.tree.mass_matrix(&q) * &dq))]
            });
            return scalars_out(py, out, batched);
        }
        let plant = self.plant("kinetic_energy")?;
        let (q, dq) = (rows::<5>("q", q)?, rows::<5>("dq", dq)?);
        let (n, batched) = common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
        let out = map_rows::<1>(py, n, |i| {
            [plant.kinetic_energy(&State::new(*at(&q, i), *at(&dq, i)))]
        });
        scalars_out(py, out, batched)
    }

    /// Potential energy (J), the stance foot at height 0: a float, or `(n,)`.
    fn potential_energy<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let py = q.py();
        if let Some(f) = self.feet() {
            let q = rows::<7>("q", q)?;
            let (m, g) = (f.tree.mass(), f.tree.gravity_acceleration());
            let out = map_rows::<1>(py, q.len(), |i| {
                [m * g * f.tree.centre_of_mass(&dvec(&q.rows[i])).y]
            });
            return scalars_out(py, out, q.batched);
        }
        let plant = self.plant("potential_energy")?;
        let q = rows::<5>("q", q)?;
        let out = map_rows::<1>(py, q.len(), |i| [plant.potential_energy(&q.rows[i])]);
        scalars_out(py, out, q.batched)
    }

    /// The names `position`, `velocity` and `jacobian` take.
    #[classattr]
    #[allow(non_snake_case)]
    fn POINTS() -> Vec<&'static str> {
        POINTS.iter().map(|p| p.0).collect()
    }

    fn __repr__(&self) -> String {
        match &self.body {
            Body::FiveLink(p) => format!("walker.Model(total_mass={} kg)", p.total_mass()),
            Body::Feet(f) => format!(
                "walker.Model(\"{}\", total_mass={} kg, with feet)",
                f.name,
                f.tree.mass()
            ),
        }
    }
}

/// The five-link walker's driven arguments.
type Driven = crate::arrays::Driven<5, 4>;

/// Row `i` of the five-link walker's driven arguments as a state, torques and push.
trait FiveLinkRow {
    fn at(&self, i: usize) -> (State, &Torques, Option<Vec2>);
}

impl FiveLinkRow for Driven {
    fn at(&self, i: usize) -> (State, &Torques, Option<Vec2>) {
        (
            State::new(*at(&self.q, i), *at(&self.dq, i)),
            at(&self.u, i),
            self.push_at(i),
        )
    }
}

fn dvec<const N: usize>(v: &nalgebra::SVector<f64, N>) -> nalgebra::DVector<f64> {
    nalgebra::DVector::from_column_slice(v.as_slice())
}

/// A point of a robot with feet by name, or an error listing them.
fn feet_point<'a>(f: &Feet, point: &'a str) -> PyResult<&'a str> {
    let names = crate::feet::points(f);
    if names.iter().any(|n| n == point) {
        Ok(point)
    } else {
        Err(PyValueError::new_err(format!(
            "point: unknown name {point:?} (known: {})",
            names.join(", ")
        )))
    }
}

/// A function of one `q` row of a robot with feet, `K` numbers a row.
fn feet_rows<'py, const K: usize>(
    q: &Bound<'py, PyAny>,
    f: impl Fn(&nalgebra::DVector<f64>) -> [f64; K] + Send + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let py = q.py();
    let q = rows::<7>("q", q)?;
    let out = map_rows::<K>(py, q.len(), |i| f(&dvec(&q.rows[i])));
    Ok(vectors_out(py, out, K, q.batched))
}

fn named(point: &str) -> PyResult<Point> {
    POINTS
        .iter()
        .find(|p| p.0 == point)
        .map(|p| p.1)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "point: unknown name {point:?} (known: {})",
                POINTS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
            ))
        })
}
