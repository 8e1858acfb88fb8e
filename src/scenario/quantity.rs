//! The quantities a scenario or a claims file can compare with the paper, as one typed enum: its name in
//! the files, its definition, its unit and the kind of computation that gives it. A misspelt quantity
//! fails when the file is parsed; a quantity that the scenario's kind cannot compute fails when the file
//! is checked ([`Quantity::kind`]).
//!
//! The comparison itself is [`Bound::verdict`]: a function of our value, the paper's value, the bound and
//! the tolerance, and nothing else.

use serde::Deserialize;

/// What computes a quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuantityKind {
    /// A nominal scenario's program (and its comparison run).
    Nominal,
    /// A chain scenario's two runs: with ideal separation ("ideal_" quantities) and as written.
    Chain,
    /// The design tools on the paper's system (stability of law 24, relay boundary-value problem).
    Design,
    /// The studies of the chain model (sweeps, convergence).
    Study,
}

macro_rules! quantities {
    ($( $(#[$doc:meta])* $v:ident = $name:literal, $kind:ident, $unit:literal, $def:literal; )*) => {
        /// A quantity the paper reports (module documentation). The file name of each variant is its
        /// snake_case name, e.g. `end_time_h`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
        pub enum Quantity {
            $( $(#[$doc])* #[serde(rename = $name)] $v, )*
        }

        impl Quantity {
            /// Every quantity, in declaration order.
            pub const ALL: &'static [Quantity] = &[$(Quantity::$v),*];

            /// The name in the files.
            pub fn name(self) -> &'static str {
                match self { $(Quantity::$v => $name,)* }
            }

            /// The unit, as the files write it.
            pub fn unit(self) -> &'static str {
                match self { $(Quantity::$v => $unit,)* }
            }

            /// What computes it.
            pub fn kind(self) -> QuantityKind {
                match self { $(Quantity::$v => QuantityKind::$kind,)* }
            }

            /// Its definition, in words.
            pub fn definition(self) -> &'static str {
                match self { $(Quantity::$v => $def,)* }
            }
        }
    };
}

quantities! {
    /// Nominal: end time.
    EndTimeS = "end_time_s", Nominal, "s", "time at which the stop condition is met, s after separation";
    /// Nominal: end time in orbits.
    EndTimeOrbits = "end_time_orbits", Nominal, "orbits", "the same, in orbital periods 2 pi / Omega";
    /// Nominal: end time in hours.
    EndTimeH = "end_time_h", Nominal, "h", "the same, in hours";
    /// Nominal: end length.
    EndLengthKm = "end_length_km", Nominal, "km", "tether length at the end, km";
    /// Nominal: relative end length error.
    EndLengthErrorPercent = "end_length_error_percent", Nominal, "percent", "(L at the end - L_end) / L_end, percent";
    /// Nominal: end rate.
    EndRateMPerS = "end_rate_m_per_s", Nominal, "m/s", "release rate V at the end, m/s";
    /// Nominal: relative length error at three orbits.
    AbsLengthErrorPercentAt3Orbits = "abs_length_error_percent_at_3_orbits", Nominal, "percent", "|L - L_end| / L_end at t = 3 orbital periods, percent";
    /// Nominal: time to the 0.2 % band.
    TimeTo0p2PercentOrbits = "time_to_0p2_percent_orbits", Nominal, "orbits", "first time after which |L - L_end| <= 0.2 % L_end holds, orbits";
    /// Nominal: deployed tether mass.
    TetherMassEndKg = "tether_mass_end_kg", Nominal, "kg", "rho L at the end, kg";
    /// Nominal: release of the F_min clamp.
    ClampReleaseTimeS = "clamp_release_time_s", Nominal, "s", "first switch of law (24) from F_min to the formula, s";
    /// Nominal: smallest rate.
    MinRateMPerS = "min_rate_m_per_s", Nominal, "m/s", "smallest V along the program, m/s";
    /// Nominal: smallest rate of the first phase.
    MinRateFirstPhaseMPerS = "min_rate_first_phase_m_per_s", Nominal, "m/s", "smallest V before the first switch of the law (the whole run if none), m/s";
    /// Nominal: largest rate.
    MaxRateMPerS = "max_rate_m_per_s", Nominal, "m/s", "largest V along the program, m/s";
    /// Nominal: largest tension.
    MaxTensionN = "max_tension_N", Nominal, "N", "largest F_n along the program, N";
    /// Nominal: the comparison's end rate.
    ComparisonEndRateMPerS = "comparison_end_rate_m_per_s", Nominal, "m/s", "V of the comparison run at the main run's end time, m/s";
    /// Nominal: end rate difference of the two runs.
    EndRateDifferenceMPerS = "end_rate_difference_m_per_s", Nominal, "m/s", "V(main) - V(comparison) at the main run's end time, m/s";
    /// Nominal: largest length difference of the two runs.
    MaxLengthDifferenceKm = "max_length_difference_km", Nominal, "km", "max over time of |L(main) - L(comparison)|, km";
    /// Nominal: largest distance of the end bodies of the two runs.
    MaxBodyDistanceKm = "max_body_distance_km", Nominal, "km", "max over time and over both end bodies of the distance between their positions (relative to C, orbital axes) in the two runs, km";
    /// Nominal: the same at the end.
    EndBodyDistanceKm = "end_body_distance_km", Nominal, "km", "the same at the main run's end time, km";

    /// Chain: final length error, ideal separation.
    IdealFinalLengthErrorAbsM = "ideal_final_length_error_abs_m", Chain, "m", "|l - L| at the end, ideal separation, m";
    /// Chain: final rate error, ideal separation.
    IdealFinalRateErrorAbsMPerS = "ideal_final_rate_error_abs_m_per_s", Chain, "m/s", "|V_l - V| at the end, ideal separation, m/s";
    /// Chain: largest length error, ideal separation.
    IdealMaxLengthErrorM = "ideal_max_length_error_m", Chain, "m", "max over time of |l - L|, ideal separation, m";
    /// Chain: largest rate error, ideal separation.
    IdealMaxRateErrorMPerS = "ideal_max_rate_error_m_per_s", Chain, "m/s", "max over time of |V_l - V|, ideal separation, m/s";
    /// Chain: end body offset, ideal separation.
    IdealEndBodyOffsetKm = "ideal_end_body_offset_km", Chain, "km", "distance of body 2 (relative to body 1, orbital axes) from its nominal position at the end, ideal separation, km";
    /// Chain: final length error, as written.
    FinalLengthErrorAbsM = "final_length_error_abs_m", Chain, "m", "|l - L| at the end, with the separation error, m";
    /// Chain: largest length error, as written.
    MaxLengthErrorM = "max_length_error_m", Chain, "m", "max over time of |l - L|, with the separation error, m";
    /// Chain: largest rate error, as written.
    MaxRateErrorMPerS = "max_rate_error_m_per_s", Chain, "m/s", "max over time of |V_l - V|, with the separation error, m/s";
    /// Chain: end body offset, as written.
    EndBodyOffsetKm = "end_body_offset_km", Chain, "km", "end point's distance from its nominal position, with the separation error, km";
    /// Chain: final in-plane swing, as written.
    FinalSwingInPlaneDeg = "final_swing_in_plane_deg", Chain, "deg", "in-plane libration amplitude at the end, with the separation error, deg";
    /// Chain: centre of mass altitude deviation.
    MaxCmAltitudeDeviationKm = "max_cm_altitude_deviation_km", Chain, "km", "max over time and both runs of the centre of mass's altitude deviation from the initial orbit, km";

    /// Design: a* in the weightless, massive-base limit.
    AStarWeightlessMassiveBase = "a_star_weightless_massive_base", Design, "-", "critical gain a* of law (24) for rho = 0 and m1^0 >> m2 (v_e(L) in the law), dimensionless";
    /// Design: a* of the paper's system, law as printed.
    AStarVeVariable = "a_star_ve_variable", Design, "-", "a* for the paper's system with v_e(L) in law (24), as printed";
    /// Design: a* of the paper's system, v_e frozen.
    AStarVeFrozen = "a_star_ve_frozen", Design, "-", "a* for the paper's system with v_e(L_end) in law (24)";
    /// Design: b* at the case's a, law as printed.
    BStarVeVariable = "b_star_ve_variable", Design, "-", "critical gain b* at the law (24) case's a (the paper: a = 4) for its system, v_e(L) in law (24)";
    /// Design: b* at the case's a, v_e frozen.
    BStarVeFrozen = "b_star_ve_frozen", Design, "-", "the same with v_e(L_end) in law (24)";
    /// Design: relay t_n for the paper's F_max.
    RelayTnGivenFMaxS = "relay_t_n_given_f_max_s", Design, "s", "switching time t_n that stops the relay law (27) at L_end with V = 0, given the relay case's F_min and F_max, s";
    /// Design: relay end time for the paper's F_max.
    RelayEndTimeGivenFMaxH = "relay_end_time_given_f_max_h", Design, "h", "end time of that solution, h";
    /// Design: relay F_max for the paper's t_n.
    RelayFMaxGivenTnN = "relay_f_max_given_t_n_N", Design, "N", "F_max that stops the relay law at L_end with V = 0, given F_min and the relay case's t_n, N";
    /// Design: relay F_max for the paper's end time.
    RelayFMaxGivenEndTimeN = "relay_f_max_given_end_time_N", Design, "N", "F_max of the relay solution that ends at the paper's end time, N";
    /// Design: relay t_n for the paper's end time.
    RelayTnGivenEndTimeS = "relay_t_n_given_end_time_s", Design, "s", "t_n of the relay solution that ends at the paper's end time, s";

    /// Study: effect of m_i on the final length error.
    MiSweepFinalLengthErrorSpreadM = "m_i_sweep_final_length_error_spread_m", Study, "m", "max - min of the final l - L over the sweep of the mechanism inertia m_i (law 24 case), m";
    /// Study: effect of m_i on the largest length error.
    MiSweepMaxLengthErrorSpreadM = "m_i_sweep_max_length_error_spread_m", Study, "m", "max - min of max |l - L| over the sweep of m_i (law 24 case), m";
    /// Study: effect of V0 on the final length error.
    V0SweepFinalLengthErrorSpreadM = "V0_sweep_final_length_error_spread_m", Study, "m", "max - min of the final l - L over the sweep of the separation speed L'(0) (law 24 case), m";
    /// Study: effect of V0 on the largest length error.
    V0SweepMaxLengthErrorSpreadM = "V0_sweep_max_length_error_spread_m", Study, "m", "max - min of max |l - L| over the sweep of L'(0) (law 24 case), m";
    /// Study: the direction error against the other separation errors.
    DirectionOffsetRatio = "direction_error_offset_ratio", Study, "-", "end point offset at the in-plane error of the paper's Fig. 5a case over the largest offset in the m_i and L'(0) sweeps (law 24 case)";
    /// Study: the end point offset at the coarsest segments against the finest.
    CoarseSegmentEndOffsetChange = "coarse_segment_end_offset_change", Study, "-", "|Q(coarsest) - Q(finest)| / |Q(finest)| of the end point offset in the convergence study of the law 24 case with its separation error";
    /// Study: the largest length error at the coarsest segments against the finest.
    CoarseSegmentMaxLengthErrorChange = "coarse_segment_max_length_error_change", Study, "-", "|Q(coarsest) - Q(finest)| / |Q(finest)| of max |l - L| in the same study";
    /// Study: the simulated stability onset in T_s against the linearised loop's prediction.
    SampledOnsetPeriodOutsidePrediction = "sampled_onset_period_outside_prediction", Study, "-", "distance of the simulated onset period of the sampled loop from the linearised loop's predicted range, relative to the range's lower end (0: inside; issue 15)";
    /// Study: the simulated critical delay against the linearised loop's prediction.
    SampledCriticalDelayOutsidePrediction = "sampled_critical_delay_outside_prediction_s", Study, "s", "distance of the simulated critical delay at T_s = 0.05 s from the linearised loop's predicted range, s (0: inside)";
    /// Study: the designed gains' percentile against the paper's gains'.
    DesignedOverPaperGainsP95 = "designed_over_paper_gains_p95", Study, "-", "95th percentile of max |l - L| over a fresh Monte Carlo sample of separation errors (ideal law) with the designed gains over that with the paper's (0.243, 7.824) (issue 15)";
}

/// How our value is compared with the paper's (`bound` in the files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// A value: |ours - value| <= tolerance (the default).
    #[default]
    Value,
    /// An upper bound: ours <= value + tolerance.
    AtMost,
    /// A lower bound: ours >= value - tolerance.
    AtLeast,
    /// Strictly below: ours < value - tolerance (the tolerance is the resolution of ours).
    Below,
    /// A range: value - tolerance <= ours <= upper + tolerance.
    Between,
}

/// The outcome of one comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Within the tolerance of the paper's value or bound.
    Agrees,
    /// Outside it.
    Differs,
    /// Ours could not be computed (no solution, not applicable).
    NotComputed,
}

impl Bound {
    /// The verdict for our value `ours` (None: not computed; a non-finite value differs) against the
    /// paper's `value` (and `upper` for [`Bound::Between`]) with `tolerance`.
    pub fn verdict(
        self,
        ours: Option<f64>,
        value: f64,
        upper: Option<f64>,
        tolerance: f64,
    ) -> Verdict {
        let Some(o) = ours else {
            return Verdict::NotComputed;
        };
        let ok = match self {
            Bound::Value => (o - value).abs() <= tolerance,
            Bound::AtMost => o <= value + tolerance,
            Bound::AtLeast => o >= value - tolerance,
            Bound::Below => o < value - tolerance,
            Bound::Between => o >= value - tolerance && o <= upper.unwrap_or(f64::NAN) + tolerance,
        };
        if ok {
            Verdict::Agrees
        } else {
            Verdict::Differs
        }
    }

    /// The paper's side as text, e.g. "<= 10", "0 .. 3", "< 3".
    pub fn describe(self, value: &str, upper: &str) -> String {
        match self {
            Bound::Value => value.to_string(),
            Bound::AtMost => format!("<= {value}"),
            Bound::AtLeast => format!(">= {value}"),
            Bound::Below => format!("< {value}"),
            Bound::Between => format!("{value} .. {upper}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        let mut seen = std::collections::BTreeSet::new();
        for q in Quantity::ALL {
            assert!(seen.insert(q.name()), "duplicate name {}", q.name());
            let v: Quantity = toml::from_str::<toml::Table>(&format!("q = \"{}\"", q.name()))
                .unwrap()["q"]
                .clone()
                .try_into()
                .unwrap();
            assert_eq!(v, *q);
        }
    }

    #[test]
    fn verdicts_follow_the_bound() {
        use Verdict::*;
        assert_eq!(Bound::Value.verdict(Some(1.05), 1.0, None, 0.1), Agrees);
        assert_eq!(Bound::Value.verdict(Some(1.2), 1.0, None, 0.1), Differs);
        assert_eq!(Bound::AtMost.verdict(Some(9.0), 10.0, None, 0.0), Agrees);
        assert_eq!(Bound::AtLeast.verdict(Some(9.0), 10.0, None, 0.0), Differs);
        assert_eq!(Bound::Below.verdict(Some(3.0), 3.0, None, 1e-6), Differs);
        assert_eq!(Bound::Below.verdict(Some(2.4), 3.0, None, 1e-6), Agrees);
        assert_eq!(
            Bound::Between.verdict(Some(2.0), 0.0, Some(3.0), 0.0),
            Agrees
        );
        assert_eq!(
            Bound::Between.verdict(Some(4.0), 0.0, Some(3.0), 0.0),
            Differs
        );
        assert_eq!(
            Bound::Value.verdict(Some(f64::NAN), 1.0, None, 0.1),
            Differs
        );
        assert_eq!(Bound::Value.verdict(None, 1.0, None, 0.1), NotComputed);
    }
}
