//! [`Tree`] at a size known when compiling: the same formulation (see [`super`]) on
//! stack-allocated matrices, for the loops that call the forward dynamics millions of times
//! (a batch from Python's `RobotTree.forward_dynamics`, `walker bench`; the simulators of
//! RABBIT and of walking with feet do not use it yet). The generic [`Tree`]
//! allocates each of its matrices on the heap; this one allocates nothing, fuses `D_θ`,
//! `C θ'` and `G_θ` into one pass over the link pairs (`M` is Hermitian, so each pair once),
//! and factors `D` by a fixed-size Cholesky.

use super::Tree;
use nalgebra::{Complex, SMatrix, SVector};

/// A robot's stance dynamics with `N` coordinates (as many as it has links).
#[derive(Debug, Clone, PartialEq)]
pub struct FixedTree<const N: usize> {
    angle_map: SMatrix<f64, N, N>,
    offset: f64,
    mass_moments: SMatrix<Complex<f64>, N, N>,
    first_moments: SVector<Complex<f64>, N>,
    inertia: SVector<f64, N>,
    friction: SVector<f64, N>,
    gravity: f64,
}

impl<const N: usize> FixedTree<N> {
    /// `tree` at its size; `None` if it has not `N` coordinates.
    pub fn new(tree: &Tree) -> Option<FixedTree<N>> {
        if tree.dof() != N || tree.angle_map.nrows() != N {
            return None;
        }
        Some(FixedTree {
            angle_map: SMatrix::from_fn(|r, c| tree.angle_map[(r, c)]),
            offset: tree.offset,
            mass_moments: SMatrix::from_fn(|r, c| tree.mass_moments[(r, c)]),
            first_moments: SVector::from_fn(|k, _| tree.first_moments[k]),
            inertia: SVector::from_fn(|k, _| tree.inertia[k]),
            friction: SVector::from_fn(|k, _| tree.friction[k]),
            gravity: tree.gravity,
        })
    }

    /// `D(q)` and `C(q, q') q' + G(q) + F q'`.
    pub fn terms(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        let th = self.angle_map * q;
        let dth = self.angle_map * dq;
        let e: [Complex<f64>; N] =
            std::array::from_fn(|k| Complex::from_polar(1.0, th[k] + self.offset));
        let mut d_th = SMatrix::<f64, N, N>::zeros();
        let mut h_th = SVector::<f64, N>::zeros();
        for j in 0..N {
            d_th[(j, j)] = self.mass_moments[(j, j)].re + self.inertia[j];
            for k in j + 1..N {
                // M_kj e_k conj(e_j) is the conjugate of z: the same real part, the
                // opposite imaginary one.
                let z = self.mass_moments[(j, k)] * e[j] * e[k].conj();
                d_th[(j, k)] = z.re;
                d_th[(k, j)] = z.re;
                h_th[j] += z.im * dth[k] * dth[k];
                h_th[k] -= z.im * dth[j] * dth[j];
            }
            h_th[j] += self.gravity * (self.first_moments[j] * e[j]).re;
        }
        let d = self.angle_map.transpose() * d_th * self.angle_map;
        let d = (d + d.transpose()) * 0.5;
        let h = self.angle_map.transpose() * h_th + self.friction.component_mul(dq);
        (d, h)
    }

    /// `q'' = D⁻¹ (τ − C q' − G − F q')` for the generalised forces `τ` (`B u`: the actuated
    /// joints' torques in their coordinates, zero elsewhere); `None` if D is not positive
    /// definite.
    pub fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        let (d, h) = self.terms(q, dq);
        Some(d.cholesky()?.solve(&(tau - h)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;
    use crate::robot::testing::Numbers;
    use nalgebra::DVector;

    fn check<const N: usize>(name: &str, pinned: &str) {
        let robot = Robot::load(&crate::robot::find(name)).unwrap();
        compare::<N>(&Tree::new(&robot, pinned).unwrap(), name);
    }

    fn compare<const N: usize>(tree: &Tree, name: &str) {
        let pinned = &tree.pinned;
        let fixed = FixedTree::<N>::new(tree).unwrap();
        let mut rng = Numbers(N as u64 * 7 + 1);
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let q = rng.vector(N, 3.0);
            let dq = rng.vector(N, 4.0);
            let u = rng.vector(tree.input.ncols(), 50.0);
            let generic = tree.forward_dynamics(&q, &dq, &u).unwrap();
            let tau = &tree.input * &u;
            let ours = fixed
                .forward_dynamics(
                    &SVector::from_column_slice(q.as_slice()),
                    &SVector::from_column_slice(dq.as_slice()),
                    &SVector::from_column_slice(tau.as_slice()),
                )
                .unwrap();
            let diff = DVector::from_column_slice(ours.as_slice()) - &generic;
            worst = worst.max(diff.amax() / generic.amax().max(1.0));
        }
        println!("{name} pinned at {pinned}: {worst:e}");
        assert!(worst < 1e-12, "{name} pinned at {pinned}: {worst:e}");
    }

    /// The fixed-size path is the generic formulation: the same accelerations at 1000
    /// random states of each robot (relative to their size; `rabbit-feet`'s massless feet
    /// make D's condition number about 1e7).
    #[test]
    fn the_fixed_size_tree_is_the_generic_one() {
        check::<5>("rabbit", "foot-1");
        check::<7>("feet7", "toe-1");
        check::<7>("feet7", "heel-2");
        check::<7>("rabbit-feet", "toe-1");
        // Measured from the stance sole, as walking with feet measures it.
        let feet = crate::feet::Feet::load("feet7").unwrap();
        compare::<7>(&feet.tree, "feet7 (q_N)");
        assert!(
            FixedTree::<6>::new(
                &Tree::new(&Robot::load(&crate::robot::find("feet7")).unwrap(), "toe-1").unwrap()
            )
            .is_none()
        );
    }
}
