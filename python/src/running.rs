//! The running phases of the five-link model as numpy functions (`walker.Model`'s
//! `flight_acceleration`, `landing`, `centroidal_momentum`): the flight dynamics of book
//! (3.79)–(3.85) and the landing impact (3.95)–(3.98) of `walker_physics::running`, one flight
//! state or `n` of them. A flight state is the pinned model's angles and rates about leg end 1
//! (`q`, `dq`, `(5,)`) and the world centre of mass (`com`, `com_velocity`, `(2,)`).

use crate::arrays::{Rows, at, common_len, flat, map_rows, rows, vectors_out};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use walker_sim::physics::running::flight::FlightState;
use walker_sim::physics::{Model as Plant, Torques};

/// The arguments of flight states, each checked (its length agrees with the others' by
/// [`common_len`] of [`Flight::lens`]).
struct Flight {
    q: Rows<5>,
    dq: Rows<5>,
    com: Rows<2>,
    com_velocity: Rows<2>,
}

impl Flight {
    fn read(
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        com: &Bound<'_, PyAny>,
        com_velocity: &Bound<'_, PyAny>,
    ) -> PyResult<Flight> {
        Ok(Flight {
            q: rows::<5>("q", q)?,
            dq: rows::<5>("dq", dq)?,
            com: rows::<2>("com", com)?,
            com_velocity: rows::<2>("com_velocity", com_velocity)?,
        })
    }

    /// `(name, rows, batched)` of each argument, for [`common_len`].
    fn lens(&self) -> Vec<(&'static str, usize, bool)> {
        vec![
            ("q", self.q.len(), self.q.batched),
            ("dq", self.dq.len(), self.dq.batched),
            ("com", self.com.len(), self.com.batched),
            (
                "com_velocity",
                self.com_velocity.len(),
                self.com_velocity.batched,
            ),
        ]
    }

    fn at(&self, i: usize) -> FlightState {
        FlightState {
            q: *at(&self.q, i),
            dq: *at(&self.dq, i),
            com: *at(&self.com, i),
            com_velocity: *at(&self.com_velocity, i),
        }
    }
}

/// `Model.flight_acceleration`: `(ddq, com_acceleration)`, `(5,), (2,)` or `(n, 5), (n, 2)`.
pub fn flight_acceleration<'py>(
    plant: &Plant,
    (q, dq, com, com_velocity): (
        &Bound<'py, PyAny>,
        &Bound<'py, PyAny>,
        &Bound<'py, PyAny>,
        &Bound<'py, PyAny>,
    ),
    u: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let py = q.py();
    let x = Flight::read(q, dq, com, com_velocity)?;
    let u = rows::<4>("u", u)?;
    let mut lens = x.lens();
    lens.push(("u", u.len(), u.batched));
    let (n, batched) = common_len(&lens)?;
    let out = map_rows::<7>(py, n, |i| {
        let u: &Torques = at(&u, i);
        let acc = plant.flight_acceleration(&x.at(i), u, None);
        let mut row = [0.0; 7];
        row[..5].copy_from_slice(acc.ddq.as_slice());
        row[5..].copy_from_slice(acc.com.as_slice());
        row
    });
    let split = split(&out, 7);
    Ok((
        vectors_out(py, split(0, 5), 5, batched),
        vectors_out(py, split(5, 7), 2, batched),
    ))
}

/// `Model.centroidal_momentum`: `σ_cm` (kg m²/s, counter-clockwise), a float or `(n,)`.
pub fn centroidal_momentum<'py>(
    plant: &Plant,
    q: &Bound<'py, PyAny>,
    dq: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = q.py();
    let (q, dq) = (rows::<5>("q", q)?, rows::<5>("dq", dq)?);
    let (n, batched) = common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
    let out = map_rows::<1>(py, n, |i| {
        // σ_cm depends on the angles and their rates only.
        let x = FlightState {
            q: *at(&q, i),
            dq: *at(&dq, i),
            com: Default::default(),
            com_velocity: Default::default(),
        };
        [plant.centroidal_momentum(&x)]
    });
    crate::arrays::scalars_out(py, out, batched)
}

/// The keys of `Model.landing`'s dict and their widths, in the order of a row.
const LANDING: [(&str, usize); 7] = [
    ("dq", 5),
    ("com_velocity", 2),
    ("impulse", 2),
    ("point", 2),
    ("other_leg_end", 2),
    ("q_plus", 5),
    ("dq_plus", 5),
];

/// `Model.landing`: a dict of arrays (`LANDING`), one row each or `n`.
pub fn landing<'py>(
    plant: &Plant,
    (q, dq, com, com_velocity): (
        &Bound<'py, PyAny>,
        &Bound<'py, PyAny>,
        &Bound<'py, PyAny>,
        &Bound<'py, PyAny>,
    ),
) -> PyResult<Bound<'py, PyDict>> {
    let py = q.py();
    let x = Flight::read(q, dq, com, com_velocity)?;
    let (n, batched) = common_len(&x.lens())?;
    const K: usize = 23;
    let out = map_rows::<K>(py, n, |i| {
        let pre = x.at(i);
        let l = plant.landing(&pre);
        let com_velocity = pre.com_velocity + l.impulse.as_vector() / plant.total_mass();
        let parts: [&[f64]; 7] = [
            l.rates_before_relabel.as_slice(),
            &flat(&com_velocity),
            &[l.impulse.tangential, l.impulse.normal],
            l.point.as_slice(),
            l.other_leg_end.as_slice(),
            l.post.q.as_slice(),
            l.post.dq.as_slice(),
        ];
        let mut row = [0.0; K];
        let mut k = 0;
        for p in parts {
            row[k..k + p.len()].copy_from_slice(p);
            k += p.len();
        }
        row
    });
    let split = split(&out, K);
    let dict = PyDict::new(py);
    let mut lo = 0;
    for (name, width) in LANDING {
        dict.set_item(name, vectors_out(py, split(lo, lo + width), width, batched))?;
        lo += width;
    }
    Ok(dict)
}

/// Columns `lo..hi` of rows of `k` numbers, row after row.
fn split(out: &[f64], k: usize) -> impl Fn(usize, usize) -> Vec<f64> + '_ {
    move |lo, hi| {
        out.chunks_exact(k)
            .flat_map(|r| r[lo..hi].to_vec())
            .collect()
    }
}
