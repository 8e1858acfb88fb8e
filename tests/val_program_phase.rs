//! Prescribed-program phases of a mission (issue 16): the `tension_table` law
//! ([`TabulatedTension`]): a table sampled from a law (24) program reproduces that program with the
//! second order of linear interpolation and within the bound its tension error gives; in a mission the
//! table that copies a designed relay (27) flies the chain as the relay does; bad tables are refused
//! naming the key as written. None of the parameter sets is a paper case or the YES2-class case.

mod common;

use tether_deploy::control::laws::{Law24, TabulatedTension};
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::nominal::{NominalModel, NominalState};
use tether_deploy::params::{Earth, Orbit, SystemParams};
use tether_deploy::scenario::Scenario;

/// 60 kg and 8 kg, 0.25 kg/km, 800 km circular: not a paper case.
fn model() -> NominalModel {
    let sys = SystemParams::new(60.0, 8.0, 2.5e-4).unwrap();
    let earth = Earth::new(Earth::DEFAULT_MU, Earth::DEFAULT_RADIUS).unwrap();
    NominalModel::new(sys, Orbit::circular(earth, 800e3).unwrap())
}

/// A later phase's start: 2 km out, moving out at 0.5 m/s, off the vertical in and out of plane.
fn start() -> NominalState {
    NominalState {
        l: 2000.0,
        l_dot: 0.5,
        theta: 0.05,
        theta_dot: -1e-5,
        beta: 0.02,
        beta_dot: 0.0,
    }
}

/// The table of `n` equal intervals over [t0, t1] sampled from `p`'s own tension, shifted by `shift` N.
fn table_of(
    p: &NominalProgram<'_>,
    (t0, t1): (f64, f64),
    n: usize,
    shift: f64,
) -> TabulatedTension {
    let t: Vec<f64> = (0..=n).map(|k| (t1 - t0) * k as f64 / n as f64).collect();
    let f: Vec<f64> = t.iter().map(|tk| p.at(t0 + tk).f_n + shift).collect();
    TabulatedTension::new(t0, t, f).unwrap()
}

/// The largest |L_a - L_b|, |V_a - V_b| on a fine grid of `b`'s interval.
fn max_diff(a: &NominalProgram<'_>, b: &NominalProgram<'_>) -> (f64, f64) {
    let (t0, t1) = (b.t_start(), b.t_end());
    (0..=4000).fold((0.0, 0.0), |(el, ev), k| {
        let t = t0 + (t1 - t0) * k as f64 / 4000.0;
        let (pa, pb) = (a.at(t), b.at(t));
        (
            f64::max(el, (pa.l() - pb.l()).abs()),
            f64::max(ev, (pa.v() - pb.v()).abs()),
        )
    })
}

/// The table path against the law path: the law (24) program from a later phase's start (at t0 =
/// 12 345 s, not 0: the table's times count from its start) is sampled at its own tension F(t) with N and
/// 2N intervals over its first 3000 s, and the nominal model integrated under each table over them.
/// (Under a prescribed tension the length is unstable, growing as exp(sqrt(3) Omega t), a factor ~
/// e^5.6 over 3000 s: the law's feedback, which a table has not, is what keeps the law program's whole
/// 1e4 s stable; the window keeps the open-loop growth of the interpolation error moderate.)
///
/// - Linear interpolation misses F by at most h^2/8 max|F''|: the tension error eps_F (measured on a
///   fine grid) falls by 4 when h halves, and the program's L and V errors, linear in the tension's
///   error at this size, fall by 4 too: the observed order log2(e(h)/e(h/2)) is asserted in [1.8, 2.2]
///   (2 up to the next term of the error, which the measured eps_F order shows).
/// - The bound: the length's response to a tension perturbation is one-signed (the tension only pulls
///   the length back, through the positive kernel of L'' = 3 Omega^2 L ... - F/M), so a perturbation of
///   size eps_F moves L at most as much as the constant perturbation eps_F does; that response S eps_F
///   is measured with a third table (the same rows + eps_F) and e_L <= S eps_F is asserted.
/// - The integration tolerance (rtol 1e-10: 1e-10 of 5 km, a micrometre) is far below the errors
///   measured, so it does not blur the order.
#[test]
fn tension_table_sampled_from_law24_reproduces_its_program_at_second_order() {
    let m = model();
    let law = Law24::new(4.0, 4.0, 5000.0, m.orbit.omega(), m.sys, None, None).unwrap();
    let t0 = 12_345.0;
    let p = NominalProgram::build(
        &m,
        &law,
        &start(),
        &ProgramSpec {
            stop: StopCondition::LengthAndRate {
                l_end: 5000.0,
                delta_l: 50.0,
                delta_v: 0.01,
            },
            t0,
            t_max: t0 + 40_000.0,
            rtol: 1e-10,
        },
    )
    .unwrap();
    let t1 = t0 + 3000.0;
    assert!(p.t_end() > t1, "the law program ends at {} s", p.t_end());
    let spec = ProgramSpec {
        stop: StopCondition::Time,
        t0,
        t_max: t1,
        rtol: 1e-10,
    };
    let eps_f = |tab: &TabulatedTension| {
        (0..=4000).fold(0.0, |e: f64, k| {
            let t = t0 + (t1 - t0) * k as f64 / 4000.0;
            e.max((tab.value(t) - p.at(t).f_n).abs())
        })
    };
    let n = 32;
    let mut rows = Vec::new();
    for nn in [n, 2 * n] {
        let tab = table_of(&p, (t0, t1), nn, 0.0);
        let q = NominalProgram::build(&m, &tab, &start(), &spec).unwrap();
        let (el, ev) = max_diff(&p, &q);
        let ef = eps_f(&tab);
        // the response to the constant perturbation eps_F
        let tab_up = table_of(&p, (t0, t1), nn, ef);
        let q_up = NominalProgram::build(&m, &tab_up, &start(), &spec).unwrap();
        let (sl, _) = max_diff(&q, &q_up);
        assert!(
            el <= sl,
            "N = {nn}: L error {el} m above the bound {sl} m of eps_F = {ef} N"
        );
        // the table program follows the table itself (the law's tension is the table's)
        let last = q.last();
        assert_eq!(last.f_n, tab.value(last.t));
        rows.push((nn, ef, el, ev, sl));
    }
    let order = |a: f64, b: f64| (a / b).log2();
    let (o_f, o_l, o_v) = (
        order(rows[0].1, rows[1].1),
        order(rows[0].2, rows[1].2),
        order(rows[0].3, rows[1].3),
    );
    for (name, o) in [("eps_F", o_f), ("L", o_l), ("V", o_v)] {
        assert!(
            (1.8..=2.2).contains(&o),
            "observed order of the {name} error {o}: {rows:?}"
        );
    }
    eprintln!(
        "tension table vs law (24) program (first {:.0} s, {} -> {:.1} m): rows (N, eps_F N, e_L m, e_V m/s, bound m) = {rows:?}; orders eps_F {o_f:.3}, L {o_l:.3}, V {o_v:.3}",
        t1 - t0,
        start().l,
        p.at(t1).l()
    );
}

/// A small mission at 800 km: law (24) to 2 km, then the `phases` ([`common::small_mission`]).
fn mission_text(phases: &str) -> String {
    common::small_mission("mission", phases, "")
}

const HOLD: &str = r#"
[[phase]]
name = "hold"
law = "hold"
holding_force_N = 5.0
duration_s = 600.0
t_max_s = 600.0
"#;

/// A second method in the mission: the relay (27) designed at the phase's start (t_n from its
/// boundary-value problem, stop with L' = 0 at 5 km), then the same phase flown as a tension table that
/// copies it: F_min until t_n - 1e-6 s, a ramp to F_max at t_n, F_max after (with `L_max_km = 5`, the
/// relay's L_end, so that the chain is discretised the same). The two programs differ
/// by the ramp's impulse only (before it the right-hand sides are the same): 1e-6 s (F_max - F_min) / 2
/// = 5e-7 N s, a rate change of 7e-8 m/s on the 7 kg reduced mass, a length change of < 1e-5 m over the
/// ~50 s from t_n to the program's end, and an end time moved by ~1e-6 s (that rate change over the
/// deceleration of ~0.1 m/s^2). The chains tracking them differ by that and by the chain's integration
/// on another step sequence (the table's rows are breakpoints of the chain's integration; rtol 1e-8:
/// 5e-5 m on 5 km). Asserted: the table phase's program ends within 1e-3 s of the relay's (the program's
/// root location and rtol 1e-10, far below), the chain's length at every common sample time within
/// 1e-3 m (20 times the chain's tolerance on 5 km, for the growth over the flight) and its rate within
/// 1e-4 m/s (that length bound over the ~10 s of the mechanism's response time m/p_V: no sharper
/// a-priori bound on the rate's integration error through the chain's longitudinal oscillation).
#[test]
fn tension_table_copying_the_relay_flies_the_chain_as_the_relay() {
    let relay = r#"
[[phase]]
name = "relay"
law = "relay27"
F_min_N = 0.01
F_max_N = 1.0
L_end_km = 5.0
t_max_s = 30000.0
"#;
    let load = |phases: &str| {
        Scenario::parse("m.toml", &mission_text(phases))
            .unwrap()
            .mission()
            .unwrap()
    };
    let a = load(&format!("{HOLD}{relay}")).mission.fly(|_| {}).unwrap();
    let ra = &a.phases[2];
    let par = |name: &str| {
        ra.design
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .unwrap()
    };
    let (f_min, f_max, t_n) = (par("F_min_N"), par("F_max_N"), par("t_n_s"));
    let dt = t_n - ra.t_start;
    let table = format!(
        "\n[[phase]]\nname = \"table\"\nlaw = \"tension_table\"\nL_max_km = 5.0\nt_s = [0.0, {}, {}, {}]\ntension_N = [{f_min}, {f_min}, {f_max}, {f_max}]\nt_max_s = 30000.0\n",
        dt - 1e-6,
        dt,
        dt + 100.0
    );
    let b = load(&format!("{HOLD}{table}")).mission.fly(|_| {}).unwrap();
    let rb = &b.phases[2];
    assert_eq!(ra.t_start, rb.t_start, "the same start");
    assert!(rb.design.contains(&("rows", 4.0)), "{:?}", rb.design);
    let (pa, pb) = (ra.program_end.unwrap(), rb.program_end.unwrap());
    assert!(
        (pa - pb).abs() < 1e-3,
        "program ends: relay {pa} s, table {pb} s"
    );
    let sa = &a.run.samples[ra.samples.0..ra.samples.1];
    let sb = &b.run.samples[rb.samples.0..rb.samples.1];
    let (mut dl, mut dv, mut common) = (0.0_f64, 0.0_f64, 0);
    for s in sa {
        if let Some(q) = sb.iter().find(|q| q.t == s.t) {
            dl = dl.max((s.l - q.l).abs());
            dv = dv.max((s.v_l - q.v_l).abs());
            common += 1;
        }
    }
    assert!(common > 100, "{common} common samples");
    assert!(
        dl < 1e-3 && dv < 1e-4,
        "chain: relay vs table differ by {dl} m, {dv} m/s"
    );
    let (la, lb) = (sa.last().unwrap().l, sb.last().unwrap().l);
    eprintln!(
        "relay vs tension table: t_n = {t_n} s; program ends {pa} s vs {pb} s; chain at {common} common samples within {dl:e} m, {dv:e} m/s; end l = {la} m vs {lb} m; tracking errors {:?} vs {:?}",
        ra.max_errors, rb.max_errors
    );
}

/// Bad tables: missing, fewer than 2 rows, unequal lengths, a first time not 0, times not increasing, a
/// negative tension, a table key on another law — each an error naming the key as written
/// (`phase[1]....`, the second `[[phase]]`), never a panic.
#[test]
fn bad_tension_tables_are_refused_naming_the_key() {
    let case = |body: &str| -> String {
        let text = mission_text(&format!(
            "{HOLD}\n[[phase]]\nname = \"table\"\nt_max_s = 1000.0\n{body}\n"
        ));
        match Scenario::parse("m.toml", &text) {
            Err(e) => e.to_string(),
            Ok(sc) => match sc.mission() {
                Err(e) => e.to_string(),
                Ok(_) => "accepted".to_string(),
            },
        }
    };
    let tt = "law = \"tension_table\"\n";
    for (body, key, words) in [
        (
            format!("{tt}tension_N = [0.1, 0.2]"),
            "phase[1].t_s",
            "required",
        ),
        (
            format!("{tt}t_s = [0.0]\ntension_N = [0.1]"),
            "phase[1].t_s",
            "at least 2 rows",
        ),
        (
            format!("{tt}t_s = [0.0, 10.0, 20.0]\ntension_N = [0.1, 0.2]"),
            "phase[1].tension_N",
            "as many rows as phase[1].t_s (3 rows)",
        ),
        (
            format!("{tt}t_s = [5.0, 10.0]\ntension_N = [0.1, 0.2]"),
            "phase[1].t_s[0]",
            "must be 0 s",
        ),
        (
            format!("{tt}t_s = [0.0, 10.0, 10.0]\ntension_N = [0.1, 0.2, 0.3]"),
            "phase[1].t_s[2]",
            "strictly increase",
        ),
        (
            format!("{tt}t_s = [0.0, 10.0, 20.0]\ntension_N = [0.1, -0.2, 0.3]"),
            "phase[1].tension_N[1]",
            "[0, 10000]",
        ),
        (
            "law = \"hold\"\nholding_force_N = 5.0\nduration_s = 10.0\nt_s = [0.0, 1.0]"
                .to_string(),
            "phase[1].t_s",
            "does not apply",
        ),
        (
            "law = \"length_table\"\nt_s = [0.0, 10.0, 20.0]\nlength_m = [2000.0, 2100.0]"
                .to_string(),
            "phase[1].length_m",
            "as many rows as phase[1].t_s (3 rows)",
        ),
        (
            "law = \"length_table\"\nt_s = [0.0, 10.0]\nlength_m = [2000.0, -5.0]".to_string(),
            "phase[1].length_m[1]",
            "a tether length, m",
        ),
        (
            format!("{tt}t_s = [0.0, 10.0]\ntension_N = [0.1, 0.2]\nlength_m = [1.0, 2.0]"),
            "phase[1].length_m",
            "does not apply",
        ),
        (
            format!("{tt}t_s = [0.0, 10.0]\ntension_N = [0.1, 0.2]\nF_N = 1.0"),
            "phase[1].F_N",
            "does not apply",
        ),
    ] {
        let m = case(&body);
        assert!(
            m.contains(&format!("`{key}`")) && m.contains(words),
            "{body}: {m}"
        );
    }
    // a good table is accepted, its end the program's end by default (or end_extra_s)
    let ok = case(&format!(
        "{tt}t_s = [0.0, 10.0]\ntension_N = [0.1, 0.2]\nend_extra_s = 5.0"
    ));
    assert_eq!(ok, "accepted");
}

/// The length table's inverse dynamics in a known case: a constant length hanging at the local vertical
/// at rest needs the equilibrium tension of (20), F = 3 v_e(L) Omega^2 L (the balance law (24) is built
/// on), to rounding (two evaluations of (20) and a division: 1e-12 relative).
#[test]
fn length_table_at_rest_on_the_vertical_needs_the_equilibrium_tension() {
    use tether_deploy::control::laws::{PrescribedLength, TensionLaw};
    use tether_deploy::nominal::coefficients::v_e;
    let m = model();
    for l in [800.0, 3000.0, 20_000.0] {
        let law = PrescribedLength::new(m, 500.0, vec![0.0, 1000.0], vec![l, l], None).unwrap();
        let y = [l, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let f = law.tension(law.initial_mode(700.0, &y), 700.0, &y);
        let om = m.orbit.omega();
        let exact = 3.0 * v_e(&m.sys, l) * om * om * l;
        assert!(
            ((f - exact) / exact).abs() < 1e-12,
            "L = {l} m: {f} N vs {exact} N"
        );
    }
}

/// The round trip: the nominal model integrated under the inverse-dynamics tension of a length table
/// (from an off-vertical, out-of-plane start: theta, beta and their rates evolve freely) follows the
/// table's L(t) and L'(t). Under that tension L'' is the table's own at every state, so the length is a
/// double integrator of the prescribed L'': neutral, its integration errors add rather than grow (unlike
/// a prescribed tension's, see above); at rtol 1e-10 on 4 km over ~100 steps a few 1e-5 m. Asserted:
/// 1e-3 m and 1e-6 m/s (the rate's error is the length's over the steps' ~100 s); and the monotone
/// interpolant keeps L' >= 0 on non-decreasing rows (to the same 1e-6 m/s).
#[test]
fn length_table_round_trip_follows_the_prescribed_length() {
    use tether_deploy::control::laws::PrescribedLength;
    let m = model();
    let t0 = 4321.0;
    let t = vec![0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0];
    let l = vec![2000.0, 2100.0, 2500.0, 3200.0, 3800.0, 4000.0, 4000.0];
    let law = PrescribedLength::new(m, t0, t, l, None).unwrap();
    let (l0, v0, _) = law.length(t0);
    let s0 = NominalState {
        l: l0,
        l_dot: v0,
        ..start()
    };
    let p = NominalProgram::build(
        &m,
        &law,
        &s0,
        &ProgramSpec {
            stop: StopCondition::Time,
            t0,
            t_max: law.t_end(),
            rtol: 1e-10,
        },
    )
    .unwrap();
    let (mut el, mut ev, mut vmin, mut fmin, mut fmax) =
        (0.0_f64, 0.0_f64, f64::INFINITY, f64::INFINITY, 0.0_f64);
    for k in 0..=6000 {
        let tk = t0 + 3000.0 * k as f64 / 6000.0;
        let q = p.at(tk);
        let (ls, vs, _) = law.length(tk);
        el = el.max((q.l() - ls).abs());
        ev = ev.max((q.v() - vs).abs());
        vmin = vmin.min(vs);
        fmin = fmin.min(q.f_n);
        fmax = fmax.max(q.f_n);
    }
    assert!(el < 1e-3 && ev < 1e-6, "round trip: {el} m, {ev} m/s");
    assert!(vmin >= -1e-6, "the table's rate goes to {vmin} m/s");
    let theta_end = p.last().y[2];
    eprintln!(
        "length table round trip: |L - L_table| <= {el:e} m, |V - V_table| <= {ev:e} m/s; tension {fmin:.4} .. {fmax:.4} N; theta {:.3} -> {:.3} deg; {} steps",
        start().theta.to_degrees(),
        theta_end.to_degrees(),
        p.steps
    );
}

/// A length-table phase in a mission: the table starts at the chain's length after the hold (read from
/// a first flight) at rest (the first slope is the chain's rate, 0 after the hold), the chain tracks the
/// program and ends within 1 % of the table's last length (as the relay phase of `val_mission`), its
/// largest length error against the program below 1 m (0.1 % of the 2.5 km deployed, the tolerance of
/// the table's first length); a first length 25 % off, or a table that needs a push, is an error
/// naming `phase[1].length_m[0]` / `phase[1].length_m`.
#[test]
fn length_table_phase_flies_and_bad_length_tables_are_refused() {
    let fly = |phases: &str| {
        Scenario::parse("m.toml", &mission_text(phases))
            .map_err(|e| e.to_string())
            .and_then(|s| s.mission().map_err(|e| e.to_string()))
            .and_then(|m| m.mission.fly(|_| {}).map_err(|e| e.to_string()))
    };
    let hold = fly(HOLD).unwrap();
    let l1 = hold.run.samples.last().unwrap().l;
    let table = |ls: &[f64]| {
        let ls: Vec<String> = ls.iter().map(|x| format!("{x}")).collect();
        format!(
            "{HOLD}\n[[phase]]\nname = \"length table\"\nlaw = \"length_table\"\nt_s = [0.0, 1000.0, 2000.0, 3000.0, 4000.0, 5000.0]\nlength_m = [{}]\nt_max_s = 6000.0\n",
            ls.join(", ")
        )
    };
    let rows = [
        l1,
        l1 + 150.0,
        l1 + 800.0,
        l1 + 1800.0,
        l1 + 2400.0,
        l1 + 2500.0,
    ];
    let mr = fly(&table(&rows)).unwrap();
    let ph = &mr.phases[2];
    let end = mr.run.samples[ph.samples.1 - 1].l;
    assert!(
        (end - rows[5]).abs() < 0.01 * rows[5],
        "the chain ends at {end} m, the table at {} m",
        rows[5]
    );
    assert!(ph.max_errors.0 < 1.0, "tracking errors {:?}", ph.max_errors);
    eprintln!(
        "length-table phase: start {l1} m, end {end} m (table {} m); tracking errors {:?}; design {:?}",
        rows[5], ph.max_errors, ph.design
    );
    let far = fly(&table(&[
        1.25 * l1,
        1.3 * l1,
        1.4 * l1,
        1.5 * l1,
        1.6 * l1,
        1.7 * l1,
    ]))
    .map(|_| "accepted")
    .unwrap_err();
    assert!(
        far.contains("`phase[1].length_m[0]`") && far.contains("within"),
        "{far}"
    );
    // 5 km in the first 1000 s from rest: L'' = 6 x 5 m/s / 1000 s = 0.03 m/s^2 at the start, above the
    // gravity gradient's 3 Omega^2 L = 6.4e-3 m/s^2 at 2 km: a push
    let push = fly(&table(&[
        l1,
        l1 + 5000.0,
        l1 + 5100.0,
        l1 + 5200.0,
        l1 + 5300.0,
        l1 + 5400.0,
    ]))
    .map(|_| "accepted")
    .unwrap_err();
    assert!(
        push.contains("`phase[1].length_m`") && push.contains("only pulls"),
        "{push}"
    );
    eprintln!("refused: {far}\nrefused: {push}");
}
