//! Helpers shared by the integration tests.
#![allow(dead_code)]

use tether_deploy::nominal::coefficients::{r_e, v_e};
use tether_deploy::nominal::{tolerances, NominalModel, NominalState};
use tether_deploy::solver::{Control, Events, Settings};

/// Tension that holds the length fixed: F_n = v_e L [bracket of eq. 20] - R_e, so that L'' = 0.
pub fn holding_tension(model: &NominalModel, y: &[f64]) -> f64 {
    let om = model.orbit.omega();
    let (l, ld, th, thd, be, bed) = (y[0], y[1], y[2], y[3], y[4], y[5]);
    let c2 = th.cos().powi(2);
    let (sb, cb) = be.sin_cos();
    let bracket = thd * thd + 2.0 * thd * om * cb + bed * bed * c2 - om * om * c2 * sb * sb
        + om * bed * sb * (2.0 * th).sin()
        + 3.0 * om * om * c2 * cb * cb;
    v_e(&model.sys, l) * l * bracket - r_e(&model.sys, l, ld)
}

/// Times where component `k` of the state crosses zero upward, located by bisection of the solver's dense
/// output to 1e-9 s.
pub fn upward_crossings(
    model: &NominalModel,
    s0: &NominalState,
    t_end: f64,
    rtol: f64,
    k: usize,
) -> Vec<f64> {
    let settings = Settings::new(tolerances(rtol));
    let mut out = Vec::new();
    let mut prev: Option<f64> = None;
    model
        .integrate(
            s0,
            (0.0, t_end),
            &settings,
            |_, y| holding_tension(model, y),
            Events::none(),
            |v| {
                let now = v.y[k];
                if let Some(p) = prev {
                    if p < 0.0 && now >= 0.0 {
                        let (mut a, mut b) = (v.t_prev, v.t);
                        while b - a > 1e-9 {
                            let m = 0.5 * (a + b);
                            if v.interpolate(m).unwrap()[k] < 0.0 {
                                a = m;
                            } else {
                                b = m;
                            }
                        }
                        out.push(0.5 * (a + b));
                    }
                }
                prev = Some(now);
                Control::Continue
            },
        )
        .unwrap();
    out
}
