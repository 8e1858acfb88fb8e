//! Linear stability of the end state of law (24): the closed loop (20)-(22) + (24) linearised about the
//! vertical equilibria theta = 0 and theta = pi (beta = beta' = theta' = L' = 0, L = L_end), its
//! eigenvalues, and the critical gains a* and b* of the paper's four propositions.
//!
//! The Jacobian is formed from the closed form itself by automatic differentiation (num-dual), so it
//! follows any change of the model. The in-plane part has a closed-form characteristic polynomial, derived
//! here and used by the tests as the independent check. In units of Omega (s = lambda / Omega), with
//! mu = v_e / M_e, kappa = v_e L_end^2 / J_e at L_end and x = dL / L_end:
//!
//! x'' + mu b x' + mu (a - sigma) x - 2 mu theta' = 0,  theta'' + 2 kappa x' + 3 theta = 0,
//!
//! so p(s) = s^4 + mu b s^3 + (3 + mu (a - sigma) + 4 mu kappa) s^2 + 3 mu b s + 3 mu (a - sigma), with
//! sigma = 3 when the law uses v_e(L) as printed in (24), and sigma = 3 (1 + L_end v_e'(L_end) / v_e(L_end))
//! when it uses v_e frozen at L_end. The out-of-plane pair is beta'' = -4 Omega^2 beta (purely imaginary,
//! independent of a and b). With b = 0 all roots are imaginary iff a > sigma (the constant term changes sign
//! there and the discriminant in s^2 stays positive), so a* = sigma.

use crate::nominal::coefficients::{j_e, m_e, v_e, Scalar};
use crate::nominal::equations::accelerations;
use crate::nominal::NominalModel;
use crate::params::ParamError;
use nalgebra::{Complex, SMatrix, SVector};
use num_dual::{jacobian, DualSVec64};

/// How law (24) evaluates its coefficient v_e.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VeInLaw {
    /// v_e(L) at the current length, as (24) is printed.
    Variable,
    /// v_e(L_end), a constant: the reading under which a* differs from 3 (ERRATA E11).
    FrozenAtEnd,
}

/// Which vertical equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Equilibrium {
    /// theta = 0: body 1 above the centre of mass.
    ThetaZero,
    /// theta = pi: body 1 below.
    ThetaPi,
}

/// Law (24) at the end state, for the linearisation: gains, end length and the v_e reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStateLaw {
    /// Gain a.
    pub a: f64,
    /// Gain b.
    pub b: f64,
    /// End length L_end, m.
    pub l_end: f64,
    /// The v_e reading.
    pub ve: VeInLaw,
}

impl EndStateLaw {
    /// Validate: `a`, `b` finite, `0 < l_end` within the tether on board of `model`.
    pub fn new(
        model: &NominalModel,
        a: f64,
        b: f64,
        l_end: f64,
        ve: VeInLaw,
    ) -> Result<Self, ParamError> {
        crate::params::finite("a", a)?;
        crate::params::finite("b", b)?;
        crate::params::positive("L_end", l_end)?;
        model.sys.check_length("L_end", l_end)?;
        Ok(Self { a, b, l_end, ve })
    }

    /// Tension of (24), generic over the scalar (no limits: at the end state F_n = 3 v_e Omega^2 L_end lies
    /// between them in any sensible design).
    fn tension<S: Scalar>(&self, model: &NominalModel, l: S, v: S) -> S {
        let om = model.orbit.omega();
        let coef = match self.ve {
            VeInLaw::Variable => v_e(&model.sys, l),
            VeInLaw::FrozenAtEnd => S::from(v_e(&model.sys, self.l_end)),
        };
        coef * (om * om) * ((l - self.l_end) * self.a + v * (self.b / om) + 3.0 * self.l_end)
    }
}

/// The 6x6 Jacobian of the closed loop at the equilibrium, state (L, L', theta, theta', beta, beta'), by
/// automatic differentiation of [`accelerations`] with the tension of (24).
pub fn jacobian_at_end(
    model: &NominalModel,
    law: &EndStateLaw,
    eq: Equilibrium,
) -> SMatrix<f64, 6, 6> {
    let theta = match eq {
        Equilibrium::ThetaZero => 0.0,
        Equilibrium::ThetaPi => std::f64::consts::PI,
    };
    let y0 = SVector::<f64, 6>::from([law.l_end, 0.0, theta, 0.0, 0.0, 0.0]);
    let (_, jac) = jacobian(
        |y: SVector<DualSVec64<6>, 6>| {
            let yy = [y[0], y[1], y[2], y[3], y[4], y[5]];
            let f = law.tension(model, y[0], y[1]);
            let [l_dd, th_dd, be_dd] = accelerations(&model.sys, &model.orbit, &yy, f);
            SVector::from([y[1], l_dd, y[3], th_dd, y[5], be_dd])
        },
        &y0,
    );
    jac
}

/// The closed loop's Jacobian made dimensionless: time in units of 1/Omega and L in units of L_end, i.e.
/// D^-1 J D / Omega with D = diag(L_end, L_end Omega, 1, Omega, 1, Omega) for the state
/// (L, L', theta, theta', beta, beta'). Same eigenvalues as J / Omega, but balanced: in SI units the
/// entries coupling L (m) and theta (rad) differ by a factor of order L_end^2 (1e9 at 30 km), and the
/// eigenvalues of the unbalanced matrix carry round-off of order eps times that imbalance (measured:
/// 1.9e-9 against the closed-form quartic for a 28 km tether, 3e-15 once balanced).
pub fn dimensionless_jacobian(
    model: &NominalModel,
    law: &EndStateLaw,
    eq: Equilibrium,
) -> SMatrix<f64, 6, 6> {
    let om = model.orbit.omega();
    let j = jacobian_at_end(model, law, eq);
    let d = [law.l_end, law.l_end * om, 1.0, om, 1.0, om];
    SMatrix::<f64, 6, 6>::from_fn(|r, c| j[(r, c)] * d[c] / (d[r] * om))
}

/// Eigenvalues of the linearised closed loop divided by Omega (dimensionless), sorted by real part then
/// imaginary part; computed from [`dimensionless_jacobian`].
pub fn eigenvalues(model: &NominalModel, law: &EndStateLaw, eq: Equilibrium) -> Vec<Complex<f64>> {
    let j = dimensionless_jacobian(model, law, eq);
    let mut ev: Vec<Complex<f64>> = j.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    ev
}

/// Coefficients (mu, kappa, sigma) of the closed-form characteristic polynomial (module documentation).
pub fn polynomial_coefficients(model: &NominalModel, law: &EndStateLaw) -> (f64, f64, f64) {
    let le = law.l_end;
    let ve = v_e(&model.sys, le);
    let mu = ve / m_e(&model.sys, le);
    let kappa = ve * le * le / j_e(&model.sys, le);
    let sigma = match law.ve {
        VeInLaw::Variable => 3.0,
        VeInLaw::FrozenAtEnd => {
            let (_, dv) = num_dual::first_derivative(|x: num_dual::Dual64| v_e(&model.sys, x), le);
            3.0 * (1.0 + le * dv / ve)
        }
    };
    (mu, kappa, sigma)
}

/// The in-plane characteristic polynomial p(s), s = lambda / Omega, as coefficients of s^4 .. s^0.
pub fn inplane_polynomial(model: &NominalModel, law: &EndStateLaw) -> [f64; 5] {
    let (mu, kappa, sigma) = polynomial_coefficients(model, law);
    let (a, b) = (law.a, law.b);
    [
        1.0,
        mu * b,
        3.0 + mu * (a - sigma) + 4.0 * mu * kappa,
        3.0 * mu * b,
        3.0 * mu * (a - sigma),
    ]
}

/// Tolerance of the classification of eigenvalues (in units of Omega): an eigenvalue is "purely imaginary"
/// when |Re| <= this, "real" when |Im| <= this times max(1, |lambda|). Round-off in the 6x6 eigenproblem is
/// ~1e-15; near a double real root it grows to ~sqrt(eps) ~ 1e-8, still below.
pub const CLASS_TOL: f64 = 1e-6;

/// Relative width to which [`a_star`] bisects (1e-10 of max(1, |a|)): far below any use of a*, well above
/// the round-off of the eigenvalue test near the boundary.
pub const A_STAR_XTOL: f64 = 1e-10;

/// Relative width to which [`b_star`] bisects (1e-9 of max(1, b)).
pub const B_STAR_XTOL: f64 = 1e-9;

/// Are all eigenvalues purely imaginary?
pub fn all_imaginary(ev: &[Complex<f64>]) -> bool {
    ev.iter().all(|l| l.re.abs() <= CLASS_TOL)
}

/// Number of real negative eigenvalues.
pub fn real_negative_count(ev: &[Complex<f64>]) -> usize {
    ev.iter()
        .filter(|l| l.im.abs() <= CLASS_TOL * l.norm().max(1.0) && l.re < -CLASS_TOL)
        .count()
}

/// Does every eigenvalue have a negative real part, except the out-of-plane pair (which is always
/// imaginary)? That is the asymptotic stability of the planar motion (proposition 3).
pub fn planar_asymptotically_stable(
    model: &NominalModel,
    law: &EndStateLaw,
    eq: Equilibrium,
) -> bool {
    let j = dimensionless_jacobian(model, law, eq);
    let inplane = j.fixed_view::<4, 4>(0, 0).into_owned();
    inplane
        .complex_eigenvalues()
        .iter()
        .all(|l| l.re < -CLASS_TOL)
}

/// Failure to bracket a critical value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StabilityError {
    /// Invalid input.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No transition found in the search interval.
    #[error("no critical value of `{what}` in [{lo}, {hi}]: {why}")]
    NotBracketed {
        /// a* or b*.
        what: &'static str,
        /// Search interval.
        lo: f64,
        /// Search interval.
        hi: f64,
        /// Why.
        why: String,
    },
}

/// The critical gain a*: with b = 0, all eigenvalues are purely imaginary for a > a* (proposition 2).
/// Found by bisection on the eigenvalues of the AD Jacobian, starting from a in [-20, 50] and widening
/// the interval geometrically when a* lies outside (up to |a| = 1e6), to 1e-10 relative.
pub fn a_star(
    model: &NominalModel,
    l_end: f64,
    ve: VeInLaw,
    eq: Equilibrium,
) -> Result<f64, StabilityError> {
    let test = |a: f64| -> Result<bool, StabilityError> {
        let law = EndStateLaw::new(model, a, 0.0, l_end, ve)?;
        Ok(all_imaginary(&eigenvalues(model, &law, eq)))
    };
    // start from [-20, 50] (the paper's systems: a* near 3) and widen geometrically for extreme systems
    // (a tether nearly as heavy as body 1 with v_e frozen gives a* = 3 (1 + L v_e'/v_e) far above 50)
    let (mut lo, mut hi) = (-20.0, 50.0);
    while test(lo)? && lo > -1e6 {
        lo *= 4.0;
    }
    while !test(hi)? && hi < 1e6 {
        hi *= 4.0;
    }
    if test(lo)? || !test(hi)? {
        return Err(StabilityError::NotBracketed {
            what: "a*",
            lo,
            hi,
            why: "the b = 0 eigenvalues do not change from non-imaginary to imaginary there".into(),
        });
    }
    let (lo, hi) = crate::numerics::bisect(lo, hi, |hi| A_STAR_XTOL * hi.abs().max(1.0), test)?;
    Ok(0.5 * (lo + hi))
}

/// The critical gain b* for a given a (> a*): for b > b* two eigenvalues are real and negative
/// (proposition 4). Bisection on the count of real negative eigenvalues in b in (0, 1000] (widened
/// tenfold up to 1e8 when b* lies beyond), to 1e-9 relative.
pub fn b_star(
    model: &NominalModel,
    a: f64,
    l_end: f64,
    ve: VeInLaw,
    eq: Equilibrium,
) -> Result<f64, StabilityError> {
    let count = |b: f64| -> Result<usize, StabilityError> {
        let law = EndStateLaw::new(model, a, b, l_end, ve)?;
        Ok(real_negative_count(&eigenvalues(model, &law, eq)))
    };
    let (lo, mut hi) = (1e-9, 1000.0);
    while count(hi)? < 2 && hi < 1e8 {
        hi *= 10.0;
    }
    if count(lo)? >= 2 || count(hi)? < 2 {
        return Err(StabilityError::NotBracketed {
            what: "b*",
            lo,
            hi,
            why: format!("the number of real negative eigenvalues does not rise to two (a = {a}; is a > a*?)"),
        });
    }
    let (lo, hi) = crate::numerics::bisect(
        lo,
        hi,
        |hi| B_STAR_XTOL * hi.max(1.0),
        |b| Ok::<_, StabilityError>(count(b)? >= 2),
    )?;
    Ok(0.5 * (lo + hi))
}

/// Roots of a real polynomial (coefficients from the highest degree) as the eigenvalues of its companion
/// matrix, sorted as [`eigenvalues`] sorts.
pub fn polynomial_roots(c: &[f64; 5]) -> Vec<Complex<f64>> {
    let mut m = SMatrix::<f64, 4, 4>::zeros();
    for j in 0..4 {
        m[(0, j)] = -c[j + 1] / c[0];
    }
    for i in 1..4 {
        m[(i, i - 1)] = 1.0;
    }
    let mut r: Vec<Complex<f64>> = m.complex_eigenvalues().iter().copied().collect();
    r.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    r
}

/// The stability map of the (a, b) plane for one system and end length: a* and the curve b*(a).
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityMap {
    /// The v_e reading.
    pub ve: VeInLaw,
    /// a*.
    pub a_star: f64,
    /// Points (a, b*(a)) for a in (a*, a_max].
    pub b_star: Vec<(f64, f64)>,
}

/// Compute the stability map at theta = 0 with `n` points of b*(a) for a in (a*, a_max].
pub fn stability_map(
    model: &NominalModel,
    l_end: f64,
    ve: VeInLaw,
    a_max: f64,
    n: usize,
) -> Result<StabilityMap, StabilityError> {
    let a_st = a_star(model, l_end, ve, Equilibrium::ThetaZero)?;
    let mut pts = Vec::with_capacity(n);
    for i in 1..=n {
        let a = a_st + (a_max - a_st) * (i as f64 / n as f64).powi(2);
        pts.push((a, b_star(model, a, l_end, ve, Equilibrium::ThetaZero)?));
    }
    Ok(StabilityMap {
        ve,
        a_star: a_st,
        b_star: pts,
    })
}
