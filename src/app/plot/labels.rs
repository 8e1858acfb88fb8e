//! Labelled markers and notes, placed clear of the data.
//!
//! A marker is a dark dot with a white rim. Its label is tried at positions around the dot, nearest
//! first, and goes to the first one where it covers no "ink" (the coverage of the series drawn
//! before it, of the marker dots and of the labels already placed); if every position covers some,
//! to the one that covers the least. Labels further than the first ring get a thin leader line to
//! their dot. Each label sits on a light white backing so it stays legible over grid lines and
//! filled regions. Notes are plain text centred where they are put.

use plotters::prelude::*;

use super::panel::PixelMap;
use super::raster::{Area, Coverage, Pt};
use super::text::{HAlign, TextFont, TextSpec, VAlign};
use super::{Figure, MARKER_PX};

/// Radius of the white rim of a marker dot, px.
const RIM_R: f64 = 6.5;
/// Radius of a marker dot, px.
const DOT_R: f64 = 4.5;
/// Space kept between a label's text and the ink around it (and its backing's margin), px.
const CLEAR: f64 = 3.0;
/// A candidate position with at most this much ink (in pixels of full coverage) counts as free: a
/// few pixels of anti-aliased fringe of a line passing nearby.
const FREE_INK: f64 = 1.0;
/// Opacity of the white backing behind a label.
const BACKING: f64 = 0.85;

/// The candidate boxes `(x0, y0, x1, y1)` for a label of `w` by `h` px at the dot `p`, in order of
/// preference: upper right, lower right, upper left, lower left, right, left, above, below; then
/// the same two rings further out. The first ring is where a label always went before.
fn candidates(p: Pt, w: f64, h: f64) -> Vec<((f64, f64, f64, f64), bool)> {
    let mut out = Vec::new();
    for ring in 0..3 {
        let k = f64::from(ring);
        // Horizontal offset of the text from the dot, and the vertical offsets above and below.
        let (dx, up, down) = (8.0 + 16.0 * k, 6.0 + 12.0 * k, 9.0 + 12.0 * k);
        let placed = [
            (p.0 + dx, p.1 - up - h),
            (p.0 + dx, p.1 + down),
            (p.0 - dx - w, p.1 - up - h),
            (p.0 - dx - w, p.1 + down),
            (p.0 + dx + 2.0, p.1 - 0.5 * h),
            (p.0 - dx - 2.0 - w, p.1 - 0.5 * h),
            (p.0 - 0.5 * w, p.1 - up - 4.0 - h),
            (p.0 - 0.5 * w, p.1 + down + 4.0),
        ];
        for (x0, y0) in placed {
            out.push(((x0, y0, x0 + w, y0 + h), ring > 0));
        }
    }
    out
}

/// The number of pixel centres within `r` of `c` that lie in the box `(x0, y0, x1, y1)`.
fn disc_pixels_in(c: Pt, r: f64, (x0, y0, x1, y1): (f64, f64, f64, f64)) -> f64 {
    let (i0, i1) = ((c.0 - r).max(x0).ceil(), (c.0 + r).min(x1).floor());
    let (j0, j1) = ((c.1 - r).max(y0).ceil(), (c.1 + r).min(y1).floor());
    let mut n = 0.0;
    let mut j = j0;
    while j <= j1 {
        let mut i = i0;
        while i <= i1 {
            if (i - c.0).hypot(j - c.1) <= r {
                n += 1.0;
            }
            i += 1.0;
        }
        j += 1.0;
    }
    n
}

/// Draws the figure's markers (dots and labels) onto `plot`, keeping the labels clear of `ink`
/// (the series' coverage), of the other dots and of each other; the labels and leaders are added to
/// `ink` as they are placed.
pub(super) fn draw_markers(
    plot: &Area<'_>,
    fm: &TextFont,
    fig: &Figure,
    map: &PixelMap,
    ink: &mut Coverage,
) -> Result<(), String> {
    let (pw, ph) = plot.dim_in_pixel();
    let label_h = fm.line_height(MARKER_PX);
    let shown: Vec<(Pt, &str)> = fig
        .markers
        .iter()
        .map(|m| (map.px((m.x, m.y)), m.label.as_str()))
        .filter(|(p, _)| map.inside(*p))
        .collect();
    // All dots first, so that no label covers a later dot.
    for &(p, _) in &shown {
        let mut rim = Coverage::new(pw, ph);
        rim.segment(p, p, RIM_R);
        rim.blit(plot, WHITE, 1.0)?;
        let mut dot = Coverage::new(pw, ph);
        dot.segment(p, p, DOT_R);
        dot.blit(plot, RGBColor(20, 20, 20), 1.0)?;
    }
    for (k, &(p, label)) in shown.iter().enumerate() {
        if label.is_empty() {
            continue;
        }
        let tw = fm.width(label, MARKER_PX);
        let fits = |b: &(f64, f64, f64, f64)| {
            b.0 >= 2.0 && b.1 >= 2.0 && b.2 <= map.span_w - 2.0 && b.3 <= map.span_h - 2.0
        };
        let cands = candidates(p, tw, label_h);
        // The ink in the box with its margin: the series and the labels placed so far, and the
        // other markers' dots (a label starts just outside its own dot's rim).
        let ink_of = |b: &(f64, f64, f64, f64)| {
            let (x0, y0, x1, y1) = (b.0 - CLEAR, b.1 - CLEAR, b.2 + CLEAR, b.3 + CLEAR);
            let dots: f64 = shown
                .iter()
                .enumerate()
                .filter(|&(m, _)| m != k)
                .map(|(_, &(q, _))| disc_pixels_in(q, RIM_R, (x0, y0, x1, y1)))
                .sum();
            ink.sum_in(x0, y0, x1, y1) + dots
        };
        let scored: Vec<(usize, f64)> = cands
            .iter()
            .enumerate()
            .filter(|(_, (b, _))| fits(b))
            .map(|(i, (b, _))| (i, ink_of(b)))
            .collect();
        let pick = scored
            .iter()
            .find(|(_, s)| *s <= FREE_INK)
            .or_else(|| {
                scored
                    .iter()
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            })
            .map_or(0, |&(i, _)| i);
        let (b, far) = cands[pick];
        if far {
            // A leader from the rim of the dot to the nearest point of the label's box.
            let q = (p.0.clamp(b.0, b.2), p.1.clamp(b.1, b.3));
            let d = (q.0 - p.0).hypot(q.1 - p.1);
            if d > RIM_R + 2.0 {
                let f = RIM_R / d;
                let start = (p.0 + f * (q.0 - p.0), p.1 + f * (q.1 - p.1));
                let mut leader = Coverage::new(pw, ph);
                leader.segment(start, q, 0.5);
                leader.blit(plot, RGBColor(90, 90, 90), 1.0)?;
                ink.max_with(&leader);
            }
        }
        let mut backing = Coverage::new(pw, ph);
        backing.fill_rect(b.0 - CLEAR, b.1 - 1.0, b.2 + CLEAR, b.3 + 1.0);
        backing.blit(plot, WHITE, BACKING)?;
        let mut text = Coverage::new(pw, ph);
        let spec = TextSpec::new(MARKER_PX, HAlign::Left, VAlign::CapTop);
        fm.rasterise(&mut text, label, (b.0, b.1), spec);
        text.blit(plot, BLACK, 1.0)?;
        let mut taken = Coverage::new(pw, ph);
        taken.fill_rect(b.0, b.1, b.2, b.3);
        ink.max_with(&taken);
    }
    Ok(())
}

/// Draws the figure's notes onto `plot`, each centred on its point (skipped when outside).
pub(super) fn draw_notes(
    plot: &Area<'_>,
    fm: &TextFont,
    fig: &Figure,
    map: &PixelMap,
) -> Result<(), String> {
    if fig.notes.is_empty() {
        return Ok(());
    }
    let (pw, ph) = plot.dim_in_pixel();
    let mut text = Coverage::new(pw, ph);
    for n in &fig.notes {
        let p = map.px((n.x, n.y));
        if map.inside(p) {
            let spec = TextSpec::new(MARKER_PX, HAlign::Center, VAlign::CapMiddle);
            fm.rasterise(&mut text, &n.text, p, spec);
        }
    }
    text.blit(plot, BLACK, 1.0)
}
