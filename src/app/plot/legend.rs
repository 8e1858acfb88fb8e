//! The legend: one row per labelled region and series, each with a sample that looks like what is
//! drawn (a filled swatch for a region; the line with its dash pattern, the marker, or both, for a
//! series), in a framed white box.

use plotters::prelude::*;

use super::raster::{stroke, Area, Coverage, Pt};
use super::text::{HAlign, TextFont, TextSpec, VAlign};
use super::{Dash, Figure, MarkerShape, LEGEND_PX};

/// Length of a legend sample, px.
const SAMPLE: f64 = 52.0;
/// Padding inside the box, px.
const PAD: f64 = 10.0;
/// Space between the sample and the text, px.
const GAP: f64 = 10.0;
/// Margin above the first row and below the last, px.
const V_PAD: f64 = 6.0;

/// What a legend row shows before its text.
pub(super) enum Sample {
    /// A series: its line (if drawn) and its marker (if any).
    Series {
        dash: Dash,
        width: u32,
        line: bool,
        marker: Option<MarkerShape>,
    },
    /// A filled region: a swatch at the region's opacity.
    Swatch { opacity: f64 },
}

/// One legend row.
pub(super) struct Entry {
    pub label: String,
    pub color: RGBColor,
    pub sample: Sample,
}

/// The legend rows of a figure: labelled regions first (they are drawn underneath), then labelled
/// series, each in figure order.
pub(super) fn entries(fig: &Figure, colors: &[RGBColor]) -> Vec<Entry> {
    let regions = fig.regions.iter().filter(|r| !r.label.is_empty()).map(|r| {
        let (cr, cg, cb) = r.color;
        Entry {
            label: r.label.clone(),
            color: RGBColor(cr, cg, cb),
            sample: Sample::Swatch {
                opacity: r.opacity.clamp(0.0, 1.0),
            },
        }
    });
    let series = fig
        .series
        .iter()
        .zip(colors.iter().copied())
        .filter(|(s, _)| !s.label.is_empty())
        .map(|(s, color)| Entry {
            label: s.label.clone(),
            color,
            sample: Sample::Series {
                dash: s.dash,
                width: s.width,
                line: s.line,
                marker: s.marker,
            },
        });
    regions.chain(series).collect()
}

/// Height of one legend row, px.
fn row_height(fm: &TextFont) -> f64 {
    fm.line_height(LEGEND_PX).ceil() + 10.0
}

/// Width and height of the legend box, px.
pub(super) fn box_size(fm: &TextFont, entries: &[Entry]) -> (f64, f64) {
    let labels: Vec<String> = entries.iter().map(|e| e.label.clone()).collect();
    let text_w = fm.max_width(&labels, LEGEND_PX).ceil();
    (
        PAD + SAMPLE + GAP + text_w + PAD,
        V_PAD + row_height(fm) * entries.len() as f64 + V_PAD,
    )
}

/// Draws the legend box with its top left corner at `at` (pixels of `area`).
pub(super) fn draw(
    area: &Area<'_>,
    fm: &TextFont,
    entries: &[Entry],
    at: Pt,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let (box_w, box_h) = box_size(fm, entries);
    let (bx, by) = (at.0.round(), at.1.round());
    let corners = [
        (bx as i32, by as i32),
        ((bx + box_w) as i32, (by + box_h) as i32),
    ];
    area.draw(&Rectangle::new(corners, WHITE.mix(0.9).filled()))
        .map_err(err)?;
    area.draw(&Rectangle::new(
        corners,
        RGBColor(150, 150, 150).stroke_width(1),
    ))
    .map_err(err)?;
    let (w, h) = area.dim_in_pixel();
    let row_h = row_height(fm);
    let mut text = Coverage::new(w, h);
    for (i, e) in entries.iter().enumerate() {
        let cy = (by + V_PAD + row_h * i as f64 + 0.5 * row_h).round();
        let mut layer = Coverage::new(w, h);
        let (x0, x1) = (bx + PAD, bx + PAD + SAMPLE);
        let opacity = match e.sample {
            Sample::Series {
                dash,
                width,
                line,
                marker,
            } => {
                if line {
                    // Keep the round caps inside the sample length.
                    let half = 0.5 * f64::from(width.max(1));
                    stroke(&mut layer, &[(x0 + half, cy), (x1 - half, cy)], dash, width);
                }
                if let Some(shape) = marker {
                    // In the middle of the sample.
                    shape.add(&mut layer, ((0.5 * (x0 + x1)).round(), cy), width);
                }
                1.0
            }
            Sample::Swatch { opacity } => {
                let half_h = 0.5 * (row_h - 8.0);
                layer.fill_rect(x0, cy - half_h, x1, cy + half_h);
                opacity
            }
        };
        layer.blit(area, e.color, opacity)?;
        let spec = TextSpec::new(LEGEND_PX, HAlign::Left, VAlign::CapMiddle);
        fm.rasterise(&mut text, &e.label, (x1 + GAP, cy), spec);
    }
    text.blit(area, BLACK, 1.0)
}
