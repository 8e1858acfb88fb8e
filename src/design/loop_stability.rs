//! Stability of the sampled length loop (issue 15): the mechanism (29) on the first section, linearised
//! about a slowly varying nominal, under the law (23) sampled with a zero-order hold, a delay and a rate
//! from the difference of sampled lengths. `validation/CONTROL.md`, section 3.
//!
//! # The linear plant
//! Deviations from the nominal: released length dl, rate dV, and (with a far mass M) the distance d and
//! rate of the far end of the first section. The first section's tension changes by k_s (dd - dl),
//! k_s = c / l_rest its axial stiffness (N/m; c = EA, l_rest its rest length). The brake force changes by
//! du. Then
//!
//!   dl' = dV,  m_i dV' = k_s (dd - dl) - du,  dd' = dW,  M dW' = -k_s (dd - dl),
//!
//! and with a rigid far end (M = infinity) dd = 0 and only (dl, dV) remain.
//!
//! # The sampled loop
//! u_k = p_l dl_m,k + p_V dV_m,k with dl_m,k = dl(t_k) and dV_m,k the exact rate or the backward
//! difference (dl_k - dl_(k-N)) / (N T_s). u_k is applied from t_k + tau, tau = D T_s + theta T_s
//! (D integer, 0 <= theta < 1), and held. Over [t_k, t_(k+1)) the force is u_(k-D-1) until t_k + theta T_s
//! and u_(k-D) after, so
//!
//!   x_(k+1) = Phi x_k + Gamma_1 u_(k-D-1) + Gamma_0 u_(k-D),
//!   Phi = e^(A T_s), Gamma_0 = int_0^((1-theta) T_s) e^(A s) ds B, Gamma_1 = e^(A (1-theta) T_s) int_0^(theta T_s) e^(A s) ds B,
//!
//! with the past commands and lengths in the state. The loop is stable when the spectral radius of the
//! closed-loop matrix is below 1. As T_s -> 0 (exact rate, no delay) its eigenvalues tend to e^(s T_s),
//! s the poles of the continuous loop A + B K (u = K x).

use nalgebra::{Complex, DMatrix, DVector};

/// The linearised plant of the length loop: mechanism inertia, first-section stiffness, far mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopPlant {
    /// Inertia of the mechanism m_i, kg.
    pub m_i: f64,
    /// Axial stiffness of the first section k_s = c / l_rest, N/m.
    pub k_s: f64,
    /// Mass at the far end of the first section, kg (infinity: rigid far end).
    pub far_mass: f64,
}

/// How the controller measures the rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateMeasure {
    /// The true rate at the sample.
    Exact,
    /// The backward difference of the sampled lengths over `N` samples.
    Difference(usize),
}

/// The sampled controller of the linear loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledLaw {
    /// Gain p_l, N/m.
    pub p_l: f64,
    /// Gain p_V, N s/m.
    pub p_v: f64,
    /// Sampling period T_s, s (> 0).
    pub period: f64,
    /// Delay tau, s (>= 0).
    pub delay: f64,
    /// The rate measurement.
    pub rate: RateMeasure,
}

impl LoopPlant {
    fn rigid(&self) -> bool {
        self.far_mass.is_infinite()
    }

    /// The plant matrices (A, B) of the module documentation (state dl, dV[, dd, dW]).
    pub fn matrices(&self) -> (DMatrix<f64>, DVector<f64>) {
        let (m, k) = (self.m_i, self.k_s);
        if self.rigid() {
            let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k / m, 0.0]);
            let b = DVector::from_row_slice(&[0.0, -1.0 / m]);
            (a, b)
        } else {
            let mf = self.far_mass;
            #[rustfmt::skip]
            let a = DMatrix::from_row_slice(4, 4, &[
                0.0, 1.0, 0.0, 0.0,
                -k / m, 0.0, k / m, 0.0,
                0.0, 0.0, 0.0, 1.0,
                k / mf, 0.0, -k / mf, 0.0,
            ]);
            let b = DVector::from_row_slice(&[0.0, -1.0 / m, 0.0, 0.0]);
            (a, b)
        }
    }

    /// The poles of the continuous loop A + B K, u = K x, K = (p_l, p_V, 0, 0) (B holds the sign: the brake
    /// force decelerates the release), 1/s (complex).
    pub fn continuous_poles(&self, p_l: f64, p_v: f64) -> Vec<Complex<f64>> {
        let (a, b) = self.matrices();
        let mut kx = DMatrix::zeros(1, a.nrows());
        kx[(0, 0)] = p_l;
        kx[(0, 1)] = p_v;
        let acl = &a + &b * &kx;
        sorted(acl.complex_eigenvalues().iter().copied().collect())
    }
}

fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    v
}

/// (e^(A t), int_0^t e^(A s) ds B) from the exponential of the block matrix [[A, B], [0, 0]] t.
fn zoh(a: &DMatrix<f64>, b: &DVector<f64>, t: f64) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    m.view_mut((0, n), (n, 1)).copy_from(&(b * t));
    let e = m.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 1)).column(0).into_owned(),
    )
}

/// The closed-loop matrix of the sampled loop (module documentation), state
/// [x_k, u_(k-1), ..., u_(k-D-1), dl_(k-1), ..., dl_(k-N)].
pub fn closed_loop(plant: &LoopPlant, law: &SampledLaw) -> DMatrix<f64> {
    let (a, b) = plant.matrices();
    let nx = a.nrows();
    let ts = law.period;
    let ratio = law.delay / ts;
    // D and theta, robust to round-off at whole multiples
    let mut d = ratio.floor();
    if ratio - d > 1.0 - 1e-9 {
        d += 1.0;
    }
    let theta = (ratio - d).max(0.0);
    let d = d as usize;
    let (phi, _) = zoh(&a, &b, ts);
    let (e_rest, g_rest) = zoh(&a, &b, (1.0 - theta) * ts);
    let g0 = g_rest;
    let g1 = if theta > 0.0 {
        let (_, g_th) = zoh(&a, &b, theta * ts);
        &e_rest * g_th
    } else {
        DVector::zeros(nx)
    };
    let nu = d + 1;
    let nl = match law.rate {
        RateMeasure::Exact => 0,
        RateMeasure::Difference(n) => n.max(1),
    };
    let nz = nx + nu + nl;
    let iu = nx;
    let il = nx + nu;
    // the command u_k as a row over the state
    let mut k_row = DVector::zeros(nz);
    match law.rate {
        RateMeasure::Exact => {
            k_row[0] = law.p_l;
            k_row[1] = law.p_v;
        }
        RateMeasure::Difference(_) => {
            let c = law.p_v / (nl as f64 * ts);
            k_row[0] = law.p_l + c;
            k_row[il + nl - 1] -= c;
        }
    }
    let mut m = DMatrix::zeros(nz, nz);
    // x_(k+1) = Phi x_k + Gamma_0 u_(k-D) + Gamma_1 u_(k-D-1)
    m.view_mut((0, 0), (nx, nx)).copy_from(&phi);
    let add_u = |m: &mut DMatrix<f64>, lag: usize, g: &DVector<f64>| {
        // lag 0: u_k (a row of the state); lag j >= 1: u_(k-j) at state index iu + j - 1
        for r in 0..nx {
            if lag == 0 {
                for c in 0..nz {
                    m[(r, c)] += g[r] * k_row[c];
                }
            } else {
                m[(r, iu + lag - 1)] += g[r];
            }
        }
    };
    add_u(&mut m, d, &g0);
    add_u(&mut m, d + 1, &g1);
    // the command buffer: new u_(k) at iu, shift the others
    for c in 0..nz {
        m[(iu, c)] = k_row[c];
    }
    for j in 1..nu {
        m[(iu + j, iu + j - 1)] = 1.0;
    }
    // the length buffer: new dl_k at il, shift
    if nl > 0 {
        m[(il, 0)] = 1.0;
        for j in 1..nl {
            m[(il + j, il + j - 1)] = 1.0;
        }
    }
    m
}

/// The eigenvalues of [`closed_loop`], sorted by real then imaginary part.
pub fn discrete_poles(plant: &LoopPlant, law: &SampledLaw) -> Vec<Complex<f64>> {
    sorted(
        closed_loop(plant, law)
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect(),
    )
}

/// The spectral radius of [`closed_loop`]: the loop is stable below 1.
pub fn spectral_radius(plant: &LoopPlant, law: &SampledLaw) -> f64 {
    discrete_poles(plant, law)
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The first value of a parameter x in (lo, hi] at which the loop `rho(x)` (spectral radius) reaches 1,
/// scanning `scan` points upward from `lo` (stable there) and bisecting to a relative 1e-10; `None` if
/// `rho(lo) >= 1` or no onset in (lo, hi].
pub fn onset(rho: impl Fn(f64) -> f64, lo: f64, hi: f64, scan: usize) -> Option<f64> {
    if rho(lo) >= 1.0 {
        return None;
    }
    let mut prev = lo;
    for i in 1..=scan {
        let x = lo + (hi - lo) * i as f64 / scan as f64;
        if rho(x) >= 1.0 {
            let f = |y: f64| rho(y) - 1.0;
            let (mut a, mut b) = (prev, x);
            while (b - a) > 1e-10 * b.abs().max(1e-300) {
                let m = 0.5 * (a + b);
                if f(m) >= 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        prev = x;
    }
    None
}

/// The longest stable sampling period (s) of `law` on `plant` (its own period ignored), the delay as a
/// fixed time `law.delay`, from a scan of (`lo`, `hi`].
pub fn critical_period(plant: &LoopPlant, law: &SampledLaw, lo: f64, hi: f64) -> Option<f64> {
    onset(
        |ts| spectral_radius(plant, &SampledLaw { period: ts, ..*law }),
        lo,
        hi,
        200,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_loop_alone_has_the_closed_form_pole() {
        // no spring, no length gain, exact rate, no delay: V_(k+1) = (1 - p_V T / m_i) V_k, and the
        // length is a free integrator (pole 1): rho = max(1, |1 - p_V T / m_i|)
        let plant = LoopPlant {
            m_i: 0.3,
            k_s: 0.0,
            far_mass: f64::INFINITY,
        };
        let law = SampledLaw {
            p_l: 0.0,
            p_v: 7.824,
            period: 0.05,
            delay: 0.0,
            rate: RateMeasure::Exact,
        };
        let p = discrete_poles(&plant, &law);
        let expect = 1.0 - 7.824 * 0.05 / 0.3;
        assert!(p
            .iter()
            .any(|z| (z.re - expect).abs() < 1e-12 && z.im.abs() < 1e-12));
    }
}
