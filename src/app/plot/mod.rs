//! PNG figures in pure Rust, with a bundled font.
//!
//! This module draws 2-D plots (time histories, trajectories, parameter sweeps, contour maps,
//! distributions) into PNG images with [`plotters`]' bitmap backend. Text is set in the DejaVu Sans
//! font that ships inside the crate (`assets/fonts/DejaVuSans.ttf`, licence in
//! `assets/fonts/LICENSE-DejaVu.txt`), read by [`ab_glyph`], so no system font library (fontconfig,
//! freetype) is needed at build or run time.
//!
//! A figure is plain data ([`Figure`], [`Series`], [`Marker`], [`Region`], [`Note`]);
//! [`render_png`] turns one figure into the bytes of one PNG and [`render_grid_png`] places several
//! figures as panels of one PNG. The same data give the same bytes. Either axis can be logarithmic
//! ([`Figure::log_x`], [`Figure::log_y`]), a series can carry point markers ([`Series::markers`],
//! [`MarkerShape`]) with or without its line, a region of a sampled field can be filled
//! ([`Region`]), and the legend can go beside the plot ([`LegendPos::OutsideRight`]).
//!
//! [`render`] and [`render_grid`] write the PNG to a path (creating its folder). They do not write
//! atomically themselves: this room may not use its neighbour `app::io` (the rooms of one rank are
//! independent, `tests/arch_layers.rs`), so all-or-nothing output is the caller's, through
//! `app::io::FileSet::add_with` (which hands the renderer a temporary path and renames it when every
//! file of the set is complete) or `app::io::write_atomic` of [`render_png`]'s bytes, as
//! `app::figures` and the commands do.
//!
//! The rooms of the engine, one idea each: [`ticks`] (tick positions and the number format),
//! `ranges` (axis ranges), `text` (glyph layout), `raster` (anti-aliased strokes, dashes, clipping,
//! fills and the coverage layer), [`contour`] (marching squares: iso-lines and filled regions),
//! `panel` (one figure's layout and drawing), `legend`, `labels` (markers and notes placed clear of
//! the data) and `encode` (the PNG encoder). plotters draws the grid, the axes and the tick marks;
//! everything else is rasterised here, anti-aliased, because plotters' own wide lines are aliased and
//! its text path spaces letters unevenly (see `text`).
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

use std::path::{Path, PathBuf};

pub mod contour;
mod encode;
mod labels;
mod legend;
mod panel;
mod ranges;
mod raster;
mod text;
pub mod ticks;

pub use contour::{contour_lines, join_polylines, keep_where, region_polygons, GridRegion};
pub use contour::{LevelLines, Polyline};
pub use ticks::format_number;

/// Title font size, px.
pub const TITLE_PX: f64 = 26.0;
/// Axis description font size, px.
pub const AXIS_PX: f64 = 22.0;
/// Tick label font size, px.
pub const TICK_PX: f64 = 18.0;
/// Legend font size, px.
pub const LEGEND_PX: f64 = 18.0;
/// Marker label and note font size, px.
pub const MARKER_PX: f64 = 16.0;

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

/// Shape of the point markers of a [`Series`] (see [`Series::markers`]).
///
/// Markers are filled (the crosses are stroked) in the series' colour, centred on each point, and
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
    /// An upright cross ("+"), e.g. for the nodes of a sampling grid.
    Plus,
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
///
/// The label goes to the upper right of the point unless it would cover drawn lines, markers or
/// other labels there: then to whichever of the positions around the point (lower right, upper left,
/// lower left, right, left, above, below; then the same further out, with a thin leader line to the
/// point) covers the least of them, on a light white backing so that it stays legible.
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

/// A text note at a point of the plot, centred on it, without a dot (e.g. the name of a region).
/// Notes do not count as data for the axis ranges, and are not moved.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// Abscissa of the note's centre, data units.
    pub x: f64,
    /// Ordinate of the note's centre (the middle of its capitals), data units.
    pub y: f64,
    /// The text.
    pub text: String,
}

/// A filled region of the plane: convex polygons in data units, drawn as one translucent fill under
/// the series (the grid lines show through it; polygons that share an edge join without a seam).
///
/// [`Region::new`] fills where a field sampled on a rectilinear grid is at or above zero, read as by
/// [`contour_lines`], so the fill's edge is exactly the field's zero iso-line; [`Region::polygons`]
/// takes the pieces of a [`GridRegion`] (e.g. an intersection of such regions) or any convex
/// polygons. The polygons' vertices count as data for the axis ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Legend text (a filled swatch); empty: no legend entry.
    pub label: String,
    /// Convex polygons `(x, y)` in data units.
    pub polygons: Vec<Polyline>,
    /// Fill colour `(r, g, b)`.
    pub color: (u8, u8, u8),
    /// Opacity of the fill, 0 to 1 (default 0.35).
    pub opacity: f64,
}

impl Region {
    /// The region where `z >= 0` on the grid `x` by `y` (`z[j][i]` at `(x[i], y[j])`), in a light
    /// blue at opacity 0.35.
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64], z: &[Vec<f64>]) -> Self {
        Region::polygons(label, region_polygons(x, y, z, 0.0))
    }

    /// A region made of the given convex polygons (data units), in a light blue at opacity 0.35.
    pub fn polygons(label: impl Into<String>, polygons: Vec<Polyline>) -> Self {
        Region {
            label: label.into(),
            polygons,
            color: (110, 160, 220),
            opacity: 0.35,
        }
    }

    /// Sets the fill colour.
    pub fn color(mut self, r: u8, g: u8, b: u8) -> Self {
        self.color = (r, g, b);
        self
    }

    /// Sets the opacity (clamped to 0..=1 when drawn).
    pub fn opacity(mut self, opacity: f64) -> Self {
        self.opacity = opacity;
        self
    }

    /// The vertices of the polygons, data units.
    fn corners(&self) -> Vec<(f64, f64)> {
        self.polygons.iter().flatten().copied().collect()
    }
}

/// Where the legend box goes: in a corner of the plotting area, or beside it.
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
    /// To the right of the plotting area, top-aligned with it: the plotting area is narrowed to make
    /// room, so the legend never covers data and the axes keep their ranges.
    OutsideRight,
    /// No legend.
    None,
}

/// A 2-D plot: axes, filled regions, series, labelled markers, notes and a legend.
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
    /// Filled regions, drawn under the series (see [`Region`]).
    pub regions: Vec<Region>,
    /// Text notes (see [`Note`]).
    pub notes: Vec<Note>,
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
            regions: Vec::new(),
            notes: Vec::new(),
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

    /// Adds a filled region (drawn under the series, in the order added).
    pub fn region(mut self, region: Region) -> Self {
        self.regions.push(region);
        self
    }

    /// Adds a text note centred at `(x, y)` (data units).
    pub fn note(mut self, x: f64, y: f64, text: impl Into<String>) -> Self {
        self.notes.push(Note {
            x,
            y,
            text: text.into(),
        });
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
    /// A file-system operation failed (creating the directory, writing the image).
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
    /// Drawing failed inside plotters, or the PNG encoder failed.
    #[error("plot backend error: {0}")]
    Backend(String),
}

/// Renders `fig` as the bytes of a PNG of `fig.size` pixels (8-bit RGB). The same figure gives the
/// same bytes.
///
/// Errors: [`PlotError::NoData`] when the figure has no finite point (series, marker or region; on
/// a logarithmic axis only positive coordinates count), [`PlotError::InvalidInput`] for a zero
/// size, a non-finite explicit range or a non-positive one on a logarithmic axis,
/// [`PlotError::Backend`] when drawing or encoding fails.
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    let base = ranges::data_ranges(fig)?;
    let font = text::font()?;
    encode::png(fig.size, |root| panel::draw_figure(root, font, fig, base))
}

/// Renders several figures as panels of one PNG of `size` pixels, `cols` panels per row (row by
/// row, in order; each panel gets an equal share of the image and the figures' own `size` is
/// ignored), and returns its bytes.
///
/// Errors: as [`render_png`]; [`PlotError::NoData`] names the first figure without finite data, and
/// [`PlotError::InvalidInput`] is returned for no figures or `cols == 0`.
pub fn render_grid_png(
    figs: &[Figure],
    cols: usize,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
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
        .map(ranges::data_ranges)
        .collect::<Result<Vec<_>, _>>()?;
    let font = text::font()?;
    let cols = cols.min(figs.len());
    let rows = figs.len().div_ceil(cols);
    encode::png(size, |root| {
        root.fill(&plotters::style::WHITE)
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((rows, cols));
        for ((fig, base), panel) in figs.iter().zip(bases).zip(panels.iter()) {
            panel::draw_figure(panel, font, fig, base)?;
        }
        Ok(())
    })
}

/// Writes `bytes` to `path`, creating its folder.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PlotError::Io { path, source }
    };
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    std::fs::write(path, bytes).map_err(io(path))
}

/// Renders `fig` ([`render_png`]) and writes the PNG to `path` (whatever its extension), creating
/// the folder. Nothing is created when rendering fails; the write itself is not atomic (module
/// documentation: stage it with `app::io::FileSet::add_with` for that).
///
/// Errors: as [`render_png`], and [`PlotError::Io`] when the folder or the file cannot be written.
pub fn render(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    write_file(path, &render_png(fig)?)
}

/// Renders panels ([`render_grid_png`]) and writes the PNG to `path` like [`render`].
///
/// Errors: as [`render_grid_png`], and [`PlotError::Io`] when the folder or the file cannot be
/// written.
pub fn render_grid(
    figs: &[Figure],
    cols: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    write_file(path, &render_grid_png(figs, cols, size)?)
}
