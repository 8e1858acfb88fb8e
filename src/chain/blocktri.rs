//! Block-tridiagonal linear systems with 3 x 3 blocks, solved in O(n) by block Gaussian elimination
//! without pivoting (the block Thomas algorithm), for the linearly implicit chain integrator
//! ([`super::rosenbrock`]).
//!
//! The chain's Newton-type matrix, reduced to the point positions, is M / tau^2 - K (masses M, the
//! stiffness matrix K = dF/dq of the links and of gravity): block tridiagonal because each link couples
//! only its two neighbouring points, and symmetric positive definite for any tau below ~1 / sqrt(2 K / r^3)
//! (several hundred seconds in low orbit), because the links' stiffness matrices are positive semi-definite
//! (taut: (T/d) (I - e e^T) + (c/l) e e^T; slack: 0) and the masses dominate the destabilizing gravity
//! gradient. Block elimination without pivoting is stable on such matrices (Golub & Van Loan, Matrix
//! Computations, 4th ed., sec. 4.5.4: block tridiagonal systems), so no pivoting is done; a pivot block that
//! cannot be inverted is reported as an error instead.
//!
//! Why not faer or diffsol: a general sparse LU (faer, behind diffsol's implicit methods) first analyses
//! the pattern, orders it and builds its factor in compressed storage; here the structure is known, every
//! block is a dense 3 x 3 matrix on the stack (nalgebra `Matrix3`), and the elimination runs as one pass
//! down the chain and one back, with no index arithmetic and no allocation after [`BlockTridiagonal::new`]
//! (measured in `validation/CHAIN.md`, "Speed: the linearly implicit method").

use nalgebra::{Matrix3, Vector3};

/// A block-tridiagonal matrix of `n` x `n` blocks of size 3 x 3 and its factorization in place.
///
/// Fill `diag`, `upper` and `lower`, call [`Self::factor`], then [`Self::solve`] any number of right-hand
/// sides. Factoring overwrites the factors, not the blocks, so the matrix can be changed and factored
/// again.
#[derive(Debug, Clone)]
pub struct BlockTridiagonal {
    /// Diagonal blocks A_kk, k = 0..n.
    pub diag: Vec<Matrix3<f64>>,
    /// Super-diagonal blocks A_{k,k+1}, k = 0..n-1.
    pub upper: Vec<Matrix3<f64>>,
    /// Sub-diagonal blocks A_{k+1,k}, k = 0..n-1.
    pub lower: Vec<Matrix3<f64>>,
    /// Inverses of the pivot blocks P_k = A_kk - L_k A_{k-1,k} of the elimination.
    inv_pivot: Vec<Matrix3<f64>>,
    /// Multipliers L_k = A_{k,k-1} P_{k-1}^{-1} (entry 0 unused).
    mult: Vec<Matrix3<f64>>,
}

/// A pivot block of the elimination was singular (or not finite): the block row where it happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SingularPivot(pub usize);

impl BlockTridiagonal {
    /// A zero matrix of `n` >= 1 block rows.
    pub fn new(n: usize) -> Self {
        assert!(
            n >= 1,
            "a block-tridiagonal matrix needs at least one block"
        );
        let z = Matrix3::zeros();
        Self {
            diag: vec![z; n],
            upper: vec![z; n - 1],
            lower: vec![z; n - 1],
            inv_pivot: vec![z; n],
            mult: vec![z; n],
        }
    }

    /// Number of block rows.
    pub fn n(&self) -> usize {
        self.diag.len()
    }

    /// Factor the matrix (block LU without pivoting): O(n) 3 x 3 inversions and products.
    pub fn factor(&mut self) -> Result<(), SingularPivot> {
        let n = self.n();
        let mut p = self.diag[0];
        for k in 0..n {
            if k > 0 {
                let l = self.lower[k - 1] * self.inv_pivot[k - 1];
                p = self.diag[k] - l * self.upper[k - 1];
                self.mult[k] = l;
            }
            let inv = invert(&p).ok_or(SingularPivot(k))?;
            self.inv_pivot[k] = inv;
        }
        Ok(())
    }

    /// Solve A x = b in place (`b`: 3 n values, block k in `b[3k..3k+3]`) with the last factorization.
    pub fn solve(&self, b: &mut [f64]) {
        self.solve_from(b, get3);
    }

    /// Solve A x = b with the last factorization, the right-hand side's block k given by `rhs(x, k)`
    /// (called once per block, in order k = 0, 1, ..., n - 1, before block k of `x` is written; `x` is
    /// passed back so that `rhs` may read it, as [`Self::solve`] does), the solution written to `x` (3 n
    /// values). The same operations in the same order as [`Self::solve`] on the assembled b, so the
    /// same result bit for bit: a caller that forms b from other vectors saves the pass that stores it.
    pub fn solve_from<R>(&self, x: &mut [f64], mut rhs: R)
    where
        R: FnMut(&[f64], usize) -> Vector3<f64>,
    {
        let n = self.n();
        assert_eq!(x.len(), 3 * n, "a block-tridiagonal solve needs 3 n values");
        // forward: z_k = b_k - L_k z_{k-1}
        let mut prev = rhs(x, 0);
        put3(x, 0, prev);
        for k in 1..n {
            let z = rhs(x, k) - self.mult[k] * prev;
            put3(x, k, z);
            prev = z;
        }
        // back: x_k = P_k^{-1} (z_k - A_{k,k+1} x_{k+1})
        let mut next = self.inv_pivot[n - 1] * get3(x, n - 1);
        put3(x, n - 1, next);
        for k in (0..n - 1).rev() {
            let v = self.inv_pivot[k] * (get3(x, k) - self.upper[k] * next);
            put3(x, k, v);
            next = v;
        }
    }

    /// y = A x for the blocks as stored (not the factors), for checks: `x` and `y` of 3 n values.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n();
        let get = |k: usize| Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
        for k in 0..n {
            let mut v = self.diag[k] * get(k);
            if k > 0 {
                v += self.lower[k - 1] * get(k - 1);
            }
            if k + 1 < n {
                v += self.upper[k] * get(k + 1);
            }
            y[3 * k..3 * k + 3].copy_from_slice(v.as_slice());
        }
    }
}

/// Block k (values 3k..3k+3) of `b`.
#[inline(always)]
fn get3(b: &[f64], k: usize) -> Vector3<f64> {
    Vector3::new(b[3 * k], b[3 * k + 1], b[3 * k + 2])
}

/// Write block k (values 3k..3k+3) of `b`.
#[inline(always)]
fn put3(b: &mut [f64], k: usize, v: Vector3<f64>) {
    b[3 * k] = v.x;
    b[3 * k + 1] = v.y;
    b[3 * k + 2] = v.z;
}

/// Inverse of a 3 x 3 matrix by its adjugate, None if the determinant is zero or not finite, or so small
/// against the matrix's scale (1e-14 of the product of its column norms) that the inverse is meaningless.
fn invert(a: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let c0 = a.column(1).cross(&a.column(2));
    let c1 = a.column(2).cross(&a.column(0));
    let c2 = a.column(0).cross(&a.column(1));
    let det = a.column(0).dot(&c0);
    let scale = a.column(0).norm() * a.column(1).norm() * a.column(2).norm();
    if !(det.is_finite() && det.abs() > 1e-14 * scale) {
        return None;
    }
    // rows of the inverse are the cross products over the determinant
    let r = 1.0 / det;
    Some(Matrix3::from_rows(&[
        (c0 * r).transpose(),
        (c1 * r).transpose(),
        (c2 * r).transpose(),
    ]))
}
