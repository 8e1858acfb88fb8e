//! What the figures show, read back from the pixels: the PNGs are decoded (with the `png` crate the
//! renderer encodes with) and checked against the data they were drawn from.
//!
//! - a series is drawn where its data say: the pixel nearest each data point, mapped with the frame
//!   found in the image, has the series' colour, and no pixel of that colour lies far from the
//!   mapped polyline;
//! - text is as wide as the font says: the ink of a title (horizontal) and of a y-axis description
//!   (vertical) spans the advance widths plus kerning from ab_glyph, less the first glyph's left and
//!   the last glyph's right side bearing;
//! - ticks land on round values (linear axis) and on powers of ten (logarithmic axis);
//! - the same figure gives the same bytes;
//! - the tuning contour fills its feasible region, leaves the rest unfilled, keeps its legend beside
//!   the plot and marks the optimum where it is;
//! - one small figure matches a golden image (`tests/golden/small_figure.png`) within stated
//!   tolerances (set `TETHER_UPDATE_GOLDEN=1` to rewrite it after an intended change, and look at it).
//!
//! Every tolerance is a named constant with its reason.

use ab_glyph::{Font, FontRef};
use std::path::Path;
use tether_deploy::app::plot::{
    render_png, Dash, Figure, LegendPos, MarkerShape, Region, Series, AXIS_PX, TITLE_PX,
};
use tether_deploy::design::tuning::{Constraint, Evaluation, GridResult, Margin, Outcome};

/// The font the renderer bundles, read here independently of it.
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// A decoded 8-bit RGB image.
struct Image {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Image {
    fn decode(bytes: &[u8]) -> Image {
        let decoder = png::Decoder::new(bytes);
        let mut reader = decoder.read_info().expect("a PNG header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("PNG image data");
        assert_eq!(info.color_type, png::ColorType::Rgb, "8-bit RGB expected");
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        Image {
            w: info.width as usize,
            h: info.height as usize,
            rgb: buf,
        }
    }

    fn at(&self, x: usize, y: usize) -> [u8; 3] {
        let k = 3 * (y * self.w + x);
        [self.rgb[k], self.rgb[k + 1], self.rgb[k + 2]]
    }

    /// Pure black (the axes, the frame and the tick marks are drawn in exact black).
    fn black(&self, x: usize, y: usize) -> bool {
        self.at(x, y).iter().all(|&c| c <= BLACK_MAX)
    }

    /// The frame around the plotting area: columns (left, right) and rows (top, bottom) of its lines,
    /// found as the outermost columns and rows that are black over most of the frame's extent.
    fn frame(&self) -> (usize, usize, usize, usize) {
        let col = |x: usize| (0..self.h).filter(|&y| self.black(x, y)).count();
        let row = |y: usize| (0..self.w).filter(|&x| self.black(x, y)).count();
        let cmax = (0..self.w).map(col).max().unwrap();
        let rmax = (0..self.h).map(row).max().unwrap();
        let cols: Vec<usize> = (0..self.w).filter(|&x| col(x) * 10 >= cmax * 9).collect();
        let rows: Vec<usize> = (0..self.h).filter(|&y| row(y) * 10 >= rmax * 9).collect();
        (
            cols[0],
            *cols.last().unwrap(),
            rows[0],
            *rows.last().unwrap(),
        )
    }
}

/// A channel at or below this is black (exact black is 0; 10 leaves room for nothing but rounding).
const BLACK_MAX: u8 = 10;

/// Data to pixel centres for an explicit range, from the frame: the data range spans the pixels
/// just inside the frame lines (x0 at `left + 1`, x1 at `right - 1`; y1 at `top + 1`, y0 at
/// `bottom - 1`).
struct Mapping {
    frame: (usize, usize, usize, usize),
    x: (f64, f64),
    y: (f64, f64),
}

impl Mapping {
    fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let (l, r, t, b) = self.frame;
        let (l, r, t, b) = (
            l as f64 + 1.0,
            r as f64 - 1.0,
            t as f64 + 1.0,
            b as f64 - 1.0,
        );
        (
            l + (x - self.x.0) / (self.x.1 - self.x.0) * (r - l),
            b - (y - self.y.0) / (self.y.1 - self.y.0) * (b - t),
        )
    }

    /// Pixel column to data x.
    fn x_of(&self, col: f64) -> f64 {
        let (l, r) = (self.frame.0 as f64 + 1.0, self.frame.1 as f64 - 1.0);
        self.x.0 + (col - l) / (r - l) * (self.x.1 - self.x.0)
    }

    /// Pixel row to data y.
    fn y_of(&self, row: f64) -> f64 {
        let (t, b) = (self.frame.2 as f64 + 1.0, self.frame.3 as f64 - 1.0);
        self.y.0 + (b - row) / (b - t) * (self.y.1 - self.y.0)
    }
}

/// Distance from `p` to the polyline `line`, px.
fn distance_to(line: &[(f64, f64)], p: (f64, f64)) -> f64 {
    line.windows(2)
        .map(|s| {
            let (a, b) = (s[0], s[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

const SERIES_RGB: (u8, u8, u8) = (220, 20, 20);
const SERIES_WIDTH: u32 = 3;

/// The nearest pixel to a data point is at most this far from the mapped point (half a pixel
/// diagonal), so its centre lies within 0.71 px of the line's centre; a line of width 3 covers such a
/// pixel fully, so it has the series' colour exactly up to the rounding of the blend.
const COLOR_TOL: u8 = 2;

/// "Of the series' colour": red exceeding green and blue by this much, i.e. a coverage above about
/// a third (white blended with (220, 20, 20)).
const REDDISH: i32 = 70;

/// No reddish pixel lies further from the mapped polyline than half the line width plus one pixel
/// (the anti-aliased fringe).
fn far_px() -> f64 {
    0.5 * f64::from(SERIES_WIDTH) + 1.0
}

/// The sine figure of the position tests: explicit ranges, no legend.
fn sine_figure() -> (Figure, Vec<(f64, f64)>) {
    let pts: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let x = f64::from(i) * 0.025;
            (x, x.sin())
        })
        .collect();
    let (r, g, b) = SERIES_RGB;
    let fig = Figure::new("", "x, m", "y, m")
        .series(
            Series::new("sin x", pts.clone())
                .color(r, g, b)
                .width(SERIES_WIDTH),
        )
        .x_range(0.0, 10.0)
        .y_range(-1.5, 1.5)
        .size(700, 450)
        .legend(LegendPos::None);
    (fig, pts)
}

#[test]
fn a_series_is_drawn_where_its_data_say() {
    let (fig, pts) = sine_figure();
    let img = Image::decode(&render_png(&fig).unwrap());
    let map = Mapping {
        frame: img.frame(),
        x: (0.0, 10.0),
        y: (-1.5, 1.5),
    };
    let (r, g, b) = SERIES_RGB;
    for &(x, y) in pts.iter().step_by(8) {
        let (px, py) = map.px((x, y));
        let (i, j) = (px.round() as usize, py.round() as usize);
        let c = img.at(i, j);
        let close = c
            .iter()
            .zip([r, g, b])
            .all(|(&a, e)| a.abs_diff(e) <= COLOR_TOL);
        assert!(
            close,
            "({x}, {y}) -> pixel ({i}, {j}) is {c:?}, not {SERIES_RGB:?}"
        );
    }
    let line: Vec<(f64, f64)> = pts.iter().map(|&p| map.px(p)).collect();
    let mut reddish = 0;
    for j in 0..img.h {
        for i in 0..img.w {
            let [cr, cg, cb] = img.at(i, j).map(i32::from);
            if cr - cg.max(cb) > REDDISH {
                reddish += 1;
                let d = distance_to(&line, (i as f64, j as f64));
                assert!(
                    d <= far_px(),
                    "pixel ({i}, {j}) of the series' colour is {d:.2} px from the line"
                );
            }
        }
    }
    // Width 3 along a curve about 1500 px long: thousands of pixels, not a handful.
    assert!(
        reddish > 3000,
        "only {reddish} pixels of the series' colour"
    );
}

/// The ink width of a text run's pixels may differ from the outline's extent by one pixel at each
/// end: a pixel at the edge is counted as ink when its coverage exceeds [`INK_LEVEL`], which
/// includes or drops a partly covered pixel depending on the sub-pixel position. (Dropping the side
/// bearings, as plotters' text path does, would make a run tens of pixels narrower.)
const INK_WIDTH_TOL_PX: f64 = 2.0;

/// A channel below this is ink (a coverage above about 0.2 of black on white).
const INK_LEVEL: u8 = 204;

/// The extent from the first to the last glyph's ink of `text` at `size` px, from ab_glyph's
/// metrics: advances plus pair kerning, from the first glyph's left bearing to the right edge of the
/// last glyph's outline. Also the plain sum of advances, for the message.
fn ink_extent(text: &str, size: f64) -> (f64, f64) {
    let font = FontRef::try_from_slice(FONT).unwrap();
    let s = size / f64::from(font.height_unscaled());
    let ids: Vec<_> = text.chars().map(|c| font.glyph_id(c)).collect();
    let mut pen = 0.0;
    let mut pens = Vec::new();
    for (k, &g) in ids.iter().enumerate() {
        if k > 0 {
            pen += f64::from(font.kern_unscaled(ids[k - 1], g)) * s;
        }
        pens.push(pen);
        pen += f64::from(font.h_advance_unscaled(g)) * s;
    }
    let first = font.outline(ids[0]).unwrap().bounds.min.x;
    let last = font.outline(*ids.last().unwrap()).unwrap().bounds.max.x;
    let ink = pens.last().unwrap() + f64::from(last) * s - f64::from(first) * s;
    (ink, pen)
}

#[test]
fn text_ink_matches_the_fonts_advance_widths() {
    // Kerned pairs of the font's kern table ("Te", "Ta", "AV") and round and straight letters.
    let title = "Tether AVAILABLE Tab";
    let y_label = "Velocity of deployment, m/s";
    let (fig, _) = sine_figure();
    let mut fig = fig.size(900, 500);
    fig.title = title.into();
    fig.y_label = y_label.into();
    let img = Image::decode(&render_png(&fig).unwrap());
    let (fl, _, ft, _) = img.frame();
    let ink = |x: usize, y: usize| img.at(x, y).iter().any(|&c| c < INK_LEVEL);

    // The title: the rows above the frame (less the half of the top y tick label that rises above it).
    let rows = 0..ft - 10;
    let cols: Vec<usize> = (0..img.w)
        .filter(|&x| rows.clone().any(|y| ink(x, y)))
        .collect();
    let measured = (cols.last().unwrap() - cols[0] + 1) as f64;
    let (expected, advances) = ink_extent(title, TITLE_PX);
    assert!(
        (measured - expected).abs() <= INK_WIDTH_TOL_PX,
        "title ink {measured} px, font {expected:.1} px (advances {advances:.1} px)"
    );

    // The y-axis description: the leftmost ink, read upwards; its columns are those within a line
    // height of the first inked column (the tick labels are further right).
    let first = (0..fl).find(|&x| (0..img.h).any(|y| ink(x, y))).unwrap();
    let band = first..first + (AXIS_PX as usize);
    let rows: Vec<usize> = (0..img.h)
        .filter(|&y| band.clone().any(|x| ink(x, y)))
        .collect();
    let measured = (rows.last().unwrap() - rows[0] + 1) as f64;
    let (expected, advances) = ink_extent(y_label, AXIS_PX);
    assert!(
        (measured - expected).abs() <= INK_WIDTH_TOL_PX,
        "y label ink {measured} px, font {expected:.1} px (advances {advances:.1} px)"
    );
}

/// A tick mark's column maps back to data within this many pixels of its round value: a tick is
/// drawn at the nearest whole pixel to its exact position (half a pixel), and nothing else moves it
/// (the frame found in the image puts the data range on pixel centres exactly); the rest is margin
/// for rounding.
const TICK_POS_TOL_PX: f64 = 0.75;

/// Columns of isolated tick marks below the frame's bottom line that reach `depth` px down.
fn x_tick_columns(img: &Image, depth: usize) -> Vec<usize> {
    let (l, r, _, b) = img.frame();
    (l + 1..r)
        .filter(|&x| (b + 1..=b + depth).all(|y| img.black(x, y)))
        .filter(|&x| !img.black(x - 1, b + 1) && !img.black(x + 1, b + 1))
        .collect()
}

/// Rows of isolated tick marks left of the frame's left line that reach `depth` px out.
fn y_tick_rows(img: &Image, depth: usize) -> Vec<usize> {
    let (l, _, t, b) = img.frame();
    (t + 1..b)
        .filter(|&y| (l - depth..l).all(|x| img.black(x, y)))
        .filter(|&y| !img.black(l - 1, y - 1) && !img.black(l - 1, y + 1))
        .collect()
}

#[test]
fn ticks_land_on_round_values() {
    let (fig, _) = sine_figure();
    let img = Image::decode(&render_png(&fig).unwrap());
    let map = Mapping {
        frame: img.frame(),
        x: (0.0, 10.0),
        y: (-1.5, 1.5),
    };
    let px_per_x = (map.frame.1 - map.frame.0 - 2) as f64 / 10.0;
    let px_per_y = (map.frame.3 - map.frame.2 - 2) as f64 / 3.0;
    let check = |values: Vec<f64>, px_per_unit: f64, axis: &str| {
        assert!(values.len() >= 3, "{axis}: ticks {values:?}");
        let step = values[1] - values[0];
        let mag = 10f64.powf(step.log10().floor());
        let nice = [1.0, 2.0, 2.5, 5.0, 10.0]
            .into_iter()
            .map(|m| m * mag)
            .min_by(|a, b| (a - step).abs().total_cmp(&(b - step).abs()))
            .unwrap();
        for v in values {
            let round = (v / nice).round() * nice;
            assert!(
                (v - round).abs() * px_per_unit <= TICK_POS_TOL_PX,
                "{axis}: tick at {v} is not at a multiple of {nice}"
            );
        }
    };
    let xs: Vec<f64> = x_tick_columns(&img, 3)
        .into_iter()
        .map(|c| map.x_of(c as f64))
        .collect();
    check(xs, px_per_x, "x");
    let ys: Vec<f64> = y_tick_rows(&img, 3)
        .into_iter()
        .rev()
        .map(|r| map.y_of(r as f64))
        .collect();
    check(ys, px_per_y, "y");

    // A logarithmic axis over five decades: the long (labelled) ticks at powers of ten.
    let fig = Figure::new("", "f, Hz", "y")
        .series(Series::new("s", [(0.01, 1.0), (1000.0, 2.0)]))
        .x_range(0.01, 1000.0)
        .log_x(true)
        .size(700, 450)
        .legend(LegendPos::None);
    let img = Image::decode(&render_png(&fig).unwrap());
    let map = Mapping {
        frame: img.frame(),
        x: (-2.0, 3.0),
        y: (0.0, 1.0),
    };
    let px_per_decade = (map.frame.1 - map.frame.0 - 2) as f64 / 5.0;
    let decades: Vec<f64> = x_tick_columns(&img, 4)
        .into_iter()
        .map(|c| map.x_of(c as f64))
        .collect();
    assert_eq!(decades.len(), 6, "{decades:?}");
    for d in decades {
        assert!(
            (d - d.round()).abs() * px_per_decade <= TICK_POS_TOL_PX,
            "log tick at 10^{d}"
        );
    }
}

#[test]
fn the_same_figure_gives_the_same_bytes() {
    let (fig, _) = sine_figure();
    let fig = fig.marker(5.0, 0.0, "centre").legend(LegendPos::UpperRight);
    assert_eq!(render_png(&fig).unwrap(), render_png(&fig).unwrap());
}

/// A synthetic tuning grid: feasible where b >= a - 2 (V_min) and a + b <= 7 (F_max), the criterion
/// 1000 (a + b) s, on a 9 x 9 grid over [2, 6] x [0, 4].
fn synthetic_grid() -> GridResult {
    let lin = |lo: f64, hi: f64| {
        (0..9)
            .map(|i| lo + (hi - lo) * f64::from(i) / 8.0)
            .collect::<Vec<_>>()
    };
    let (a, b) = (lin(2.0, 6.0), lin(0.0, 4.0));
    let margin = |constraint, limit, margin| Margin {
        constraint,
        limit,
        value: f64::NAN,
        t: 0.0,
        margin,
    };
    let mut evals = Vec::new();
    for &bj in &b {
        for &ai in &a {
            evals.push(Evaluation {
                a: ai,
                b: bj,
                v0: 2.5,
                criterion: 1000.0 * (ai + bj),
                t_end: 1000.0 * (ai + bj),
                outcome: Outcome::Stopped,
                margins: vec![
                    margin(Constraint::VMin, 0.02, 0.02 * (bj - (ai - 2.0))),
                    margin(Constraint::FMax, 0.6, 0.6 * (7.0 - ai - bj) / 4.0),
                ],
            });
        }
    }
    GridResult {
        a,
        b,
        v0: 2.5,
        evals,
        criterion_name: "deployment time".into(),
        criterion_unit: "s".into(),
        constraints: vec![Constraint::VMin, Constraint::FMax],
        limits: vec![(Constraint::VMin, 0.02), (Constraint::FMax, 0.6)],
    }
}

/// The feasible fill's colour over white: (90, 180, 90) at opacity 0.3.
const FILL_RGB: [u8; 3] = [205, 233, 205];

/// A fill pixel differs from [`FILL_RGB`] by at most the rounding of the blend, or lies on a grid
/// line (light grey under the fill).
const FILL_TOL: u8 = 12;

#[test]
fn the_tuning_contour_shows_its_feasible_region_and_optimum() {
    let grid = synthetic_grid();
    let optimum = grid.evals[9 * 2 + 1].clone(); // a = 2.5, b = 1 (feasible)
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures_content");
    let path = dir.join("tune_contour.png");
    tether_deploy::app::figures::tune_contour(&grid, &optimum, &path).unwrap();
    let img = Image::decode(&std::fs::read(&path).unwrap());
    let map = Mapping {
        frame: img.frame(),
        x: (2.0, 6.0),
        y: (0.0, 4.0),
    };
    let fill_share = |x: f64, y: f64| {
        let (px, py) = map.px((x, y));
        let (i, j) = (px.round() as usize, py.round() as usize);
        let n = (j - 6..=j + 6)
            .flat_map(|y| (i - 6..=i + 6).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                img.at(x, y)
                    .iter()
                    .zip(FILL_RGB)
                    .all(|(&c, f)| c.abs_diff(f) <= FILL_TOL)
            })
            .count();
        n as f64 / 169.0
    };
    // Deep inside the feasible triangle (away from its edges, between the iso-lines' pixels) most of
    // a 13 x 13 patch is fill; far outside, none of it.
    for (x, y) in [(2.6, 2.9), (3.2, 3.3), (2.3, 1.6)] {
        let s = fill_share(x, y);
        assert!(
            s > 0.5,
            "({x}, {y}) is feasible but only {s:.2} of its patch is filled"
        );
    }
    for (x, y) in [(5.5, 0.5), (5.5, 3.5), (4.5, 0.5)] {
        let s = fill_share(x, y);
        assert_eq!(
            s, 0.0,
            "({x}, {y}) is infeasible but {s:.2} of its patch is filled"
        );
    }
    // The axes end at the grid's box and the legend is beside the plot: ink right of the frame.
    let (_, r, t, b) = map.frame;
    assert!(r < img.w * 4 / 5, "the plot takes the whole width");
    let legend_ink = (r + 8..img.w)
        .flat_map(|x| (t..b).map(move |y| (x, y)))
        .filter(|&(x, y)| img.at(x, y).iter().any(|&c| c < INK_LEVEL))
        .count();
    assert!(
        legend_ink > 1000,
        "no legend beside the plot ({legend_ink} ink pixels)"
    );
    // The optimum's dot (near-black, 20, 20, 20) is at its point.
    let (px, py) = map.px((optimum.a, optimum.b));
    let c = img.at(px.round() as usize, py.round() as usize);
    assert!(c.iter().all(|&v| v <= 30), "no dot at the optimum: {c:?}");
}

/// The golden image: a small figure with every kind of element (title, ticks, axis descriptions,
/// a filled region, solid and dashed lines, markers, a labelled point, a legend).
fn golden_figure() -> Figure {
    let x: Vec<f64> = (0..=10).map(f64::from).collect();
    let y: Vec<f64> = (0..=6).map(f64::from).collect();
    let z: Vec<Vec<f64>> = y
        .iter()
        .map(|&b| x.iter().map(|&a| 4.0 - (a - 6.0).abs() - 0.5 * b).collect())
        .collect();
    Figure::new("Golden figure", "t, s", "L, km")
        .region(Region::new("region", &x, &y, &z).color(90, 180, 90))
        .series(Series::new(
            "linear",
            (0..=10).map(|i| (f64::from(i), 0.5 * f64::from(i))),
        ))
        .series(
            Series::new(
                "square root",
                (0..=10).map(|i| (f64::from(i), 1.5 * f64::from(i).sqrt())),
            )
            .dash(Dash::Dashed)
            .markers(MarkerShape::Square),
        )
        .marker(4.0, 3.0, "point")
        .legend(LegendPos::UpperLeft)
        .size(360, 270)
}

/// A pixel differs from the golden image when one of its channels differs by more than this: a
/// tenth of full coverage. Anti-aliased edges (of our strokes and of ab_glyph's glyph rasteriser)
/// change by a few per cent of coverage when the rasteriser's curve flattening or accumulation
/// changes between ab_glyph versions, or when a last-ulp difference in the maths library moves an
/// edge; a moved or missing element changes its pixels by far more.
const GOLDEN_CHANNEL_TOL: u8 = 26;

/// At most this fraction of the pixels may differ: about 780 of the 97200 here, the edge pixels of a
/// dozen glyphs rasterised differently (a glyph at 16-26 px has 30-60 edge pixels), whereas moving
/// the whole figure by one pixel makes 5.6 % (horizontally) and 6.1 % (vertically) of the golden
/// image's pixels differ by more than [`GOLDEN_CHANNEL_TOL`], seven times this.
const GOLDEN_MAX_DIFF_FRACTION: f64 = 0.008;

#[test]
fn a_small_figure_matches_its_golden_image() {
    let golden_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/small_figure.png");
    let bytes = render_png(&golden_figure()).unwrap();
    if std::env::var_os("TETHER_UPDATE_GOLDEN").is_some() {
        std::fs::create_dir_all(golden_path.parent().unwrap()).unwrap();
        std::fs::write(&golden_path, &bytes).unwrap();
    }
    let golden = Image::decode(&std::fs::read(&golden_path).unwrap());
    let now = Image::decode(&bytes);
    assert_eq!((now.w, now.h), (golden.w, golden.h));
    let differing = now
        .rgb
        .chunks(3)
        .zip(golden.rgb.chunks(3))
        .filter(|(a, b)| {
            a.iter()
                .zip(b.iter())
                .any(|(x, y)| x.abs_diff(*y) > GOLDEN_CHANNEL_TOL)
        })
        .count();
    let fraction = differing as f64 / (now.w * now.h) as f64;
    assert!(
        fraction <= GOLDEN_MAX_DIFF_FRACTION,
        "{differing} pixels ({:.3} %) differ from {} by more than {GOLDEN_CHANNEL_TOL}",
        100.0 * fraction,
        golden_path.display()
    );
}
