//! What to check when a run of a valid scenario fails: the keys of the file most likely at fault, with
//! their values as written. The core's errors say what happened (the tether swung to the horizontal, the
//! step size collapsed, ...) in the model's terms; only the scenario layer knows which keys shaped it.

use super::schema::LawSection;
use super::Scenario;
use crate::chain::simulate::ChainError;
use crate::nominal::NominalError;
use crate::params::format_value;

impl Scenario {
    /// The value of `key` (`section.key`) as the file writes it, for the keys the hints name.
    fn written(&self, key: &str) -> Option<f64> {
        let f = &self.file;
        let init = f.initial.as_ref();
        let chain = f.chain.as_ref();
        let law = f.law.as_ref();
        match key {
            "system.m1_kg" => Some(f.system.m1_kg),
            "system.rho_kg_per_km" => Some(f.system.rho_kg_per_km),
            "initial.V0_m_per_s" => init.map(|i| i.V0_m_per_s),
            "initial.theta0_deg" => init.map(|i| i.theta0_deg),
            "initial.theta_dot0_deg_per_s" => init.map(|i| i.theta_dot0_deg_per_s),
            "solver.rtol" => Some(f.solver.rtol),
            "chain.rtol" => chain.map(|c| c.rtol),
            "chain.stiffness_N" => chain.map(|c| c.stiffness_N),
            "chain.m_i_kg" => chain.map(|c| c.m_i_kg),
            "chain.p_V_N_s_per_m" => chain.map(|c| c.p_V_N_s_per_m),
            "chain.segment_km" => chain.map(|c| c.segment_km),
            "chain.first_min_fraction" => chain.map(|c| c.first_min_fraction),
            "chain.F_min_N" => chain.map(|c| c.F_min_N),
            _ => match (key, law) {
                ("law.a", Some(LawSection::Law24 { a, .. })) => Some(*a),
                ("law.b", Some(LawSection::Law24 { b, .. })) => Some(*b),
                ("law.L_end_km", Some(LawSection::Law24 { L_end_km, .. })) => Some(*L_end_km),
                ("law.L_end_km", Some(LawSection::Relay27 { L_end_km, .. })) => Some(*L_end_km),
                ("law.F_min_N", Some(LawSection::Law24 { F_min_N, .. })) => *F_min_N,
                ("law.F_min_N", Some(LawSection::Relay27 { F_min_N, .. })) => Some(*F_min_N),
                ("law.F_max_N", Some(LawSection::Relay27 { F_max_N, .. })) => Some(*F_max_N),
                ("law.t_n_s", Some(LawSection::Relay27 { t_n_s, .. })) => Some(*t_n_s),
                _ => None,
            },
        }
    }

    fn keys_text(&self, keys: &[&str]) -> String {
        keys.iter()
            .filter_map(|k| {
                self.written(k)
                    .map(|v| format!("{k} = {}", format_value(v)))
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn law_keys(&self) -> &'static [&'static str] {
        match self.file.law {
            Some(LawSection::Relay27 { .. }) => &["law.F_min_N", "law.F_max_N", "law.t_n_s"],
            _ => &["law.a", "law.b", "law.F_min_N"],
        }
    }

    /// What to check in this scenario when its nominal program fails with `e`.
    pub fn nominal_failure_hint(&self, e: &NominalError) -> String {
        let reason = match e {
            NominalError::Domain { reason, .. } => *reason,
            _ => "",
        };
        let (why, mut keys): (&str, Vec<&str>) = if reason.contains("length reached zero") {
            (
                "the tension reeled the tether in to zero length",
                vec!["initial.V0_m_per_s"],
            )
        } else if reason.contains("exhausted") {
            (
                "the law did not stop the deployment before the tether on board ran out",
                vec!["system.m1_kg", "system.rho_kg_per_km", "law.L_end_km"],
            )
        } else if reason.contains("cos(theta)") {
            (
                "the tether swung to the horizontal",
                vec!["initial.theta0_deg", "initial.theta_dot0_deg_per_s"],
            )
        } else {
            (
                "the integration of the nominal model failed",
                vec!["solver.rtol", "initial.V0_m_per_s"],
            )
        };
        keys.extend_from_slice(self.law_keys());
        format!(
            "{why}; the values of `{}` that shape it: {}",
            self.path,
            self.keys_text(&keys)
        )
    }

    /// What to check in this scenario when its chain simulation fails with `e`.
    pub fn chain_failure_hint(&self, e: &ChainError) -> String {
        let keys = [
            "chain.rtol",
            "chain.stiffness_N",
            "chain.m_i_kg",
            "chain.p_V_N_s_per_m",
            "chain.segment_km",
            "chain.first_min_fraction",
            "chain.F_min_N",
        ];
        let what = match e {
            ChainError::Param(_) => "a chain setting is out of range",
            ChainError::Solver { .. } => {
                "the integrator could not follow the chain (its fastest modes are set by the mechanism's inertia, \
                 the feedback's rate gain, the stiffness and the first link's length)"
            }
        };
        let method = self.file.chain.as_ref().map_or(String::new(), |c| {
            format!("chain.method = {}, ", c.method.name())
        });
        format!(
            "{what}; the values of `{}` that shape it: {method}{}",
            self.path,
            self.keys_text(&keys)
        )
    }
}
