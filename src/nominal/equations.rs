//! The closed-form equations of motion (20)-(22) of the nominal model, hand-written: the fast path.
//!
//! The forms below are the ones derived from the Lagrangian (see `validation/derivation.md` and the
//! automatic-differentiation check in [`super::lagrangian`]); where they differ from the OCR text of the
//! paper the line carries a `NOTE:` and `validation/ERRATA.md` an entry.

use super::coefficients::{j_e, m_e, v_e, Scalar};
use crate::params::{Orbit, SystemParams};

/// (L'', theta'', beta'') of eqs. (20)-(22) at the state `y = (L, L', theta, theta', beta, beta')`
/// (m, m/s, rad, rad/s, rad, rad/s) under the nominal tension `f_n` (N), in m/s^2 and rad/s^2.
///
/// Generic over the scalar (`f64` or a dual number), so the design tools can linearise it by automatic
/// differentiation. Singular at L = 0 (J_e = 0) and at cos(theta) = 0 (beta undefined); the caller keeps away from both.
pub fn accelerations<S: Scalar>(sys: &SystemParams, orbit: &Orbit, y: &[S; 6], f_n: S) -> [S; 3] {
    let [l, ld, th, thd, be, bed] = *y;
    let om = orbit.omega();
    let (ve, je, me) = (v_e(sys, l), j_e(sys, l), m_e(sys, l));
    let (s_th, c_th) = th.sin_cos();
    let (s_be, c_be) = be.sin_cos();
    let (s2th, c2) = (s_th * c_th * 2.0, c_th * c_th);
    let s2be = s_be * c_be * 2.0;
    // NOTE: R_e = (1/2) dM_e/dL L'^2; the OCR prints L^2 for L'^2 (ERRATA E4).
    let dme = (-(l * (2.0 * sys.rho())) + (sys.m1_0() - sys.m2())) * (sys.rho() / sys.total_mass());
    let r_e = dme * ld * ld * 0.5;
    // eq. (20)
    let bracket = thd * thd + thd * c_be * (2.0 * om) + bed * bed * c2
        - c2 * s_be * s_be * (om * om)
        + bed * s_be * s2th * om
        + c2 * c_be * c_be * (3.0 * om * om);
    let l_dd = ve / me * l * bracket - (f_n + r_e) / me;
    // 2 v_e L L' / J_e; J_e' = 2 L v_e (after eq. 19)
    let k = ve * l * ld * 2.0 / je;
    // eq. (21)
    let th_dd = -(k * (thd + c_be * om)) + s2th * s_be * s_be * (0.5 * om * om)
        - bed * bed * s2th * 0.5
        + bed * c2 * s_be * (2.0 * om)
        - s2th * c_be * c_be * (1.5 * om * om);
    // eq. (22), divided by cos^2(theta).
    // NOTE: the OCR prints "Omega sin 2theta sin beta" in the first bracket, where the derivation gives
    // (1/2) Omega sin 2theta sin beta, and a spurious factor L^2 in the last term (ERRATA E5, E6).
    let be_dd = (-(k * (bed * c2 + s2th * s_be * (0.5 * om))) + thd * bed * s2th
        - thd * c2 * s_be * (2.0 * om)
        - c2 * s2be * (2.0 * om * om))
        / c2;
    [l_dd, th_dd, be_dd]
}
