//! PNG figures in pure Rust, with a bundled font.
//!
//! This module draws line plots (time histories, trajectories, parameter sweeps) into PNG files with
//! [`plotters`]' bitmap backend. Text is rendered with the DejaVu Sans font that ships inside the crate
//! (`assets/fonts/DejaVuSans.ttf`, licence in `assets/fonts/LICENSE-DejaVu.txt`), so no system font
//! library (fontconfig, freetype) is needed at build or run time.
//!
//! A figure is plain data ([`Figure`], [`Series`], [`Marker`]); [`render`] turns one figure into one
//! PNG and [`render_grid`] places several figures as panels of one PNG. Either axis can be
//! logarithmic ([`Figure::log_x`], [`Figure::log_y`]), and a series can carry point markers
//! ([`Series::markers`], [`MarkerShape`]) with or without its line. Both write atomically: the
//! image is rendered into a hidden temporary file next to the target and renamed over it, so a reader
//! never sees a half-written PNG and a failed render leaves nothing behind.
//!
//! plotters draws the grid, the axes and the tick marks. Series, markers and legend samples are
//! rasterised here, anti-aliased with round caps and joins (plotters' own wide lines are aliased),
//! and text is placed glyph by glyph from the font's metrics, because plotters 0.3.7's ab_glyph text
//! path ignores the glyphs' side bearings and spaces letters unevenly. The font is registered with
//! plotters (process-wide, as family `"sans-serif"`) the first time a figure is rendered.
//!
//! ```no_run
//! use tether_deploy::app::plot::{render, Dash, Figure, Series};
//!
//! let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
//! let fig = Figure::new("Tether length", "t, s", "L, m")
//!     .series(Series::new("nominal", t.iter().map(|&t| (t, 10.0 * t))))
//!     .series(Series::new("perturbed", t.iter().map(|&t| (t, 9.0 * t))).dash(Dash::Dashed));
//! render(&fig, std::path::Path::new("figures/length.png")).unwrap();
//! ```

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{BoldPoints, DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The bundled DejaVu Sans font (see `assets/fonts/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Font family name under which the bundled font is registered with plotters.
const FONT_FAMILY: &str = "sans-serif";

/// Title font size, px.
const TITLE_PX: f64 = 26.0;
/// Axis description font size, px.
const AXIS_PX: f64 = 22.0;
/// Tick label font size, px.
const TICK_PX: f64 = 18.0;
/// Legend font size, px.
const LEGEND_PX: f64 = 18.0;
/// Marker label font size, px.
const MARKER_PX: f64 = 16.0;

/// Distance between the axis and its tick labels (plotters uses twice the tick size of 5 px).
const TICK_LABEL_DIST: u32 = 10;

/// Default colours (the "tableau 10" palette), used in order for series without an explicit colour.
const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Line pattern of a [`Series`].
///
/// Dash lengths are measured in pixels along the drawn polyline (not in data units), scale with the
/// line width, and continue across the polyline's vertices, so the pattern looks even whatever the
/// data scale or the sampling density. Dashes and dots have round ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// A continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Alternating long dashes and dots.
    DashDot,
    /// Dots.
    Dotted,
}

impl Dash {
    /// On/off lengths in pixels (on, off, on, off, ...) of the centre line for a line of width
    /// `width` px; empty for [`Dash::Solid`]. Dashes get round caps, which add `width / 2` at each
    /// end, so a dot is an "on" length of half the width (drawn as a round dot of 1.5 widths).
    fn pattern(self, width: u32) -> Vec<f64> {
        let w = f64::from(width.max(1));
        match self {
            Dash::Solid => Vec::new(),
            Dash::Dashed => vec![4.0 * w + 6.0, 3.0 * w + 6.0],
            Dash::DashDot => vec![4.0 * w + 6.0, 3.0 * w + 4.0, 0.5 * w, 3.0 * w + 4.0],
            Dash::Dotted => vec![0.5 * w, 2.0 * w + 3.0],
        }
    }
}

/// Shape of the point markers of a [`Series`] (see [`Series::markers`]).
///
/// Markers are filled (the cross is stroked) in the series' colour, centred on each point, and
/// their size grows with the series' line width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    /// A filled disc.
    Circle,
    /// A filled, axis-aligned square.
    Square,
    /// A filled triangle pointing up.
    Triangle,
    /// A diagonal cross ("x").
    Cross,
}

impl MarkerShape {
    /// Adds one marker of this shape centred on `p` (pixels) to `layer`, sized for a series of line
    /// width `width` px.
    fn add(self, layer: &mut Coverage, p: Pt, width: u32) {
        let w = f64::from(width.max(1));
        // Radius of the disc; the other shapes have about the same visual weight.
        let r = 2.0 + 1.5 * w;
        match self {
            MarkerShape::Circle => layer.segment(p, p, r),
            MarkerShape::Square => {
                let h = 0.9 * r;
                layer.convex(&[
                    (p.0 - h, p.1 - h),
                    (p.0 + h, p.1 - h),
                    (p.0 + h, p.1 + h),
                    (p.0 - h, p.1 + h),
                ]);
            }
            MarkerShape::Triangle => {
                // Equilateral, centroid on the point; y grows downwards in pixel space.
                let c = 1.3 * r;
                let (s, k) = (0.5 * 3f64.sqrt() * c, 0.5 * c);
                layer.convex(&[(p.0, p.1 - c), (p.0 + s, p.1 + k), (p.0 - s, p.1 + k)]);
            }
            MarkerShape::Cross => {
                let h = 0.85 * r;
                let half_w = 0.5 * (0.6 * w + 1.2);
                layer.segment((p.0 - h, p.1 - h), (p.0 + h, p.1 + h), half_w);
                layer.segment((p.0 - h, p.1 + h), (p.0 + h, p.1 - h), half_w);
            }
        }
    }
}

/// One polyline of a figure, optionally with point markers.
///
/// Points with a non-finite coordinate break the line (nothing is drawn to or from them) and are
/// ignored when the axis ranges are computed; on a logarithmic axis (see [`Figure::log_x`]) so are
/// points whose coordinate on that axis is zero or negative.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; a series with an empty label is left out of the legend.
    pub label: String,
    /// The points `(x, y)` in data units, joined in order.
    pub points: Vec<(f64, f64)>,
    /// Line pattern.
    pub dash: Dash,
    /// Colour as `(r, g, b)`; `None` takes the next colour of the default palette (by series index).
    pub color: Option<(u8, u8, u8)>,
    /// Line width in pixels (also sets the size of the markers).
    pub width: u32,
    /// Marker drawn at every finite point (`None`, the default: no markers).
    pub marker: Option<MarkerShape>,
    /// Whether the points are joined by a line (default `true`; see [`Series::no_line`]). A series
    /// with neither a line nor markers draws nothing but still counts for the axis ranges.
    pub line: bool,
}

impl Series {
    /// A solid series of width 2 px in the default colour.
    pub fn new(label: impl Into<String>, points: impl IntoIterator<Item = (f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points: points.into_iter().collect(),
            dash: Dash::Solid,
            color: None,
            width: 2,
            marker: None,
            line: true,
        }
    }

    /// Sets the line pattern.
    pub fn dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }

    /// Sets the colour.
    pub fn color(mut self, r: u8, g: u8, b: u8) -> Self {
        self.color = Some((r, g, b));
        self
    }

    /// Sets the line width in pixels (0 is drawn as 1).
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// Draws a marker of the given shape, in the series' colour, at every finite point (also in the
    /// legend sample). The marker size scales with [`Series::width`]. Markers and the line can be
    /// combined; see [`Series::no_line`] for markers only.
    pub fn markers(mut self, shape: MarkerShape) -> Self {
        self.marker = Some(shape);
        self
    }

    /// Leaves out the line joining the points (sets [`Series::line`] to `false`), e.g. for measured
    /// samples shown as markers only.
    pub fn no_line(mut self) -> Self {
        self.line = false;
        self
    }
}

/// A labelled point, drawn as a small filled circle with its label beside it (e.g. "start",
/// "end of deployment"). Markers count as data when the axis ranges are computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Abscissa in data units.
    pub x: f64,
    /// Ordinate in data units.
    pub y: f64,
    /// Text drawn next to the point (may be empty).
    pub label: String,
}

impl Marker {
    /// A marker at `(x, y)` with the given label.
    pub fn new(x: f64, y: f64, label: impl Into<String>) -> Self {
        Marker {
            x,
            y,
            label: label.into(),
        }
    }
}

/// Where the legend box goes, inside the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// Top left corner.
    UpperLeft,
    /// Top right corner (the default).
    #[default]
    UpperRight,
    /// Bottom left corner.
    LowerLeft,
    /// Bottom right corner.
    LowerRight,
    /// No legend.
    None,
}

/// A 2-D line plot: axes, series, markers and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the plot (empty: no title line).
    pub title: String,
    /// Description of the horizontal axis (units included, e.g. `"t, s"`).
    pub x_label: String,
    /// Description of the vertical axis.
    pub y_label: String,
    /// The series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Same data units per pixel on both axes: the shorter range is widened about its centre, so
    /// trajectories keep their true shape. Explicit ranges are then the minimum region shown. On a
    /// logarithmic axis the unit is a decade.
    pub equal_aspect: bool,
    /// Image size `(width, height)` in pixels for [`render`] (ignored by [`render_grid`]).
    pub size: (u32, u32),
    /// Horizontal range in data units; `None` fits the data with 5 % padding (of the span in
    /// decades on a logarithmic axis).
    pub x_range: Option<(f64, f64)>,
    /// Vertical range in data units; `None` fits the data with 5 % padding (of the span in decades
    /// on a logarithmic axis).
    pub y_range: Option<(f64, f64)>,
    /// Legend position.
    pub legend: LegendPos,
    /// Labelled points.
    pub markers: Vec<Marker>,
    /// Logarithmic (base 10) horizontal axis (default `false`).
    ///
    /// Points and labelled [`Marker`]s with a zero or negative x are then treated like non-finite
    /// points: they break the line, are not drawn, and are ignored for the axis range. Ticks are
    /// labelled at powers of ten (`1e-3`, `1e0`, `1e2`, or `0.001`, `1`, `100` when these are not
    /// longer), every few powers when there are many, with unlabelled minor ticks and grid lines at
    /// 2..9 times each power (or at the unlabelled powers). An axis with at most two powers of ten
    /// inside is labelled at 1, 2 and 5 (or 1 and 3, or 1..9) times them instead, so that at least
    /// two ticks are labelled; a very short span gets linear ticks. The range is padded by 5 % of
    /// its span in decades. An explicit [`Figure::x_range`] is in data units and must be positive.
    pub log_x: bool,
    /// Logarithmic (base 10) vertical axis (default `false`); as [`Figure::log_x`] for y.
    pub log_y: bool,
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            equal_aspect: false,
            size: (1000, 750),
            x_range: None,
            y_range: None,
            legend: LegendPos::UpperRight,
            markers: Vec::new(),
            log_x: false,
            log_y: false,
        }
    }
}

impl Figure {
    /// An empty 1000 x 750 px figure with the given title and axis descriptions.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Figure::default()
        }
    }

    /// Adds a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a labelled point.
    pub fn marker(mut self, x: f64, y: f64, label: impl Into<String>) -> Self {
        self.markers.push(Marker::new(x, y, label));
        self
    }

    /// Sets [`Figure::equal_aspect`].
    pub fn equal_aspect(mut self, equal: bool) -> Self {
        self.equal_aspect = equal;
        self
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// Fixes the horizontal range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the vertical range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets the legend position.
    pub fn legend(mut self, pos: LegendPos) -> Self {
        self.legend = pos;
        self
    }

    /// Makes the horizontal axis logarithmic (base 10) or linear again (sets [`Figure::log_x`]).
    pub fn log_x(mut self, on: bool) -> Self {
        self.log_x = on;
        self
    }

    /// Makes the vertical axis logarithmic (base 10) or linear again (sets [`Figure::log_y`]).
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A file-system operation failed (creating the directory, renaming the finished image).
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The figure has no finite point (series or marker) to plot, counting on a logarithmic axis
    /// only positive coordinates; nothing was written.
    #[error("figure {title:?} has no finite data to plot")]
    NoData {
        /// Title of the offending figure.
        title: String,
    },
    /// The arguments cannot be drawn (zero image size, empty or non-finite explicit range, an
    /// explicit range that is not positive on a logarithmic axis, no panels).
    #[error("invalid figure: {0}")]
    InvalidInput(String),
    /// Drawing or PNG encoding failed inside plotters (including writing the temporary file).
    #[error("plot backend error: {0}")]
    Backend(String),
}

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

/// Horizontal metrics of the bundled font, read from its `head`, `hhea`, `maxp`, `hmtx`, `cmap`,
/// `kern`, `loca` and `glyf` tables, for laying text out glyph by glyph.
///
/// plotters 0.3.7's ab_glyph text drawing drops every glyph's left side bearing (each glyph's ink
/// starts at its pen position), which makes letter spacing visibly uneven ("Relat ive"). This
/// module therefore draws text one glyph at a time, at the positions these metrics give.
struct FontMetrics {
    /// Ascender minus descender, in font units: ab_glyph renders "size `s` px" at `s / height`
    /// pixels per font unit.
    height: f64,
    /// Depth of the descender below the baseline, font units.
    descender: f64,
    /// Height of capitals (the top of "H") above the baseline, font units.
    cap_height: f64,
    glyphs: HashMap<char, u16>,
    /// `(advance, left side bearing)` per glyph id, font units.
    hmetrics: Vec<(u16, i16)>,
    kerning: HashMap<(u16, u16), i16>,
}

fn rd_u16(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_be_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn rd_i16(b: &[u8], at: usize) -> Option<i16> {
    Some(i16::from_be_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn rd_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

impl FontMetrics {
    fn parse(font: &[u8]) -> Option<FontMetrics> {
        let mut tables: HashMap<&[u8], &[u8]> = HashMap::new();
        for i in 0..usize::from(rd_u16(font, 4)?) {
            let rec = 12 + 16 * i;
            let off = rd_u32(font, rec + 8)? as usize;
            let len = rd_u32(font, rec + 12)? as usize;
            tables.insert(
                font.get(rec..rec + 4)?,
                font.get(off..off.checked_add(len)?)?,
            );
        }
        let head = *tables.get(&b"head"[..])?;
        let hhea = *tables.get(&b"hhea"[..])?;
        let hmtx = *tables.get(&b"hmtx"[..])?;
        let cmap = *tables.get(&b"cmap"[..])?;
        let units_per_em = f64::from(rd_u16(head, 18)?);
        let ascender = f64::from(rd_i16(hhea, 4)?);
        let descender = -f64::from(rd_i16(hhea, 6)?);
        let n_h = usize::from(rd_u16(hhea, 34)?);
        let n_glyphs = usize::from(rd_u16(tables.get(&b"maxp"[..])?, 4)?);
        if n_h == 0 || n_h > n_glyphs {
            return None;
        }

        let mut hmetrics = Vec::with_capacity(n_glyphs);
        for g in 0..n_glyphs {
            if g < n_h {
                hmetrics.push((rd_u16(hmtx, 4 * g)?, rd_i16(hmtx, 4 * g + 2)?));
            } else {
                let adv = hmetrics[n_h - 1].0;
                hmetrics.push((adv, rd_i16(hmtx, 4 * n_h + 2 * (g - n_h))?));
            }
        }

        // cmap: the Unicode BMP subtable in format 4.
        let mut glyphs = HashMap::new();
        let mut sub = None;
        for i in 0..usize::from(rd_u16(cmap, 2)?) {
            let rec = 4 + 8 * i;
            let (platform, encoding) = (rd_u16(cmap, rec)?, rd_u16(cmap, rec + 2)?);
            let off = rd_u32(cmap, rec + 4)? as usize;
            if matches!((platform, encoding), (3, 1) | (0, 3)) && rd_u16(cmap, off)? == 4 {
                sub = Some(cmap.get(off..)?);
                break;
            }
        }
        let sub = sub?;
        let seg_count = usize::from(rd_u16(sub, 6)? / 2);
        let ends = 14;
        let starts = ends + 2 * seg_count + 2;
        let deltas = starts + 2 * seg_count;
        let range_offsets = deltas + 2 * seg_count;
        for s in 0..seg_count {
            let end = rd_u16(sub, ends + 2 * s)?;
            let start = rd_u16(sub, starts + 2 * s)?;
            let delta = rd_u16(sub, deltas + 2 * s)?;
            let ro_at = range_offsets + 2 * s;
            let ro = usize::from(rd_u16(sub, ro_at)?);
            for code in start..=end.min(0xFFFE) {
                let g = if ro == 0 {
                    code.wrapping_add(delta)
                } else {
                    match rd_u16(sub, ro_at + ro + 2 * usize::from(code - start))? {
                        0 => 0,
                        g => g.wrapping_add(delta),
                    }
                };
                if let Some(c) = char::from_u32(u32::from(code)) {
                    if g != 0 && usize::from(g) < n_glyphs {
                        glyphs.insert(c, g);
                    }
                }
            }
        }

        // kern: horizontal format-0 pairs (what ab_glyph applies), if the table is there.
        let mut kerning = HashMap::new();
        if let Some(kern) = tables.get(&b"kern"[..]) {
            let mut at = 4;
            for _ in 0..rd_u16(kern, 2).unwrap_or(0) {
                let (Some(len), Some(coverage)) = (rd_u16(kern, at + 2), rd_u16(kern, at + 4))
                else {
                    break;
                };
                if coverage == 1 {
                    let n_pairs = usize::from(rd_u16(kern, at + 6).unwrap_or(0));
                    for p in 0..n_pairs {
                        let rec = at + 14 + 6 * p;
                        if let (Some(l), Some(r), Some(v)) = (
                            rd_u16(kern, rec),
                            rd_u16(kern, rec + 2),
                            rd_i16(kern, rec + 4),
                        ) {
                            kerning.insert((l, r), v);
                        }
                    }
                }
                at += usize::from(len.max(6));
            }
        }

        // Cap height: the top of "H" from its glyf bounding box (fallback: 0.73 em).
        let cap_height = (|| {
            let loca = *tables.get(&b"loca"[..])?;
            let glyf = *tables.get(&b"glyf"[..])?;
            let g = usize::from(*glyphs.get(&'H')?);
            let off = if rd_i16(head, 50)? == 0 {
                2 * usize::from(rd_u16(loca, 2 * g)?)
            } else {
                rd_u32(loca, 4 * g)? as usize
            };
            Some(f64::from(rd_i16(glyf, off + 8)?))
        })()
        .unwrap_or(0.73 * units_per_em);

        Some(FontMetrics {
            height: ascender + descender,
            descender,
            cap_height,
            glyphs,
            hmetrics,
            kerning,
        })
    }

    fn scale(&self, size: f64) -> f64 {
        size / self.height
    }

    fn glyph(&self, c: char) -> u16 {
        self.glyphs.get(&c).copied().unwrap_or(0)
    }

    fn hmetric(&self, g: u16) -> (f64, f64) {
        let (adv, lsb) = self.hmetrics[usize::from(g)];
        (f64::from(adv), f64::from(lsb))
    }

    fn kern(&self, left: u16, right: u16) -> f64 {
        self.kerning
            .get(&(left, right))
            .copied()
            .map_or(0.0, f64::from)
    }

    /// Advance width of `text` at `size` px.
    fn width(&self, text: &str, size: f64) -> f64 {
        let mut pen = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let g = self.glyph(c);
            if let Some(p) = prev {
                pen += self.kern(p, g);
            }
            pen += self.hmetric(g).0;
            prev = Some(g);
        }
        pen * self.scale(size)
    }

    /// The widest of `texts` at `size` px.
    fn max_width(&self, texts: &[String], size: f64) -> f64 {
        texts
            .iter()
            .map(|t| self.width(t, size))
            .fold(0.0, f64::max)
    }

    /// Height of capitals and digits at `size` px.
    fn cap(&self, size: f64) -> f64 {
        self.cap_height * self.scale(size)
    }

    /// Depth of descenders at `size` px.
    fn descent(&self, size: f64) -> f64 {
        self.descender * self.scale(size)
    }
}

/// Registers the bundled font with plotters and reads its metrics (once per process).
fn ensure_font() -> Result<&'static FontMetrics, PlotError> {
    static FONT: OnceLock<Result<FontMetrics, String>> = OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "the bundled DejaVu Sans font could not be parsed".to_string())?;
        FontMetrics::parse(FONT_BYTES)
            .ok_or_else(|| "the bundled DejaVu Sans font's metrics could not be read".to_string())
    })
    .as_ref()
    .map_err(|e| PlotError::Backend(e.clone()))
}

fn text_style(size: f64) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().color(&BLACK)
}

/// Horizontal placement of a text run relative to its anchor (along the run for vertical text).
#[derive(Clone, Copy)]
enum HAlign {
    Left,
    Center,
    Right,
}

/// Placement across a text run: the top of capitals, the middle of capitals (which centres digits
/// and most words visually), or the bottom of descenders at the anchor.
#[derive(Clone, Copy)]
enum VAlign {
    CapTop,
    CapMiddle,
    Bottom,
}

/// How to draw one text run (always black).
#[derive(Clone, Copy)]
struct TextSpec {
    size: f64,
    h: HAlign,
    v: VAlign,
    /// Rotated to read upwards (for a y-axis description); `v` then places the run horizontally,
    /// with the tops of the letters towards smaller x.
    vertical: bool,
}

/// Draws `text` glyph by glyph (see [`FontMetrics`]) at `anchor` in the coordinates of `area`.
fn draw_text(
    area: &Area<'_>,
    fm: &FontMetrics,
    text: &str,
    anchor: (f64, f64),
    spec: TextSpec,
) -> Result<(), String> {
    let size = spec.size;
    let s = fm.scale(size);
    let width = fm.width(text, size);
    let start = match spec.h {
        HAlign::Left => 0.0,
        HAlign::Center => -0.5 * width,
        HAlign::Right => -width,
    };
    let baseline = match spec.v {
        VAlign::CapTop => fm.cap(size),
        VAlign::CapMiddle => 0.5 * fm.cap(size),
        VAlign::Bottom => -fm.descent(size),
    };
    // plotters puts a glyph's baseline half the font size below the position it is given.
    let across = baseline - 0.5 * size;
    let mut style = text_style(size);
    if spec.vertical {
        style = style.transform(FontTransform::Rotate270);
    }
    let style = style.pos(Pos::new(HPos::Left, VPos::Top));
    let mut pen = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let g = fm.glyph(c);
        if let Some(p) = prev {
            pen += fm.kern(p, g) * s;
        }
        prev = Some(g);
        let (adv, lsb) = fm.hmetric(g);
        if !c.is_whitespace() {
            // plotters starts the glyph's ink at the given position: add the bearing back.
            let bearing = (lsb * s).floor() as i32;
            let along = start + pen;
            let pos = if spec.vertical {
                (
                    (anchor.0 + across).round() as i32,
                    (anchor.1 - along).round() as i32 - bearing,
                )
            } else {
                (
                    (anchor.0 + along).round() as i32 + bearing,
                    (anchor.1 + across).round() as i32,
                )
            };
            area.draw(&Text::new(c.to_string(), pos, style.clone()))
                .map_err(|e| e.to_string())?;
        }
        pen += adv * s;
    }
    Ok(())
}

/// A point `(x, y)`.
type Pt = (f64, f64);

/// The `(x, y)` axis ranges, each `(lo, hi)`.
type Ranges = ((f64, f64), (f64, f64));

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
fn to_axis(v: f64, log: bool) -> f64 {
    if !log {
        v
    } else if v > 0.0 {
        v.log10()
    } else {
        f64::NAN
    }
}

/// A data point in axis units (see [`to_axis`]).
fn point_to_axis(fig: &Figure, (x, y): Pt) -> Pt {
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
fn data_ranges(fig: &Figure) -> Result<Ranges, PlotError> {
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
fn equalize(x: (f64, f64), y: (f64, f64), px_w: f64, px_h: f64) -> ((f64, f64), (f64, f64)) {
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

fn ticks(range: (f64, f64), max_count: usize) -> Vec<f64> {
    let coord: RangedCoordf64 = (range.0..range.1).into();
    coord.key_points(BoldPoints(max_count.max(2)))
}

fn tick_labels(range: (f64, f64), max_count: usize) -> Vec<String> {
    axis_labels(&ticks(range, max_count))
}

/// The ticks of one axis, positions in axis units (decades on a logarithmic axis).
#[derive(Debug, Clone)]
struct AxisTicks {
    /// Labelled ticks (bold grid lines).
    major: Vec<f64>,
    /// The labels of `major`.
    labels: Vec<String>,
    /// Unlabelled minor ticks (light grid lines); only logarithmic axes have them.
    minor: Vec<f64>,
}

/// plotters' ticks for a linear axis (what its mesh uses for `max_count` labels).
fn linear_ticks(range: (f64, f64), max_count: usize) -> AxisTicks {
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
fn log_ticks(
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
fn axis_labels(ticks: &[f64]) -> Vec<String> {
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

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Clips segment `a`-`b` to the rectangle `[0, w] x [0, h]` (Liang-Barsky); returns the clipped
/// end points and their parameters along the segment.
fn clip_segment(a: (f64, f64), b: (f64, f64), w: f64, h: f64) -> Option<(Pt, Pt, f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [(-dx, a.0), (dx, w - a.0), (-dy, a.1), (dy, h - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1), t0, t1))
}

/// Splits a polyline (pixel coordinates, non-finite points are breaks) into the visible pieces
/// inside `[0, w] x [0, h]`, dropping vertices closer than 0.3 px to the previous one.
fn visible_pieces(pts: &[(f64, f64)], w: f64, h: f64) -> Vec<Vec<(f64, f64)>> {
    fn flush(cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>) {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    }
    fn push_point(cur: &mut Vec<(f64, f64)>, p: (f64, f64), last: bool) {
        if let Some(&q) = cur.last() {
            let close = (p.0 - q.0).hypot(p.1 - q.1) < 0.3;
            if close && !(last && cur.len() == 1) {
                if last {
                    *cur.last_mut().expect("non-empty") = p;
                }
                return;
            }
        }
        cur.push(p);
    }
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    for seg in pts.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        if !finite(&a) || !finite(&b) {
            flush(&mut cur, &mut out);
            continue;
        }
        match clip_segment(a, b, w, h) {
            Some((c0, c1, t0, t1)) => {
                if t0 > 0.0 {
                    flush(&mut cur, &mut out);
                }
                if cur.is_empty() {
                    cur.push(c0);
                }
                push_point(&mut cur, c1, t1 < 1.0);
                if t1 < 1.0 {
                    flush(&mut cur, &mut out);
                }
            }
            None => flush(&mut cur, &mut out),
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// Cuts a polyline into the "on" parts of a dash pattern (lengths in pixels), carrying the pattern
/// phase across vertices. An empty pattern returns the polyline whole.
fn dash_polyline(pts: &[(f64, f64)], pattern: &[f64]) -> Vec<Vec<(f64, f64)>> {
    if pts.is_empty() {
        return Vec::new();
    }
    if pattern.is_empty() || pattern.iter().any(|&l| l.is_nan() || l <= 0.0) {
        return vec![pts.to_vec()];
    }
    let mut out = Vec::new();
    let mut idx = 0;
    let mut rem = pattern[0];
    let mut cur = vec![pts[0]];
    for seg in pts.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut t = 0.0;
        while len - t > rem {
            t += rem;
            let f = t / len;
            let p = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            if idx % 2 == 0 {
                cur.push(p);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![p];
            }
            idx = (idx + 1) % pattern.len();
            rem = pattern[idx];
        }
        rem -= len - t;
        if idx % 2 == 0 {
            cur.push(b);
        }
    }
    if idx % 2 == 0 && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Anti-aliased coverage of one colour layer over a pixel-coordinate area of `w` x `h` pixels.
///
/// Shapes are accumulated with `max` (so overlapping dashes, joins and self-crossings of one series
/// do not darken) and then blended onto the image once, with round joins and caps.
struct Coverage {
    w: usize,
    h: usize,
    cov: Vec<f32>,
    /// Touched region `(x0, y0, x1, y1)`, inclusive.
    bbox: Option<(usize, usize, usize, usize)>,
}

impl Coverage {
    fn new(w: u32, h: u32) -> Self {
        let (w, h) = (w as usize, h as usize);
        Coverage {
            w,
            h,
            cov: vec![0.0; w * h],
            bbox: None,
        }
    }

    /// Adds a capsule of radius `r` px around segment `a`-`b` (a disc when `a == b`); pixel
    /// `(i, j)` has its centre at `(i, j)`.
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), r: f64) {
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        if !len.is_finite() || !r.is_finite() || self.w == 0 || self.h == 0 {
            return;
        }
        // Long segments in short pieces, so each bounding box stays small.
        let pieces = (len / 8.0).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let f0 = k as f64 / pieces as f64;
            let f1 = (k + 1) as f64 / pieces as f64;
            let p = (a.0 + f0 * (b.0 - a.0), a.1 + f0 * (b.1 - a.1));
            let q = (a.0 + f1 * (b.0 - a.0), a.1 + f1 * (b.1 - a.1));
            self.piece(p, q, r);
        }
    }

    fn piece(&mut self, a: (f64, f64), b: (f64, f64), r: f64) {
        let reach = r + 1.0;
        let (wmax, hmax) = ((self.w - 1) as f64, (self.h - 1) as f64);
        let x0 = (a.0.min(b.0) - reach).floor().max(0.0);
        let x1 = (a.0.max(b.0) + reach).ceil().min(wmax);
        let y0 = (a.1.min(b.1) - reach).floor().max(0.0);
        let y1 = (a.1.max(b.1) + reach).ceil().min(hmax);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let (x0, x1, y0, y1) = (x0 as usize, x1 as usize, y0 as usize, y1 as usize);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for j in y0..=y1 {
            let py = j as f64;
            for i in x0..=x1 {
                let px = i as f64;
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = (px - (a.0 + t * dx)).hypot(py - (a.1 + t * dy));
                let c = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                let cell = &mut self.cov[j * self.w + i];
                if c > *cell {
                    *cell = c;
                }
            }
        }
        self.bbox = Some(match self.bbox {
            None => (x0, y0, x1, y1),
            Some((a0, b0, a1, b1)) => (a0.min(x0), b0.min(y0), a1.max(x1), b1.max(y1)),
        });
    }

    /// Adds a filled convex polygon (vertices in either order), anti-aliased by the distance to
    /// the nearest edge line.
    fn convex(&mut self, pts: &[Pt]) {
        let finite = pts.iter().all(|p| p.0.is_finite() && p.1.is_finite());
        if pts.len() < 3 || self.w == 0 || self.h == 0 || !finite {
            return;
        }
        let n = pts.len();
        let cx = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
        let cy = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
        // Each edge as a unit normal pointing away from the centroid and an offset.
        let edges: Vec<(f64, f64, f64)> = (0..n)
            .filter_map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % n]);
                let len = (b.0 - a.0).hypot(b.1 - a.1);
                if len <= 0.0 {
                    return None;
                }
                let (mut nx, mut ny) = ((b.1 - a.1) / len, -(b.0 - a.0) / len);
                if nx * (cx - a.0) + ny * (cy - a.1) > 0.0 {
                    (nx, ny) = (-nx, -ny);
                }
                Some((nx, ny, nx * a.0 + ny * a.1))
            })
            .collect();
        let (wmax, hmax) = ((self.w - 1) as f64, (self.h - 1) as f64);
        let (xs, ys) = (pts.iter().map(|p| p.0), pts.iter().map(|p| p.1));
        let x0 = (xs.clone().fold(f64::INFINITY, f64::min) - 1.0)
            .floor()
            .max(0.0);
        let x1 = (xs.fold(f64::NEG_INFINITY, f64::max) + 1.0)
            .ceil()
            .min(wmax);
        let y0 = (ys.clone().fold(f64::INFINITY, f64::min) - 1.0)
            .floor()
            .max(0.0);
        let y1 = (ys.fold(f64::NEG_INFINITY, f64::max) + 1.0)
            .ceil()
            .min(hmax);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let (x0, x1, y0, y1) = (x0 as usize, x1 as usize, y0 as usize, y1 as usize);
        for j in y0..=y1 {
            let py = j as f64;
            for i in x0..=x1 {
                let px = i as f64;
                let d = edges
                    .iter()
                    .map(|&(nx, ny, off)| nx * px + ny * py - off)
                    .fold(f64::NEG_INFINITY, f64::max);
                let c = (0.5 - d).clamp(0.0, 1.0) as f32;
                let cell = &mut self.cov[j * self.w + i];
                if c > *cell {
                    *cell = c;
                }
            }
        }
        self.bbox = Some(match self.bbox {
            None => (x0, y0, x1, y1),
            Some((a0, b0, a1, b1)) => (a0.min(x0), b0.min(y0), a1.max(x1), b1.max(y1)),
        });
    }

    /// Adds a polyline of width `width` px.
    fn polyline(&mut self, pts: &[(f64, f64)], width: f64) {
        let r = 0.5 * width;
        match pts {
            [] => {}
            [p] => self.segment(*p, *p, r),
            _ => {
                for s in pts.windows(2) {
                    self.segment(s[0], s[1], r);
                }
            }
        }
    }

    /// Blends the layer onto `area` (whose pixel `(0, 0)` is this layer's `(0, 0)`).
    fn blit(&self, area: &Area<'_>, color: RGBColor) -> Result<(), String> {
        let Some((x0, y0, x1, y1)) = self.bbox else {
            return Ok(());
        };
        for j in y0..=y1 {
            for i in x0..=x1 {
                let c = self.cov[j * self.w + i];
                if c > 0.004 {
                    area.draw_pixel((i as i32, j as i32), &color.mix(f64::from(c)))
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        Ok(())
    }
}

/// Adds a (pixel-space) polyline with the given pattern to a coverage layer.
fn stroke(layer: &mut Coverage, pts: &[(f64, f64)], dash: Dash, width: u32) {
    let width = width.max(1);
    for part in dash_polyline(pts, &dash.pattern(width)) {
        layer.polyline(&part, f64::from(width));
    }
}

/// Ranges (axis units), ticks and pixel sizes decided for one panel.
struct Layout {
    x: (f64, f64),
    y: (f64, f64),
    x_area: u32,
    y_area: u32,
    n_x: usize,
    n_y: usize,
    x_ticks: AxisTicks,
    y_ticks: AxisTicks,
}

/// A linear axis in axis units whose grid lines and tick marks are given: the labelled ticks as
/// plotters' bold key points, the minor ticks as its light ones.
struct TickedAxis {
    inner: RangedCoordf64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickedAxis {
    fn new(range: (f64, f64), ticks: &AxisTicks) -> Self {
        TickedAxis {
            inner: (range.0..range.1).into(),
            major: ticks.major.clone(),
            minor: ticks.minor.clone(),
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }

    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

/// Ticks for a logarithmic horizontal axis of `len` px: labels at least 12 px apart.
fn log_x_ticks(fm: &FontMetrics, range: (f64, f64), max_count: usize, len: f64) -> AxisTicks {
    let scale = len.max(1.0) / (range.1 - range.0);
    log_ticks(range, max_count, |at, labels| {
        at.windows(2).zip(labels.windows(2)).all(|(t, l)| {
            let half = 0.5 * (fm.width(&l[0], TICK_PX) + fm.width(&l[1], TICK_PX));
            (t[1] - t[0]) * scale >= half + 12.0
        })
    })
}

/// Ticks for a logarithmic vertical axis of `len` px: labels at least 16 px apart.
fn log_y_ticks(fm: &FontMetrics, range: (f64, f64), max_count: usize, len: f64) -> AxisTicks {
    let scale = len.max(1.0) / (range.1 - range.0);
    let need = fm.cap(TICK_PX) + 16.0;
    log_ticks(range, max_count, |at, _| {
        at.windows(2).all(|t| (t[1] - t[0]) * scale >= need)
    })
}

/// Height of the axis description line (capitals plus descenders), px.
fn desc_height(fm: &FontMetrics) -> u32 {
    (fm.cap(AXIS_PX) + fm.descent(AXIS_PX)).ceil() as u32
}

fn layout(area: &Area<'_>, fm: &FontMetrics, fig: &Figure, base: Ranges) -> Layout {
    let (w, h) = area.dim_in_pixel();
    let tick_h = fm.cap(TICK_PX).ceil() as u32;
    let x_area = TICK_LABEL_DIST
        + tick_h
        + 10
        + if fig.x_label.is_empty() {
            0
        } else {
            desc_height(fm) + 4
        };
    let y_desc = if fig.y_label.is_empty() {
        0
    } else {
        desc_height(fm) + 12
    };
    let mut y_area = TICK_LABEL_DIST + 40 + y_desc;
    let (mut x, mut y) = base;
    let mut n_x = 5;
    let mut n_y = 5;
    let plot_size = |y_area: u32| {
        (
            f64::from(w.saturating_sub(y_area)) - 1.0,
            f64::from(h.saturating_sub(x_area)) - 1.0,
        )
    };
    // The y label width depends on the y ticks, which depend on the plot height and (with equal
    // aspect) on the plot width, which depends on the y label width: iterate to a fixed point.
    for _ in 0..4 {
        let (plot_w, plot_h) = plot_size(y_area);
        (x, y) = if fig.equal_aspect {
            equalize(base.0, base.1, plot_w, plot_h)
        } else {
            base
        };
        n_y = ((plot_h / 60.0) as usize).clamp(3, 12);
        let y_labels = if fig.log_y {
            log_y_ticks(fm, y, n_y, plot_h).labels
        } else {
            tick_labels(y, n_y)
        };
        let y_w = fm.max_width(&y_labels, TICK_PX).ceil() as u32;
        let new_y_area = TICK_LABEL_DIST + y_w + 12 + y_desc;
        // Enough x ticks for the width, but never so many that the labels touch.
        let n0 = ((plot_w / 80.0) as usize).clamp(3, 12);
        if fig.log_x {
            n_x = n0;
        } else {
            let x_w = fm.max_width(&tick_labels(x, n0), TICK_PX);
            n_x = n0.min((plot_w / (x_w + 28.0)) as usize).max(2);
        }
        if new_y_area == y_area {
            break;
        }
        y_area = new_y_area;
    }
    let (plot_w, plot_h) = plot_size(y_area);
    let x_ticks = if fig.log_x {
        log_x_ticks(fm, x, n_x, plot_w)
    } else {
        linear_ticks(x, n_x)
    };
    let y_ticks = if fig.log_y {
        log_y_ticks(fm, y, n_y, plot_h)
    } else {
        linear_ticks(y, n_y)
    };
    Layout {
        x,
        y,
        x_area,
        y_area,
        n_x,
        n_y,
        x_ticks,
        y_ticks,
    }
}

/// Draws one figure into `panel` (which is filled white first).
fn draw_figure(
    panel: &Area<'_>,
    fm: &FontMetrics,
    fig: &Figure,
    base: Ranges,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    panel.fill(&WHITE).map_err(err)?;
    let (margin_top, margin_left) = (10, 12);
    let inner = panel.margin(margin_top, 10, margin_left, 34);
    let title_h = if fig.title.is_empty() {
        0
    } else {
        (fm.cap(TITLE_PX) + fm.descent(TITLE_PX)).ceil() as u32 + 14
    };
    let inner = inner.margin(title_h, 0, 0, 0);
    let lay = layout(&inner, fm, fig, base);

    // The chart's coordinates are axis units (decades on a logarithmic axis), with the ticks
    // decided in `layout` (on a linear axis, exactly those plotters would pick itself).
    let x_coord = TickedAxis::new(lay.x, &lay.x_ticks);
    let y_coord = TickedAxis::new(lay.y, &lay.y_ticks);
    let mut chart = ChartBuilder::on(&inner)
        .x_label_area_size(lay.x_area)
        .y_label_area_size(lay.y_area)
        .build_cartesian_2d(x_coord, y_coord)
        .map_err(err)?;

    // plotters draws the grid, the axes and the tick marks; the text is drawn below.
    let no_label = |_: &f64| String::new();
    chart
        .configure_mesh()
        .x_labels(lay.n_x)
        .y_labels(lay.n_y)
        .x_label_formatter(&no_label)
        .y_label_formatter(&no_label)
        .bold_line_style(RGBColor(218, 218, 218).stroke_width(1))
        .light_line_style(RGBColor(238, 238, 238).stroke_width(1))
        .axis_style(BLACK.stroke_width(1))
        .draw()
        .map_err(err)?;

    // The plotting area in panel coordinates: [pl, pr) x [pt, pb).
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (bx, by) = panel.get_base_pixel();
    let (pl, pt, pr, pb) = (xr.start - bx, yr.start - by, xr.end - bx, yr.end - by);

    // Short tick marks at the minor ticks of logarithmic axes (plotters marks only labelled ones).
    for &v in &lay.x_ticks.minor {
        let px = chart.backend_coord(&(v, lay.y.0)).0 - bx;
        panel
            .draw(&PathElement::new(
                vec![(px, pb), (px, pb + 3)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
    }
    for &v in &lay.y_ticks.minor {
        let py = chart.backend_coord(&(lay.x.0, v)).1 - by;
        panel
            .draw(&PathElement::new(
                vec![(pl - 4, py), (pl - 1, py)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
    }

    // Tick labels at plotters' own tick positions.
    let tick = |h, v| TextSpec {
        size: TICK_PX,
        h,
        v,
        vertical: false,
    };
    for (&v, label) in lay.x_ticks.major.iter().zip(&lay.x_ticks.labels) {
        let px = chart.backend_coord(&(v, lay.y.0)).0 - bx;
        let at = (f64::from(px), f64::from(pb + TICK_LABEL_DIST as i32));
        draw_text(panel, fm, label, at, tick(HAlign::Center, VAlign::CapTop))?;
    }
    for (&v, label) in lay.y_ticks.major.iter().zip(&lay.y_ticks.labels) {
        let py = chart.backend_coord(&(lay.x.0, v)).1 - by;
        let at = (f64::from(pl - 1 - TICK_LABEL_DIST as i32), f64::from(py));
        draw_text(panel, fm, label, at, tick(HAlign::Right, VAlign::CapMiddle))?;
    }

    // Axis descriptions and title.
    let mid_x = 0.5 * f64::from(pl + pr);
    if !fig.x_label.is_empty() {
        let at = (mid_x, f64::from(pb + lay.x_area as i32));
        let spec = TextSpec {
            size: AXIS_PX,
            h: HAlign::Center,
            v: VAlign::Bottom,
            vertical: false,
        };
        draw_text(panel, fm, &fig.x_label, at, spec)?;
    }
    if !fig.y_label.is_empty() {
        let at = (
            f64::from(pl - lay.y_area as i32 + 2),
            0.5 * f64::from(pt + pb),
        );
        let spec = TextSpec {
            size: AXIS_PX,
            h: HAlign::Center,
            v: VAlign::CapTop,
            vertical: true,
        };
        draw_text(panel, fm, &fig.y_label, at, spec)?;
    }
    if !fig.title.is_empty() {
        // Centred over the plotting area, but kept inside the panel (shrunk if it cannot fit).
        let panel_w = f64::from(panel.dim_in_pixel().0);
        let full = fm.width(&fig.title, TITLE_PX);
        let size = if full > panel_w - 12.0 {
            (TITLE_PX * (panel_w - 12.0) / full).max(12.0).floor()
        } else {
            TITLE_PX
        };
        let half = 0.5 * fm.width(&fig.title, size) + 6.0;
        let cx = mid_x.min(panel_w - half).max(half);
        let spec = TextSpec {
            size,
            h: HAlign::Center,
            v: VAlign::CapTop,
            vertical: false,
        };
        draw_text(panel, fm, &fig.title, (cx, f64::from(margin_top + 4)), spec)?;
    }

    // Everything else is drawn in pixel coordinates relative to the plotting area.
    let plot = chart.plotting_area().strip_coord_spec();
    let (pw, ph) = plot.dim_in_pixel();
    let span_w = f64::from(pw.max(2) - 1);
    let span_h = f64::from(ph.max(2) - 1);
    // A data point in pixels (non-finite when it cannot be shown on a logarithmic axis).
    let to_px = |p: (f64, f64)| {
        let (x, y) = point_to_axis(fig, p);
        (
            (x - lay.x.0) / (lay.x.1 - lay.x.0) * span_w,
            span_h - (y - lay.y.0) / (lay.y.1 - lay.y.0) * span_h,
        )
    };
    let inside = |p: (f64, f64)| {
        p.0.is_finite()
            && p.1.is_finite()
            && (0.0..=span_w).contains(&p.0)
            && (0.0..=span_h).contains(&p.1)
    };

    let colors: Vec<RGBColor> = fig
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (r, g, b) = s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
            RGBColor(r, g, b)
        })
        .collect();

    for (s, &color) in fig.series.iter().zip(&colors) {
        let mut layer = Coverage::new(pw, ph);
        let px: Vec<(f64, f64)> = s.points.iter().map(|&p| to_px(p)).collect();
        let finite: Vec<(f64, f64)> = px
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if s.line {
            if let [p] = finite[..] {
                // A one-point series has no line: show the point (unless it gets a marker).
                if inside(p) && s.marker.is_none() {
                    layer.segment(p, p, f64::from(s.width.max(1)) + 1.0);
                }
            } else {
                for piece in visible_pieces(&px, span_w, span_h) {
                    stroke(&mut layer, &piece, s.dash, s.width);
                }
            }
        }
        if let Some(shape) = s.marker {
            for &p in finite.iter().filter(|&&p| inside(p)) {
                shape.add(&mut layer, p, s.width);
            }
        }
        layer.blit(&plot, color)?;
    }

    // Markers: a dark dot with a white rim, the label beside it (away from the plot's edges).
    let label_h = fm.cap(MARKER_PX) + fm.descent(MARKER_PX);
    for m in &fig.markers {
        let p = to_px((m.x, m.y));
        if !inside(p) {
            continue;
        }
        let mut rim = Coverage::new(pw, ph);
        rim.segment(p, p, 6.5);
        rim.blit(&plot, WHITE)?;
        let mut dot = Coverage::new(pw, ph);
        dot.segment(p, p, 4.5);
        dot.blit(&plot, RGBColor(20, 20, 20))?;
        if m.label.is_empty() {
            continue;
        }
        let tw = fm.width(&m.label, MARKER_PX);
        let right = p.0 + 9.0 + tw <= span_w - 4.0;
        let above = p.1 - 7.0 - label_h >= 2.0;
        let (h, x) = if right {
            (HAlign::Left, p.0 + 8.0)
        } else {
            (HAlign::Right, p.0 - 8.0)
        };
        let (v, y) = if above {
            (VAlign::Bottom, p.1 - 6.0)
        } else {
            (VAlign::CapTop, p.1 + 9.0)
        };
        let spec = TextSpec {
            size: MARKER_PX,
            h,
            v,
            vertical: false,
        };
        draw_text(&plot, fm, &m.label, (x, y), spec)?;
    }

    // Legend.
    let entries: Vec<(&Series, RGBColor)> = fig
        .series
        .iter()
        .zip(colors.iter().copied())
        .filter(|(s, _)| !s.label.is_empty())
        .collect();
    if fig.legend != LegendPos::None && !entries.is_empty() {
        let labels: Vec<String> = entries.iter().map(|(s, _)| s.label.clone()).collect();
        let text_w = fm.max_width(&labels, LEGEND_PX).ceil() as i32;
        let row_h = (fm.cap(LEGEND_PX) + fm.descent(LEGEND_PX)).ceil() as i32 + 10;
        let sample = 52;
        let pad = 10;
        let box_w = pad + sample + 10 + text_w + pad;
        let box_h = 6 + row_h * entries.len() as i32 + 6;
        let inset = 12;
        let (pwi, phi) = (pw as i32, ph as i32);
        let (bx, by) = match fig.legend {
            LegendPos::UpperLeft => (inset, inset),
            LegendPos::UpperRight => (pwi - inset - box_w, inset),
            LegendPos::LowerLeft => (inset, phi - inset - box_h),
            LegendPos::LowerRight | LegendPos::None => (pwi - inset - box_w, phi - inset - box_h),
        };
        plot.draw(&Rectangle::new(
            [(bx, by), (bx + box_w, by + box_h)],
            WHITE.mix(0.9).filled(),
        ))
        .map_err(err)?;
        plot.draw(&Rectangle::new(
            [(bx, by), (bx + box_w, by + box_h)],
            RGBColor(150, 150, 150).stroke_width(1),
        ))
        .map_err(err)?;
        for (i, (s, color)) in entries.iter().enumerate() {
            let cy = f64::from(by + 6 + row_h * i as i32) + 0.5 * f64::from(row_h);
            let w = f64::from(s.width.max(1));
            // Keep the round caps inside the sample length.
            let x0 = f64::from(bx + pad) + 0.5 * w;
            let x1 = f64::from(bx + pad + sample) - 0.5 * w;
            let mut layer = Coverage::new(pw, ph);
            if s.line {
                stroke(
                    &mut layer,
                    &[(x0, cy.round()), (x1, cy.round())],
                    s.dash,
                    s.width,
                );
            }
            if let Some(shape) = s.marker {
                // In the middle of the sample.
                let mid = f64::from(bx + pad) + 0.5 * f64::from(sample);
                shape.add(&mut layer, (mid.round(), cy.round()), s.width);
            }
            layer.blit(&plot, *color)?;
            let spec = TextSpec {
                size: LEGEND_PX,
                h: HAlign::Left,
                v: VAlign::CapMiddle,
                vertical: false,
            };
            draw_text(
                &plot,
                fm,
                &s.label,
                (f64::from(bx + pad + sample + 10), cy),
                spec,
            )?;
        }
    }

    // Frame just outside the plotting area; its left and bottom sides are the axes plotters drew.
    // (Drawn in panel coordinates: plotters clamps negative element coordinates to 0.)
    panel
        .draw(&PathElement::new(
            vec![
                (pl - 1, pt - 1),
                (pr, pt - 1),
                (pr, pb),
                (pl - 1, pb),
                (pl - 1, pt - 1),
            ],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
    Ok(())
}

/// Deletes the temporary file when dropped, unless disarmed after a successful rename.
struct TempFile {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Renders into a temporary PNG next to `path` and renames it over `path`.
fn write_atomically(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), String>,
) -> Result<(), PlotError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    if size.0 == 0 || size.1 == 0 {
        return Err(PlotError::InvalidInput(format!(
            "image size {}x{} has a zero side",
            size.0, size.1
        )));
    }
    let name = path.file_name().ok_or_else(|| PlotError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&dir).map_err(|source| PlotError::Io {
        path: dir.clone(),
        source,
    })?;
    // The temporary name must end in ".png": the bitmap backend picks the encoder by extension.
    let mut guard = TempFile {
        path: dir.join(format!(
            ".{}.{}-{}.tmp.png",
            name.to_string_lossy(),
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        )),
        armed: true,
    };
    {
        // The backend is dropped at the end of this block, before `guard`.
        let root = BitMapBackend::new(&guard.path, size).into_drawing_area();
        draw(&root).map_err(PlotError::Backend)?;
        root.present()
            .map_err(|e| PlotError::Backend(e.to_string()))?;
    }
    fs::rename(&guard.path, path).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    guard.armed = false;
    Ok(())
}

/// Renders `fig` as a PNG of `fig.size` pixels at `path`.
///
/// The file is always PNG-encoded, whatever the extension of `path`. The parent directory is
/// created if missing. The image is written to a hidden temporary file in the same directory and
/// renamed over `path`; on any error the temporary file is removed and `path` is untouched.
///
/// Errors: [`PlotError::NoData`] when the figure has no finite point (checked before anything is
/// created; on a logarithmic axis only positive coordinates count), [`PlotError::InvalidInput`]
/// for a zero size, a non-finite explicit range or a non-positive one on a logarithmic axis,
/// [`PlotError::Io`] and [`PlotError::Backend`] for failures while writing.
pub fn render(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    let base = data_ranges(fig)?;
    let fm = ensure_font()?;
    write_atomically(path, fig.size, |root| draw_figure(root, fm, fig, base))
}

/// Renders several figures as panels of one PNG of `size` pixels at `path`, `cols` panels per row
/// (row by row, in order; each panel gets an equal share of the image and the figures' own `size` is
/// ignored). Writes atomically like [`render`].
///
/// Errors: as [`render`]; [`PlotError::NoData`] names the first figure without finite data, and
/// [`PlotError::InvalidInput`] is returned for no figures or `cols == 0`.
pub fn render_grid(
    figs: &[Figure],
    cols: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    if figs.is_empty() {
        return Err(PlotError::InvalidInput("render_grid got no figures".into()));
    }
    if cols == 0 {
        return Err(PlotError::InvalidInput(
            "render_grid needs cols >= 1".into(),
        ));
    }
    let bases = figs
        .iter()
        .map(data_ranges)
        .collect::<Result<Vec<_>, _>>()?;
    let fm = ensure_font()?;
    let cols = cols.min(figs.len());
    let rows = figs.len().div_ceil(cols);
    write_atomically(path, size, |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((rows, cols));
        for ((fig, base), panel) in figs.iter().zip(bases).zip(panels.iter()) {
            draw_figure(panel, fm, fig, base)?;
        }
        Ok(())
    })
}

/// Joins polylines into one point list for a single [`Series`], separated by `(NaN, NaN)` points.
///
/// [`Series`] already breaks its line at any point with a non-finite coordinate (nothing is drawn to
/// or from it, and it is ignored for the axis ranges), so many polylines, e.g. the pieces of the
/// iso-lines of one level from [`contour_lines`], can share one series and so one legend entry.
pub fn join_polylines(polylines: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (k, line) in polylines.iter().enumerate() {
        if k > 0 {
            out.push((f64::NAN, f64::NAN));
        }
        out.extend_from_slice(line);
    }
    out
}

/// A polyline in data units.
pub type Polyline = Vec<(f64, f64)>;

/// The iso-lines of one level: the level and its polylines (see [`contour_lines`]).
pub type LevelLines = (f64, Vec<Polyline>);

/// An edge of the grid of [`contour_lines`]: horizontal from node (i, j) to (i + 1, j) or vertical
/// from (i, j) to (i, j + 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum GridEdge {
    H(usize, usize),
    V(usize, usize),
}

/// Iso-lines of a field sampled on a rectilinear grid, by marching squares.
///
/// `x` (length nx) and `y` (length ny) are the grid's node coordinates, increasing; `z[j][i]` is the
/// value at `(x[i], y[j])` (one row per `y`). Returns, for each of `levels` in order, the level and its
/// iso-lines as polylines of `(x, y)` points: each crossing of a cell edge is placed by linear
/// interpolation between the edge's two nodes, the segments of neighbouring cells are chained into
/// polylines, and a closed iso-line ends with its first point repeated.
///
/// A node counts as above the level when `z >= level`. A saddle cell (diagonal corners on the same
/// side) is resolved by the mean of its four corners. Cells with a non-finite corner are skipped, so
/// a NaN value marks a node where the field is not defined and the iso-lines stop at the edge of the
/// defined region. Values missing from short rows count as NaN; nothing here panics on a ragged or
/// empty grid (it just yields fewer lines). Levels that are not finite give no lines.
pub fn contour_lines(x: &[f64], y: &[f64], z: &[Vec<f64>], levels: &[f64]) -> Vec<LevelLines> {
    let val = |i: usize, j: usize| -> f64 {
        z.get(j)
            .and_then(|row| row.get(i))
            .copied()
            .unwrap_or(f64::NAN)
    };
    let (nx, ny) = (x.len(), y.len());
    levels
        .iter()
        .map(|&level| {
            if !level.is_finite() || nx < 2 || ny < 2 {
                return (level, Vec::new());
            }
            // The crossing point of an edge (the same from both cells that share it).
            let point = |e: GridEdge| -> (f64, f64) {
                let ((i0, j0), (i1, j1)) = match e {
                    GridEdge::H(i, j) => ((i, j), (i + 1, j)),
                    GridEdge::V(i, j) => ((i, j), (i, j + 1)),
                };
                let (za, zb) = (val(i0, j0), val(i1, j1));
                let s = if zb != za {
                    ((level - za) / (zb - za)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                (x[i0] + s * (x[i1] - x[i0]), y[j0] + s * (y[j1] - y[j0]))
            };
            let mut segments: Vec<(GridEdge, GridEdge)> = Vec::new();
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    let c = [val(i, j), val(i + 1, j), val(i + 1, j + 1), val(i, j + 1)];
                    if c.iter().any(|v| !v.is_finite()) {
                        continue;
                    }
                    let above = c.map(|v| v >= level);
                    let code = above
                        .iter()
                        .enumerate()
                        .fold(0u8, |acc, (k, &a)| acc | (u8::from(a) << k));
                    let (b, r, t, l) = (
                        GridEdge::H(i, j),
                        GridEdge::V(i + 1, j),
                        GridEdge::H(i, j + 1),
                        GridEdge::V(i, j),
                    );
                    let centre_above = 0.25 * (c[0] + c[1] + c[2] + c[3]) >= level;
                    match code {
                        0 | 15 => {}
                        5 | 10 => {
                            // saddle: corners 00 and 11 on one side, 10 and 01 on the other
                            let isolate_10_01 = (code == 5) == centre_above;
                            if isolate_10_01 {
                                segments.push((b, r));
                                segments.push((t, l));
                            } else {
                                segments.push((l, b));
                                segments.push((r, t));
                            }
                        }
                        _ => {
                            let crossing: Vec<GridEdge> =
                                [(b, 0, 1), (r, 1, 2), (t, 3, 2), (l, 0, 3)]
                                    .iter()
                                    .filter(|(_, p, q)| above[*p] != above[*q])
                                    .map(|(e, _, _)| *e)
                                    .collect();
                            if let [e0, e1] = crossing[..] {
                                segments.push((e0, e1));
                            }
                        }
                    }
                }
            }
            (level, chain_segments(&segments, point))
        })
        .collect()
}

/// Chains marching-squares segments that share grid edges into polylines (deterministic: in the
/// order the segments were produced).
fn chain_segments(
    segments: &[(GridEdge, GridEdge)],
    point: impl Fn(GridEdge) -> (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut at: HashMap<GridEdge, Vec<usize>> = HashMap::new();
    for (k, (e0, e1)) in segments.iter().enumerate() {
        at.entry(*e0).or_default().push(k);
        at.entry(*e1).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    // The edge sequence grown from `edge`, leaving segment `from` behind.
    let walk = |mut edge: GridEdge, mut from: usize, used: &mut Vec<bool>| {
        let mut edges = Vec::new();
        while let Some(&next) = at
            .get(&edge)
            .and_then(|v| v.iter().find(|&&k| k != from && !used[k]))
        {
            used[next] = true;
            let (e0, e1) = segments[next];
            edge = if e0 == edge { e1 } else { e0 };
            edges.push(edge);
            from = next;
        }
        edges
    };
    for k in 0..segments.len() {
        if used[k] {
            continue;
        }
        used[k] = true;
        let (e0, e1) = segments[k];
        let forward = walk(e1, k, &mut used);
        let backward = walk(e0, k, &mut used);
        let mut edges: Vec<GridEdge> = backward.into_iter().rev().collect();
        edges.push(e0);
        edges.push(e1);
        edges.extend(forward);
        lines.push(edges.into_iter().map(&point).collect());
    }
    lines
}
