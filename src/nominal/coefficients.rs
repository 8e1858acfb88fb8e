//! The mass-geometry coefficients of the nominal model as functions of the released length L:
//! Delta_1, Delta_2, Delta (eqs. 3, 12), their rates (13), v_e and J_e (19), M_e and R_e (after eq. 22).
//!
//! All functions are generic over the scalar (`f64` or a `num_dual` dual number), so that the relations
//! between them (for example dJ_e/dL = 2 L v_e, stated after eq. 19) are checked by automatic
//! differentiation in the tests.

use crate::params::SystemParams;
use num_dual::DualNum;

/// A real scalar usable by the model: `f64` or a (nested) `num_dual` dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Mass of body 1 after releasing a length `l` (m): m1 = m1^0 - rho L (kg; text before eq. 1).
pub fn m1<S: Scalar>(sys: &SystemParams, l: S) -> S {
    -(l * sys.rho()) + sys.m1_0()
}

/// Distance from the centre of mass C to body 1 along the tether (m), eq. (3) and (5):
/// Delta_1 = L (m2 + rho L / 2) / M.
pub fn delta1<S: Scalar>(sys: &SystemParams, l: S) -> S {
    l * (l * (sys.rho() * 0.5) + sys.m2()) / sys.total_mass()
}

/// Distance from C to body 2 along the tether (m), eq. (3) and (6):
/// Delta_2 = L (m1^0 - rho L / 2) / M. Delta_1 + Delta_2 = L.
pub fn delta2<S: Scalar>(sys: &SystemParams, l: S) -> S {
    l * (-(l * (sys.rho() * 0.5)) + sys.m1_0()) / sys.total_mass()
}

/// Offset of the tether's own centre of mass from C, measured from C toward body 2 (m), eq. (12):
/// Delta = L/2 - Delta_1 = (m1^0 - m2 - rho L) L / (2 M).
pub fn delta<S: Scalar>(sys: &SystemParams, l: S) -> S {
    l * (-(l * sys.rho()) + (sys.m1_0() - sys.m2())) / (sys.total_mass() * 2.0)
}

/// Rates of Delta_1 and Delta_2 (m/s), eq. (13): dDelta_1/dt = (m2 + rho L) L'/M,
/// dDelta_2/dt = (m1^0 - rho L) L'/M. Their sum is L'.
pub fn delta_rates(sys: &SystemParams, l: f64, l_dot: f64) -> (f64, f64) {
    let m = sys.total_mass();
    (
        (sys.m2() + sys.rho() * l) * l_dot / m,
        (sys.m1_0() - sys.rho() * l) * l_dot / m,
    )
}

/// Coefficient v_e (kg) of the tidal force and of law (24), eq. (19):
/// v_e = (m1^0 - rho L)(m2 + rho L / 2) / M.
pub fn v_e<S: Scalar>(sys: &SystemParams, l: S) -> S {
    m1(sys, l) * (l * (sys.rho() * 0.5) + sys.m2()) / sys.total_mass()
}

/// Moment of inertia of the whole system about C (kg m^2), eq. (19):
/// J_e = L^2 (12 m1^0 m2 - 8 L rho m2 + 4 L rho m1^0 - 3 L^2 rho^2) / (12 M).
pub fn j_e<S: Scalar>(sys: &SystemParams, l: S) -> S {
    let (m10, m2, rho) = (sys.m1_0(), sys.m2(), sys.rho());
    let poly =
        l * l * (-3.0 * rho * rho) + l * (4.0 * rho * m10 - 8.0 * rho * m2) + 12.0 * m10 * m2;
    l * l * poly / (12.0 * sys.total_mass())
}

/// Reduced mass for the length equation (kg), after eq. (22): M_e = (m1^0 - rho L)(m2 + rho L) / M.
pub fn m_e<S: Scalar>(sys: &SystemParams, l: S) -> S {
    m1(sys, l) * (l * sys.rho() + sys.m2()) / sys.total_mass()
}

/// dM_e/dL (kg/m) = rho (m1^0 - m2 - 2 rho L) / M.
pub fn dm_e_dl(sys: &SystemParams, l: f64) -> f64 {
    sys.rho() * (sys.m1_0() - sys.m2() - 2.0 * sys.rho() * l) / sys.total_mass()
}

/// The variable-mass term R_e of eq. (20) (N): R_e = (1/2) (dM_e/dL) L'^2
/// = rho L'^2 (m1^0 - m2 - 2 rho L) / (2 M) = rho L' dDelta/dt.
///
/// NOTE: the printed text reads "R_e = rho L Delta = rho L^2 (...)/(2M)": the dots over L are lost, and
/// without them the term is not a force (kg m instead of kg m/s^2). The derivation from the Lagrangian
/// gives L'^2; see `validation/ERRATA.md`, entry E4.
pub fn r_e(sys: &SystemParams, l: f64, l_dot: f64) -> f64 {
    0.5 * dm_e_dl(sys, l) * l_dot * l_dot
}

/// All coefficients at one length, evaluated once for the right-hand side of eqs. (20)-(22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// v_e, kg (eq. 19).
    pub v_e: f64,
    /// J_e, kg m^2 (eq. 19).
    pub j_e: f64,
    /// M_e, kg (after eq. 22).
    pub m_e: f64,
    /// dM_e/dL, kg/m.
    pub dm_e_dl: f64,
}

impl Coefficients {
    /// Evaluate v_e, J_e, M_e and dM_e/dL at length `l` (m).
    pub fn at(sys: &SystemParams, l: f64) -> Self {
        Self {
            v_e: v_e(sys, l),
            j_e: j_e(sys, l),
            m_e: m_e(sys, l),
            dm_e_dl: dm_e_dl(sys, l),
        }
    }
}
