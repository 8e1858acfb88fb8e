//! The report's verdicts are computed from the paper's value, the bound and the tolerance in the data
//! files: editing a paper value in a copy of the files flips the verdict in the generated report.

mod common;

use std::path::Path;
use tether_deploy::app::nominal::NominalResult;
use tether_deploy::app::report::scenario_section;
use tether_deploy::scenario::Scenario;

/// The report row of `quantity` in a markdown section.
fn row<'a>(md: &'a str, quantity: &str) -> &'a str {
    md.lines()
        .find(|l| l.starts_with(&format!("| `{quantity}`")))
        .unwrap_or_else(|| panic!("no row for {quantity} in\n{md}"))
}

#[test]
fn val_report_verdict_flips_with_the_paper_value() {
    // the relay case's end time: 1.5 h, ours 1.46 h, tolerance 0.05 h -> agrees; a paper value of 1.3 h
    // with the same tolerance must differ, and the row must say so
    let path = common::case_path("relay27_fig4.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let section = |text: &str| {
        let sc = Scenario::parse(&path.display().to_string(), text).unwrap();
        let ns = sc.nominal().unwrap();
        let r = NominalResult::run(&ns).unwrap();
        scenario_section(&sc, text, &r.quantities, false).unwrap()
    };
    let before = section(&text);
    assert!(
        row(&before, "end_time_h").contains("| agrees |"),
        "{}",
        row(&before, "end_time_h")
    );
    let edited = text.replacen(
        "quantity = \"end_time_h\"\nvalue = 1.5",
        "quantity = \"end_time_h\"\nvalue = 1.3",
        1,
    );
    assert_ne!(edited, text, "the edit applies");
    let after = section(&edited);
    assert!(
        row(&after, "end_time_h").contains("**differs** (no entry yet)"),
        "{}",
        row(&after, "end_time_h")
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let q = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap();
        }
    }
}

#[test]
fn val_report_reproduce_verdict_flips_in_a_copy_of_the_claims() {
    // `reproduce --no-studies` on a copy of paper-cases/ (without the tuning scenario): the design claim
    // a* = 3 in the weightless limit agrees; edited to 4 it differs, in the REPORT.md written
    let dir = common::tmp("val_report_reproduce_flip");
    let cases = dir.join("cases");
    copy_dir(&common::case_path(""), &cases);
    let run = |tag: &str| {
        let (figs, val) = (
            dir.join(format!("fig_{tag}")),
            dir.join(format!("val_{tag}")),
        );
        let o = std::process::Command::new(common::bin())
            .args(["reproduce", "--no-studies", "--no-sensitivity", "--cases"])
            .arg(&cases)
            .arg("--figures")
            .arg(&figs)
            .arg("--validation")
            .arg(&val)
            // no missions (their flight times would differ between the two reports)
            .arg("--missions")
            .arg(dir.join("no_missions"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(val.join("REPORT.md")).unwrap()
    };
    let before = run("before");
    assert!(row(&before, "a_star_weightless_massive_base").contains("| agrees |"));
    let claims = cases.join("claims").join("design.toml");
    let text = std::fs::read_to_string(&claims).unwrap();
    let edited = text.replacen(
        "quantity = \"a_star_weightless_massive_base\"\nvalue = 3.0",
        "quantity = \"a_star_weightless_massive_base\"\nvalue = 4.0",
        1,
    );
    assert_ne!(edited, text, "the edit applies");
    std::fs::write(&claims, edited).unwrap();
    let after = run("after");
    assert!(
        row(&after, "a_star_weightless_massive_base").contains("**differs** (no entry yet)"),
        "{}",
        row(&after, "a_star_weightless_massive_base")
    );
    // everything else of the report is unchanged
    let others = |md: &str| -> Vec<String> {
        md.lines()
            .filter(|l| !l.starts_with("| `a_star_weightless_massive_base`"))
            .map(String::from)
            .collect()
    };
    assert_eq!(others(&before), others(&after));
}

#[test]
fn val_report_design_claims_agree_or_differ_as_their_entries_say() {
    // every claim of paper-cases/claims/design.toml: without a discrepancy entry it agrees, with one it
    // differs (or has no solution), in the design section reproduce writes
    use tether_deploy::scenario::claims::Claims;
    let claims = Claims::load(&common::case_path("claims/design.toml")).unwrap();
    let law24 = common::nominal(&claims.file.cases[0]);
    let relay = common::nominal(&claims.file.cases[1]);
    let (md, _, _) =
        tether_deploy::app::report::design_section(&claims, ("law24", &law24), ("relay", &relay))
            .unwrap();
    for c in &claims.file.paper {
        let r = row(&md, c.quantity.name());
        match &c.discrepancy {
            None => assert!(r.contains("| agrees |"), "{r}"),
            Some(d) => assert!(
                r.contains(&format!("**differs**: see ERRATA {d}"))
                    || r.contains(&format!("**not computed**: see ERRATA {d}")),
                "{r}"
            ),
        }
    }
}
