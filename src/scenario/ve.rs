//! A v_e curves scenario (`kind = "ve_curves"`, the paper's Fig. 3): `[system]` and `[fig3]` -> the
//! systems of the curves, validated, in SI.

use super::limits::*;
use super::schema::{ScenarioKind, VeModel};
use super::{value_err, Scenario, ScenarioError};
use crate::params::{ParamError, SystemParams};

/// One validated curve of Fig. 3.
#[derive(Debug, Clone, PartialEq)]
pub struct VeCurveSpec {
    /// Legend label.
    pub label: String,
    /// Which v_e.
    pub model: VeModel,
    /// The system of the curve: the scenario's, with the curve's own m1 for `model = "full"`.
    pub sys: SystemParams,
}

/// A validated v_e curves scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct VeCurvesSpec {
    /// The scenario's system.
    pub sys: SystemParams,
    /// Largest length, m.
    pub l_max: f64,
    /// The curves (at least one).
    pub curves: Vec<VeCurveSpec>,
}

impl Scenario {
    /// Validate a v_e curves scenario: `fig3.L_max_km` in [1 m, 10,000 km], at least one curve (at most
    /// 50), `m1_kg` only for `model = "full"` and then a mass in [1 g, 10,000 t] on which a tether of
    /// `L_max_km` is lighter than body 1.
    pub fn ve_curves(&self) -> Result<VeCurvesSpec, ScenarioError> {
        let ve = value_err(&self.path);
        if self.file.kind != ScenarioKind::VeCurves {
            return Err(self.parse_err(format!(
                "kind = {:?}: the v_e curves need kind = \"ve_curves\"",
                self.file.kind
            )));
        }
        let sys = self.system()?;
        let f = self
            .file
            .fig3
            .as_ref()
            .ok_or_else(|| self.missing("fig3", "ve_curves"))?;
        let l_max_km =
            check("fig3.L_max_km", f.L_max_km, LENGTH_KM, "1 m to 10,000 km").map_err(&ve)?;
        if f.curve.is_empty() || f.curve.len() > 50 {
            return Err(self.parse_err(format!(
                "`fig3.curve` has {} curves: 1 to 50 are needed",
                f.curve.len()
            )));
        }
        let mut curves = Vec::new();
        for (i, c) in f.curve.iter().enumerate() {
            let key = format!("fig3.curve[{i}].m1_kg");
            let csys = match (c.model, c.m1_kg) {
                (VeModel::Full, Some(m)) => {
                    check(&key, m, MASS_KG, "1 g to 10,000 t").map_err(&ve)?;
                    SystemParams::new(m, sys.m2(), sys.rho()).map_err(&ve)?
                }
                (VeModel::Full, None) => sys,
                (_, Some(m)) => {
                    return Err(ve(ParamError::new(
                        key,
                        m,
                        "applies only to model = \"full\" (the other models have no body 1)",
                    )))
                }
                (_, None) => sys,
            };
            if c.model == VeModel::Full && csys.rho() * l_max_km * 1e3 >= csys.m1_0() {
                return Err(ve(ParamError::new(
                    "fig3.L_max_km",
                    l_max_km,
                    format!(
                        "a tether this long weighs {} kg, not less than body 1 of curve {i} ({} kg)",
                        crate::params::format_value(csys.rho() * l_max_km * 1e3),
                        csys.m1_0()
                    ),
                )));
            }
            curves.push(VeCurveSpec {
                label: c.label.clone(),
                model: c.model,
                sys: csys,
            });
        }
        Ok(VeCurvesSpec {
            sys,
            l_max: l_max_km * 1e3,
            curves,
        })
    }
}
