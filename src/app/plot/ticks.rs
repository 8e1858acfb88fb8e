//! Ticks and tick labels: linear ticks (what plotters picks), logarithmic ticks at powers of ten or
//! their 1-2-5 multiples, and the compact number format of the labels.

use plotters::coord::ranged1d::{BoldPoints, Ranged};
use plotters::coord::types::RangedCoordf64;

use super::text::TextFont;
use super::TICK_PX;

/// Formats `v` compactly with at most `sig_digits` significant digits (at least 1): fixed notation
/// for magnitudes from 0.001 to below 100000 with trailing zeros removed (`-12000`, `0.25`, `3.142`),
/// scientific notation otherwise (`1.5e5`, `2e-6`). Non-finite values print as Rust prints them.
pub fn format_number(v: f64, sig_digits: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let sig = sig_digits.clamp(1, 17);
    let sci = format!("{:.*e}", sig - 1, v);
    let (mantissa, exp) = sci.split_once('e').expect("LowerExp output contains 'e'");
    let exp: i32 = exp.parse().expect("LowerExp exponent is an integer");
    if (-3..=4).contains(&exp) {
        let decimals = (sig as i32 - 1 - exp).max(0) as usize;
        let s = trim_zeros(&format!("{v:.decimals$}"));
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    } else {
        format!("{}e{exp}", trim_zeros(mantissa))
    }
}

/// Removes trailing zeros (and then a trailing point) after a decimal point.
fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Significant digits that tick labels need: 4, or more when the step is small against the values
/// (so that neighbouring labels never print the same).
fn tick_sig_digits(ticks: &[f64]) -> (f64, usize) {
    let step = if ticks.len() >= 2 {
        (ticks[1] - ticks[0]).abs()
    } else {
        0.0
    };
    let max_abs = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if step <= 0.0 || max_abs <= 0.0 || !step.is_finite() {
        return (step, 4);
    }
    let digits = max_abs.log10().floor() - step.log10().floor() + 2.0;
    (step, (digits.max(4.0) as usize).min(12))
}

/// Formats one tick value, snapping rounding noise around zero.
fn format_tick(v: f64, step: f64, sig: usize) -> String {
    let v = if v.abs() <= step * 1e-9 { 0.0 } else { v };
    format_number(v, sig)
}

pub(super) fn ticks(range: (f64, f64), max_count: usize) -> Vec<f64> {
    let coord: RangedCoordf64 = (range.0..range.1).into();
    coord.key_points(BoldPoints(max_count.max(2)))
}

pub(super) fn tick_labels(range: (f64, f64), max_count: usize) -> Vec<String> {
    axis_labels(&ticks(range, max_count))
}

/// The ticks of one axis, positions in axis units (decades on a logarithmic axis).
#[derive(Debug, Clone)]
pub(super) struct AxisTicks {
    /// Labelled ticks (bold grid lines).
    pub major: Vec<f64>,
    /// The labels of `major`.
    pub labels: Vec<String>,
    /// Unlabelled minor ticks (light grid lines); only logarithmic axes have them.
    pub minor: Vec<f64>,
}

/// plotters' ticks for a linear axis (what its mesh uses for `max_count` labels).
pub(super) fn linear_ticks(range: (f64, f64), max_count: usize) -> AxisTicks {
    let major = ticks(range, max_count);
    AxisTicks {
        labels: axis_labels(&major),
        major,
        minor: Vec::new(),
    }
}

/// `v` in scientific notation with a trimmed mantissa (`2e-3`, `1.5e4`, `1e0`).
fn sci_number(v: f64) -> String {
    let sci = format!("{v:.3e}");
    let (mantissa, exp) = sci.split_once('e').expect("LowerExp output contains 'e'");
    format!("{}e{exp}", trim_zeros(mantissa))
}

/// Labels for tick values of a logarithmic axis. Powers of ten (`decades`) are written in
/// scientific notation (`1e-3`, `1e0`, `1e2`) unless fixed notation is no longer for every label
/// of the axis (`0.1`, `1`, `10`); other values as on linear axes (`200`, `0.005`), all scientific
/// when one of them has to be.
fn log_labels(values: &[f64], decades: bool) -> Vec<String> {
    let plain: Vec<String> = values.iter().map(|&v| format_number(v, 4)).collect();
    let sci = || values.iter().map(|&v| sci_number(v)).collect::<Vec<_>>();
    if plain.iter().any(|l| l.contains('e')) {
        return sci();
    }
    if !decades {
        return plain;
    }
    let sci = sci();
    let longest = |ls: &[String]| ls.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    if longest(&plain) <= longest(&sci) {
        plain
    } else {
        sci
    }
}

/// Ticks for a logarithmic axis spanning `range` decades (the exponents of ten).
///
/// Labels go at powers of ten, every `m`-th one when there are more than `max_count` of them
/// (minor ticks at the 2..9 multiples when `m` is 1, else at the unlabelled powers, or at every
/// `m / 5`-th one for large `m`). An axis with at most two powers of ten inside is labelled at 1, 2
/// and 5 (or 1 and 3) times them when that gives three labels or more, the other integer multiples
/// then being minor ticks; with fewer than two powers inside, at 1..9 times them or else at linear
/// ticks in data units. `fits` says whether a candidate set of positions and labels can be drawn
/// without the labels touching; only candidates that fit are taken (unless none does).
pub(super) fn log_ticks(
    range: (f64, f64),
    max_count: usize,
    fits: impl Fn(&[f64], &[String]) -> bool,
) -> AxisTicks {
    let (a, b) = range;
    let eps = 1e-9 * (b - a).abs().max(1.0);
    let inside = |t: f64| t >= a - eps && t <= b + eps;
    let max_count = max_count.max(2);
    let ok = |t: &AxisTicks, min: usize| {
        t.major.len() >= min && t.major.len() <= max_count && fits(&t.major, &t.labels)
    };
    // The powers of ten inside the axis: 10^k0 ..= 10^k1.
    let (k0, k1) = ((a - eps).ceil() as i64, (b + eps).floor() as i64);
    let count = k1 - k0 + 1;

    // Integer multiples of the powers of ten (all those that touch the axis).
    let (d0, d1) = ((a - eps).floor() as i64, (b + eps).ceil() as i64);
    let multiples = |set: &[u32]| -> Vec<(f64, f64)> {
        (d0..=d1)
            .flat_map(|k| {
                set.iter().map(move |&j| {
                    (
                        k as f64 + f64::from(j).log10(),
                        f64::from(j) * 10f64.powi(k as i32),
                    )
                })
            })
            .filter(|&(t, _)| inside(t))
            .collect()
    };
    const ALL: [u32; 9] = [1, 2, 3, 4, 5, 6, 7, 8, 9];
    let multiple_ticks = |set: &[u32]| {
        let picked = multiples(set);
        let major: Vec<f64> = picked.iter().map(|p| p.0).collect();
        let values: Vec<f64> = picked.iter().map(|p| p.1).collect();
        let minor = multiples(&ALL)
            .into_iter()
            .map(|p| p.0)
            .filter(|t| !major.iter().any(|m| (m - t).abs() <= eps))
            .collect();
        AxisTicks {
            labels: log_labels(&values, false),
            major,
            minor,
        }
    };
    if count <= 2 {
        // Few powers of ten: more labels at 1-2-5 (or 1-3) multiples, if they fit.
        for set in [&[1, 2, 5][..], &[1, 3][..]] {
            let t = multiple_ticks(set);
            if ok(&t, 3) {
                return t;
            }
        }
    }
    if count >= 2 {
        let nice = [1, 2, 3, 5, 10, 20, 25, 50, 100];
        let pick = |m: i64| -> Vec<f64> {
            (k0..=k1)
                .filter(|k| k.rem_euclid(m) == 0)
                .map(|k| k as f64)
                .collect()
        };
        let decade_ticks = |m: i64, major: Vec<f64>| {
            let values: Vec<f64> = major.iter().map(|&k| 10f64.powf(k)).collect();
            let minor = if m == 1 {
                (k0 - 1..=k1)
                    .flat_map(|k| (2..=9).map(move |j| k as f64 + f64::from(j).log10()))
                    .filter(|&t| inside(t))
                    .collect()
            } else {
                let step = if m <= 5 { 1 } else { (m / 5).max(1) };
                (k0..=k1)
                    .filter(|k| k.rem_euclid(step) == 0)
                    .map(|k| k as f64)
                    .filter(|k| !major.contains(k))
                    .collect()
            };
            AxisTicks {
                labels: log_labels(&values, true),
                major,
                minor,
            }
        };
        return nice
            .into_iter()
            .chain(1..=count)
            .filter(|&m| m <= count)
            .map(|m| decade_ticks(m, pick(m)))
            .find(|t| ok(t, 2))
            .unwrap_or_else(|| decade_ticks(count - 1, vec![k0 as f64, k1 as f64]));
    }

    // Fewer than two powers of ten inside: 1..9 times them, or linear ticks in data units for a
    // very short span (e.g. 3 to 4, or 101 to 104).
    let values: Vec<f64> = ticks((10f64.powf(a), 10f64.powf(b)), max_count)
        .into_iter()
        .filter(|&v| v > 0.0)
        .collect();
    let linear = AxisTicks {
        major: values.iter().map(|v| v.log10()).collect(),
        labels: axis_labels(&values),
        minor: Vec::new(),
    };
    let mut candidates = vec![multiple_ticks(&[1, 2, 5]), multiple_ticks(&ALL), linear];
    // The first candidate that fits with three labels or more, else with two.
    let pick = (0..candidates.len())
        .find(|&i| ok(&candidates[i], 3))
        .or_else(|| (0..candidates.len()).find(|&i| ok(&candidates[i], 2)))
        .unwrap_or(candidates.len() - 1);
    candidates.swap_remove(pick)
}

/// Labels for the tick values of one axis: compact (see [`format_number`]), and in fixed notation
/// all with the same number of decimals ("0.0, 0.5, 1.0" rather than "0, 0.5, 1").
pub(super) fn axis_labels(ticks: &[f64]) -> Vec<String> {
    let (step, sig) = tick_sig_digits(ticks);
    let labels: Vec<String> = ticks.iter().map(|&v| format_tick(v, step, sig)).collect();
    if labels.iter().any(|l| l.contains(['e', 'N', 'i'])) {
        return labels;
    }
    let decimals = labels
        .iter()
        .map(|l| l.split_once('.').map_or(0, |(_, d)| d.len()))
        .max()
        .unwrap_or(0);
    if decimals == 0 {
        return labels;
    }
    ticks
        .iter()
        .map(|&v| {
            let v = if v.abs() <= step * 1e-9 { 0.0 } else { v };
            let l = format!("{v:.decimals$}");
            match l.strip_prefix('-') {
                Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
                _ => l,
            }
        })
        .collect()
}

/// Ticks for a logarithmic horizontal axis of `len` px: labels at least 12 px apart.
pub(super) fn log_x_ticks(
    fm: &TextFont,
    range: (f64, f64),
    max_count: usize,
    len: f64,
) -> AxisTicks {
    let scale = len.max(1.0) / (range.1 - range.0);
    log_ticks(range, max_count, |at, labels| {
        at.windows(2).zip(labels.windows(2)).all(|(t, l)| {
            let half = 0.5 * (fm.width(&l[0], TICK_PX) + fm.width(&l[1], TICK_PX));
            (t[1] - t[0]) * scale >= half + 12.0
        })
    })
}

/// Ticks for a logarithmic vertical axis of `len` px: labels at least 16 px apart.
pub(super) fn log_y_ticks(
    fm: &TextFont,
    range: (f64, f64),
    max_count: usize,
    len: f64,
) -> AxisTicks {
    let scale = len.max(1.0) / (range.1 - range.0);
    let need = fm.cap(TICK_PX) + 16.0;
    log_ticks(range, max_count, |at, _| {
        at.windows(2).all(|t| (t[1] - t[0]) * scale >= need)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative tolerance for "a tick is an integer multiple of its step": the ticks are computed
    /// as `k * step` in floating point, so only rounding (a few ulps) separates them from it.
    const ROUND_REL_TOL: f64 = 1e-9;

    /// Whether `step` is 1, 2 or 5 (or 2.5, which plotters uses) times a power of ten.
    fn is_round_step(step: f64) -> bool {
        let mag = 10f64.powf(step.log10().floor());
        [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .any(|m| (step / mag - m).abs() <= ROUND_REL_TOL * m)
    }

    #[test]
    fn linear_ticks_are_round_multiples_of_a_round_step() {
        for &(lo, hi) in &[
            (0.0, 1.0),
            (-3.7, 12.2),
            (1000.0, 1000.0004),
            (-12000.0, 9000.0),
            (3.0e-7, 9.1e-6),
            (0.5, 12.0),
        ] {
            for n in [3, 5, 8, 12] {
                let t = ticks((lo, hi), n);
                // plotters may give a single tick when asked for as few as three
                assert!(
                    t.len() >= if n >= 5 { 2 } else { 1 },
                    "{lo}..{hi}, {n}: {t:?}"
                );
                if t.len() < 2 {
                    continue;
                }
                let step = t[1] - t[0];
                assert!(is_round_step(step), "step {step} of {t:?}");
                for &v in &t {
                    assert!((lo..=hi).contains(&v), "{v} outside {lo}..{hi}");
                    let k = v / step;
                    assert!(
                        (k - k.round()).abs() <= ROUND_REL_TOL * k.abs().max(1.0),
                        "{v} is not a multiple of {step}"
                    );
                }
                let labels = axis_labels(&t);
                let mut uniq = labels.clone();
                uniq.dedup();
                assert_eq!(uniq.len(), labels.len(), "repeated labels {labels:?}");
            }
        }
    }

    #[test]
    fn log_ticks_are_powers_of_ten_or_their_round_multiples() {
        let fits = |_: &[f64], _: &[String]| true;
        // Six decades: labels at powers of ten.
        let t = log_ticks((-2.1, 4.05), 8, fits);
        for &k in &t.major {
            assert!((k - k.round()).abs() < 1e-12, "{k} is not a power of ten");
        }
        assert_eq!(t.labels.len(), t.major.len());
        // Under two decades: 1, 2, 5 times the powers.
        let t = log_ticks((0.1, 1.6), 8, fits);
        for &k in &t.major {
            let m = 10f64.powf(k - k.floor());
            assert!(
                [1.0, 2.0, 3.0, 5.0].iter().any(|r| (m - r).abs() < 1e-9),
                "{} is not a round multiple of a power of ten",
                10f64.powf(k)
            );
        }
    }

    #[test]
    fn numbers_are_compact() {
        assert_eq!(format_number(-12000.0, 4), "-12000");
        assert_eq!(format_number(0.25, 4), "0.25");
        assert_eq!(format_number(150000.0, 4), "1.5e5");
        assert_eq!(axis_labels(&[0.0, 0.5, 1.0]), ["0.0", "0.5", "1.0"]);
    }
}
