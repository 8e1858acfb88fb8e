//! One figure drawn into one panel: the layout (label areas, ranges, ticks), plotters' mesh, the
//! tick labels, axis descriptions and title, then the filled regions, the series, the markers and
//! notes, the legend and the frame.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::ranges::{equalize, to_axis, Ranges};
use super::raster::{stroke, visible_pieces, Area, Coverage, Pt};
use super::text::{HAlign, TextFont, TextSpec, VAlign};
use super::ticks::{linear_ticks, log_x_ticks, log_y_ticks, tick_labels, AxisTicks};
use super::{labels, legend, Figure, LegendPos, AXIS_PX, PALETTE, TICK_PX, TITLE_PX};

/// Distance between the axis and its tick labels (plotters uses twice the tick size of 5 px).
const TICK_LABEL_DIST: u32 = 10;

/// Space between the plotting area and a legend beside it, px.
const LEGEND_GAP: u32 = 16;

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
/// plotters' bold key points, the minor ticks as its light ones; values map to the nearest pixel.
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

    /// The nearest pixel (plotters' own map rounds down): the grid lines, the tick marks and their
    /// labels then sit within half a pixel of where the series put the same value.
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let r = self.inner.range();
        let t = (value - r.start) / (r.end - r.start);
        if !t.is_finite() {
            return self.inner.map(value, limit);
        }
        limit.0 + (f64::from(limit.1 - limit.0) * t).round() as i32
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

/// Height of the axis description line (capitals plus descenders), px.
fn desc_height(fm: &TextFont) -> u32 {
    (fm.cap(AXIS_PX) + fm.descent(AXIS_PX)).ceil() as u32
}

/// Decides the ranges, ticks and label areas of one panel whose chart area is `area`.
fn layout(area: &Area<'_>, fm: &TextFont, fig: &Figure, base: Ranges) -> Layout {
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

/// The pixel mapping of one panel's plotting area: axis units to pixels relative to its top left.
pub(super) struct PixelMap {
    x: (f64, f64),
    y: (f64, f64),
    log_x: bool,
    log_y: bool,
    /// Width and height of the plotting area less one, px: the data range spans pixel centres
    /// `0..=span_w` and `0..=span_h`.
    pub span_w: f64,
    pub span_h: f64,
}

impl PixelMap {
    /// A data point in pixels (non-finite when it cannot be shown on a logarithmic axis).
    pub fn px(&self, p: Pt) -> Pt {
        let (x, y) = (to_axis(p.0, self.log_x), to_axis(p.1, self.log_y));
        (
            (x - self.x.0) / (self.x.1 - self.x.0) * self.span_w,
            self.span_h - (y - self.y.0) / (self.y.1 - self.y.0) * self.span_h,
        )
    }

    /// Whether a pixel point is finite and inside the plotting area.
    pub fn inside(&self, p: Pt) -> bool {
        p.0.is_finite()
            && p.1.is_finite()
            && (0.0..=self.span_w).contains(&p.0)
            && (0.0..=self.span_h).contains(&p.1)
    }
}

/// The colour of each series: its own, or the palette's by series index.
fn series_colors(fig: &Figure) -> Vec<RGBColor> {
    fig.series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (r, g, b) = s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
            RGBColor(r, g, b)
        })
        .collect()
}

/// Draws one figure into `panel` (which is filled white first).
pub(super) fn draw_figure(
    panel: &Area<'_>,
    fm: &TextFont,
    fig: &Figure,
    base: Ranges,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    panel.fill(&WHITE).map_err(err)?;
    let colors = series_colors(fig);
    let entries = legend::entries(fig, &colors);
    let legend_size = (fig.legend != LegendPos::None && !entries.is_empty())
        .then(|| legend::box_size(fm, &entries));
    // A legend beside the plot takes its width (and the gap) from the right margin.
    let right = match (fig.legend, legend_size) {
        (LegendPos::OutsideRight, Some((w, _))) => (w as u32 + LEGEND_GAP + 8).max(34),
        _ => 34,
    };
    let (margin_top, margin_left) = (10, 12);
    let inner = panel.margin(margin_top, 10, margin_left, right);
    let title_h = if fig.title.is_empty() {
        0
    } else {
        fm.line_height(TITLE_PX).ceil() as u32 + 14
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

    // All text outside the plotting area goes into one layer, blended once.
    let (panel_w, panel_h) = panel.dim_in_pixel();
    let mut text = Coverage::new(panel_w, panel_h);

    // Tick labels at plotters' own tick positions.
    let tick = |h, v| TextSpec::new(TICK_PX, h, v);
    for (&v, label) in lay.x_ticks.major.iter().zip(&lay.x_ticks.labels) {
        let px = chart.backend_coord(&(v, lay.y.0)).0 - bx;
        let at = (f64::from(px), f64::from(pb + TICK_LABEL_DIST as i32));
        fm.rasterise(&mut text, label, at, tick(HAlign::Center, VAlign::CapTop));
    }
    for (&v, label) in lay.y_ticks.major.iter().zip(&lay.y_ticks.labels) {
        let py = chart.backend_coord(&(lay.x.0, v)).1 - by;
        let at = (f64::from(pl - 1 - TICK_LABEL_DIST as i32), f64::from(py));
        fm.rasterise(&mut text, label, at, tick(HAlign::Right, VAlign::CapMiddle));
    }

    // Axis descriptions and title.
    let mid_x = 0.5 * f64::from(pl + pr);
    if !fig.x_label.is_empty() {
        let at = (mid_x, f64::from(pb + lay.x_area as i32));
        let spec = TextSpec::new(AXIS_PX, HAlign::Center, VAlign::Bottom);
        fm.rasterise(&mut text, &fig.x_label, at, spec);
    }
    if !fig.y_label.is_empty() {
        let at = (
            f64::from(pl - lay.y_area as i32 + 2),
            0.5 * f64::from(pt + pb),
        );
        let spec = TextSpec {
            vertical: true,
            ..TextSpec::new(AXIS_PX, HAlign::Center, VAlign::CapTop)
        };
        fm.rasterise(&mut text, &fig.y_label, at, spec);
    }
    if !fig.title.is_empty() {
        // Centred over the plotting area, but kept inside the panel (shrunk if it cannot fit).
        let panel_w = f64::from(panel_w);
        let full = fm.width(&fig.title, TITLE_PX);
        let size = if full > panel_w - 12.0 {
            (TITLE_PX * (panel_w - 12.0) / full).max(12.0).floor()
        } else {
            TITLE_PX
        };
        let half = 0.5 * fm.width(&fig.title, size) + 6.0;
        let cx = mid_x.min(panel_w - half).max(half);
        let spec = TextSpec::new(size, HAlign::Center, VAlign::CapTop);
        fm.rasterise(&mut text, &fig.title, (cx, f64::from(margin_top + 4)), spec);
    }
    text.blit(panel, BLACK, 1.0)?;

    // Everything else is drawn in pixel coordinates relative to the plotting area.
    let plot = chart.plotting_area().strip_coord_spec();
    let (pw, ph) = plot.dim_in_pixel();
    let map = PixelMap {
        x: lay.x,
        y: lay.y,
        log_x: fig.log_x,
        log_y: fig.log_y,
        span_w: f64::from(pw.max(2) - 1),
        span_h: f64::from(ph.max(2) - 1),
    };

    // Filled regions, under everything else: their convex polygons added to one layer, so that
    // polygons sharing an edge cover it fully.
    for r in &fig.regions {
        let mut layer = Coverage::new(pw, ph);
        for poly in &r.polygons {
            let px: Vec<Pt> = poly.iter().map(|&p| map.px(p)).collect();
            layer.convex_add(&px);
        }
        let (cr, cg, cb) = r.color;
        layer.blit(&plot, RGBColor(cr, cg, cb), r.opacity.clamp(0.0, 1.0))?;
    }

    // Series; their union is the "ink" that marker labels keep clear of.
    let mut ink = Coverage::new(pw, ph);
    for (s, &color) in fig.series.iter().zip(&colors) {
        let mut layer = Coverage::new(pw, ph);
        let px: Vec<Pt> = s.points.iter().map(|&p| map.px(p)).collect();
        let finite: Vec<Pt> = px
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if s.line {
            if let [p] = finite[..] {
                // A one-point series has no line: show the point (unless it gets a marker).
                if map.inside(p) && s.marker.is_none() {
                    layer.segment(p, p, f64::from(s.width.max(1)) + 1.0);
                }
            } else {
                for piece in visible_pieces(&px, map.span_w, map.span_h) {
                    stroke(&mut layer, &piece, s.dash, s.width);
                }
            }
        }
        if let Some(shape) = s.marker {
            for &p in finite.iter().filter(|&&p| map.inside(p)) {
                shape.add(&mut layer, p, s.width);
            }
        }
        layer.blit(&plot, color, 1.0)?;
        ink.max_with(&layer);
    }

    // Legend: in a corner of the plotting area (which marker labels then keep clear of), or beside
    // it.
    let inside_at = legend_size.and_then(|(box_w, box_h)| {
        let inset = 12.0;
        let (pwf, phf) = (f64::from(pw), f64::from(ph));
        match fig.legend {
            LegendPos::UpperLeft => Some((inset, inset)),
            LegendPos::UpperRight => Some((pwf - inset - box_w, inset)),
            LegendPos::LowerLeft => Some((inset, phf - inset - box_h)),
            LegendPos::LowerRight => Some((pwf - inset - box_w, phf - inset - box_h)),
            LegendPos::OutsideRight | LegendPos::None => None,
        }
    });
    if let (Some(at), Some((box_w, box_h))) = (inside_at, legend_size) {
        ink.fill_rect(at.0, at.1, at.0 + box_w, at.1 + box_h);
    }

    labels::draw_markers(&plot, fm, fig, &map, &mut ink)?;
    labels::draw_notes(&plot, fm, fig, &map)?;

    if let Some(at) = inside_at {
        legend::draw(&plot, fm, &entries, at)?;
    } else if fig.legend == LegendPos::OutsideRight && legend_size.is_some() {
        let at = (f64::from(pr + LEGEND_GAP as i32), f64::from(pt));
        legend::draw(panel, fm, &entries, at)?;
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
