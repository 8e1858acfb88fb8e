//! The feedback law (23) of the braking mechanism.

/// Control force of the braking mechanism, eq. (23) (N):
/// F = F_n + p_l (l - L(t)) + p_V (V_l - V(t)),
/// with the nominal program's tension `f_n`, length `l_nom` (m) and rate `v_nom` (m/s) at the same time, the
/// measured released length `l` and release rate `v_l`, and gains `p_l` (N/m) and `p_v` (N s/m).
pub fn feedback_force(
    f_n: f64,
    l_nom: f64,
    v_nom: f64,
    l: f64,
    v_l: f64,
    p_l: f64,
    p_v: f64,
) -> f64 {
    f_n + p_l * (l - l_nom) + p_v * (v_l - v_nom)
}
