//! Axis ranges: fitted to the data with padding, or explicit; linear or logarithmic (in decades);
//! widened for equal aspect.

use super::raster::Pt;
use super::{Figure, PlotError};

/// The `(x, y)` axis ranges, each `(lo, hi)`.
pub(super) type Ranges = ((f64, f64), (f64, f64));

/// Finite `(lo, hi)` with `lo < hi`, widened when degenerate.
fn widen_degenerate(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.05 };
        (lo - half, hi + half)
    }
}

/// As [`widen_degenerate`] for a logarithmic axis (`lo`, `hi` in decades): a single value gets
/// half a decade on either side.
fn widen_degenerate_log(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

/// `(lo, hi)` in axis units with 5 % padding on both sides (widened when degenerate).
fn padded(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else if log {
        widen_degenerate_log(lo, hi)
    } else {
        widen_degenerate(lo, hi)
    }
}

/// A data coordinate in axis units: itself on a linear axis, its decimal logarithm on a
/// logarithmic one (NaN, i.e. "no point", when it is not positive there).
pub(super) fn to_axis(v: f64, log: bool) -> f64 {
    if !log {
        v
    } else if v > 0.0 {
        v.log10()
    } else {
        f64::NAN
    }
}

/// A data point in axis units (see [`to_axis`]).
pub(super) fn point_to_axis(fig: &Figure, (x, y): Pt) -> Pt {
    (to_axis(x, fig.log_x), to_axis(y, fig.log_y))
}

/// An explicit range (data units) in axis units, checked and widened when degenerate.
fn explicit_range(r: (f64, f64), axis: &str, log: bool) -> Result<(f64, f64), PlotError> {
    let (a, b) = r;
    if !a.is_finite() || !b.is_finite() {
        return Err(PlotError::InvalidInput(format!(
            "{axis}_range ({a}, {b}) is not finite"
        )));
    }
    if !log {
        return Ok(widen_degenerate(a.min(b), a.max(b)));
    }
    if a <= 0.0 || b <= 0.0 {
        return Err(PlotError::InvalidInput(format!(
            "{axis}_range ({a}, {b}) is not positive, as a logarithmic axis needs"
        )));
    }
    let (la, lb) = (a.log10(), b.log10());
    Ok(widen_degenerate_log(la.min(lb), la.max(lb)))
}

/// The axis ranges of a figure before the equal-aspect correction, in axis units (decades on a
/// logarithmic axis).
pub(super) fn data_ranges(fig: &Figure) -> Result<Ranges, PlotError> {
    let xr = fig
        .x_range
        .map(|r| explicit_range(r, "x", fig.log_x))
        .transpose()?;
    let yr = fig
        .y_range
        .map(|r| explicit_range(r, "y", fig.log_y))
        .transpose()?;
    let finite: Vec<(f64, f64)> = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(fig.markers.iter().map(|m| (m.x, m.y)))
        .chain(fig.regions.iter().flat_map(|r| r.corners()))
        .map(|p| point_to_axis(fig, p))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.is_empty() {
        return Err(PlotError::NoData {
            title: fig.title.clone(),
        });
    }
    let bounds = |pts: &mut dyn Iterator<Item = f64>| {
        pts.fold(None, |acc: Option<(f64, f64)>, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
    };
    // With one axis fixed, fit the other to the points that are visible on the fixed one.
    let fit = |fixed: Option<(f64, f64)>,
               fixed_of: fn(&(f64, f64)) -> f64,
               free_of: fn(&(f64, f64)) -> f64,
               log: bool| {
        let visible = fixed.and_then(|(lo, hi)| {
            bounds(
                &mut finite
                    .iter()
                    .filter(|p| (lo..=hi).contains(&fixed_of(p)))
                    .map(free_of),
            )
        });
        let (lo, hi) = visible
            .or_else(|| bounds(&mut finite.iter().map(free_of)))
            .expect("finite is not empty");
        padded(lo, hi, log)
    };
    let x = match xr {
        Some(r) => r,
        None => fit(yr, |p| p.1, |p| p.0, fig.log_x),
    };
    let y = match yr {
        Some(r) => r,
        None => fit(xr, |p| p.0, |p| p.1, fig.log_y),
    };
    Ok((x, y))
}

/// Widens the shorter range about its centre so that both axes have the same units per pixel.
pub(super) fn equalize(
    x: (f64, f64),
    y: (f64, f64),
    px_w: f64,
    px_h: f64,
) -> ((f64, f64), (f64, f64)) {
    let px_w = px_w.max(1.0);
    let px_h = px_h.max(1.0);
    let s = ((x.1 - x.0) / px_w).max((y.1 - y.0) / px_h);
    let about = |r: (f64, f64), px: f64| {
        let c = 0.5 * (r.0 + r.1);
        let half = 0.5 * s * px;
        (c - half, c + half)
    };
    (about(x, px_w), about(y, px_h))
}
