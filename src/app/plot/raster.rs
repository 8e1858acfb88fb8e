//! Rasterisation in pixel coordinates: clipping, dashing, anti-aliased strokes, filled convex
//! polygons, markers, and the coverage layer they all draw into.
//!
//! plotters' own wide lines are aliased, so series, markers, filled regions, legend samples and text
//! are drawn here: each shape adds its anti-aliased coverage (0 to 1 per pixel) to a [`Coverage`]
//! layer, which is then blended onto the image once in one colour. Pixel `(i, j)` has its centre at
//! `(i, j)`.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Dash, MarkerShape};

/// A point `(x, y)`.
pub(super) type Pt = (f64, f64);

/// A drawing area of the bitmap backend in pixel coordinates.
pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

impl Dash {
    /// On/off lengths in pixels (on, off, on, off, ...) of the centre line for a line of width
    /// `width` px; empty for [`Dash::Solid`]. Dashes get round caps, which add `width / 2` at each
    /// end, so a dot is an "on" length of half the width (drawn as a round dot of 1.5 widths).
    pub(super) fn pattern(self, width: u32) -> Vec<f64> {
        let w = f64::from(width.max(1));
        match self {
            Dash::Solid => Vec::new(),
            Dash::Dashed => vec![4.0 * w + 6.0, 3.0 * w + 6.0],
            Dash::DashDot => vec![4.0 * w + 6.0, 3.0 * w + 4.0, 0.5 * w, 3.0 * w + 4.0],
            Dash::Dotted => vec![0.5 * w, 2.0 * w + 3.0],
        }
    }
}

impl MarkerShape {
    /// Adds one marker of this shape centred on `p` (pixels) to `layer`, sized for a series of line
    /// width `width` px.
    pub(super) fn add(self, layer: &mut Coverage, p: Pt, width: u32) {
        let w = f64::from(width.max(1));
        // Radius of the disc; the other shapes have about the same visual weight.
        let r = 2.0 + 1.5 * w;
        // Half the stroke width of the cross and the plus.
        let half_w = 0.5 * (0.6 * w + 1.2);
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
                layer.segment((p.0 - h, p.1 - h), (p.0 + h, p.1 + h), half_w);
                layer.segment((p.0 - h, p.1 + h), (p.0 + h, p.1 - h), half_w);
            }
            MarkerShape::Plus => {
                let h = r;
                layer.segment((p.0 - h, p.1), (p.0 + h, p.1), half_w);
                layer.segment((p.0, p.1 - h), (p.0, p.1 + h), half_w);
            }
        }
    }
}

/// Clips segment `a`-`b` to the rectangle `[0, w] x [0, h]` (Liang-Barsky); returns the clipped
/// end points and their parameters along the segment.
fn clip_segment(a: Pt, b: Pt, w: f64, h: f64) -> Option<(Pt, Pt, f64, f64)> {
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
pub(super) fn visible_pieces(pts: &[Pt], w: f64, h: f64) -> Vec<Vec<Pt>> {
    fn flush(cur: &mut Vec<Pt>, out: &mut Vec<Vec<Pt>>) {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    }
    fn push_point(cur: &mut Vec<Pt>, p: Pt, last: bool) {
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
    let mut cur: Vec<Pt> = Vec::new();
    let finite = |p: &Pt| p.0.is_finite() && p.1.is_finite();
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
fn dash_polyline(pts: &[Pt], pattern: &[f64]) -> Vec<Vec<Pt>> {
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
/// Strokes, markers and text are accumulated with `max` (so overlapping dashes, joins and
/// self-crossings of one series do not darken); the cells of a filled region with a sum (see
/// [`Coverage::convex_add`]), so that two polygons sharing an edge cover it fully. The layer is then
/// blended onto the image once.
pub(super) struct Coverage {
    w: usize,
    h: usize,
    cov: Vec<f32>,
    /// Touched region `(x0, y0, x1, y1)`, inclusive.
    bbox: Option<(usize, usize, usize, usize)>,
}

impl Coverage {
    /// An empty layer of `w` x `h` pixels.
    pub fn new(w: u32, h: u32) -> Self {
        let (w, h) = (w as usize, h as usize);
        Coverage {
            w,
            h,
            cov: vec![0.0; w * h],
            bbox: None,
        }
    }

    fn touch(&mut self, x0: usize, y0: usize, x1: usize, y1: usize) {
        self.bbox = Some(match self.bbox {
            None => (x0, y0, x1, y1),
            Some((a0, b0, a1, b1)) => (a0.min(x0), b0.min(y0), a1.max(x1), b1.max(y1)),
        });
    }

    /// Raises the coverage of pixel `(i, j)` to `c` (ignored outside the layer).
    pub fn put(&mut self, i: i64, j: i64, c: f32) {
        if i < 0 || j < 0 || i as usize >= self.w || j as usize >= self.h || c <= 0.0 {
            return;
        }
        let (i, j) = (i as usize, j as usize);
        let cell = &mut self.cov[j * self.w + i];
        if c > *cell {
            *cell = c;
        }
        self.touch(i, j, i, j);
    }

    /// Raises every pixel to the coverage `other` has there (layers of the same size).
    pub fn max_with(&mut self, other: &Coverage) {
        let Some((x0, y0, x1, y1)) = other.bbox else {
            return;
        };
        if other.w != self.w || other.h != self.h {
            return;
        }
        for j in y0..=y1 {
            for i in x0..=x1 {
                let c = other.cov[j * self.w + i];
                let cell = &mut self.cov[j * self.w + i];
                if c > *cell {
                    *cell = c;
                }
            }
        }
        self.touch(x0, y0, x1, y1);
    }

    /// Sum of the coverage over the pixels whose centres lie in `[x0, x1] x [y0, y1]`.
    pub fn sum_in(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        let (wmax, hmax) = (self.w as f64 - 1.0, self.h as f64 - 1.0);
        let (i0, i1) = (x0.ceil().max(0.0), x1.floor().min(wmax));
        let (j0, j1) = (y0.ceil().max(0.0), y1.floor().min(hmax));
        if i0 > i1 || j0 > j1 {
            return 0.0;
        }
        let mut s = 0.0;
        for j in j0 as usize..=j1 as usize {
            for i in i0 as usize..=i1 as usize {
                s += f64::from(self.cov[j * self.w + i]);
            }
        }
        s
    }

    /// Fills the pixels whose centres lie in `[x0, x1] x [y0, y1]` fully.
    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        for j in y0.ceil() as i64..=y1.floor() as i64 {
            for i in x0.ceil() as i64..=x1.floor() as i64 {
                self.put(i, j, 1.0);
            }
        }
    }

    /// Adds a capsule of radius `r` px around segment `a`-`b` (a disc when `a == b`).
    pub fn segment(&mut self, a: Pt, b: Pt, r: f64) {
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

    fn piece(&mut self, a: Pt, b: Pt, r: f64) {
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
        self.touch(x0, y0, x1, y1);
    }

    /// Adds a filled convex polygon (vertices in either order), anti-aliased by the distance to
    /// the nearest edge line, with `max`.
    pub fn convex(&mut self, pts: &[Pt]) {
        self.polygon(pts, false);
    }

    /// As [`Coverage::convex`], but adding the polygon's coverage to what is there (capped at 1):
    /// for the cells of a filled region, whose shared edges get half from either side.
    pub fn convex_add(&mut self, pts: &[Pt]) {
        self.polygon(pts, true);
    }

    fn polygon(&mut self, pts: &[Pt], add: bool) {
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
                if len <= 1e-12 {
                    return None;
                }
                let (mut nx, mut ny) = ((b.1 - a.1) / len, -(b.0 - a.0) / len);
                if nx * (cx - a.0) + ny * (cy - a.1) > 0.0 {
                    (nx, ny) = (-nx, -ny);
                }
                Some((nx, ny, nx * a.0 + ny * a.1))
            })
            .collect();
        if edges.len() < 3 {
            return;
        }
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
                if add {
                    *cell = (*cell + c).min(1.0);
                } else if c > *cell {
                    *cell = c;
                }
            }
        }
        self.touch(x0, y0, x1, y1);
    }

    /// Adds a polyline of width `width` px.
    pub fn polyline(&mut self, pts: &[Pt], width: f64) {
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

    /// Blends the layer onto `area` (whose pixel `(0, 0)` is this layer's `(0, 0)`) in `color`,
    /// each pixel at `opacity` times its coverage.
    pub fn blit(&self, area: &Area<'_>, color: RGBColor, opacity: f64) -> Result<(), String> {
        let Some((x0, y0, x1, y1)) = self.bbox else {
            return Ok(());
        };
        for j in y0..=y1 {
            for i in x0..=x1 {
                let c = f64::from(self.cov[j * self.w + i]) * opacity;
                if c > 0.004 {
                    area.draw_pixel((i as i32, j as i32), &color.mix(c))
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        Ok(())
    }
}

/// Adds a (pixel-space) polyline with the given pattern to a coverage layer.
pub(super) fn stroke(layer: &mut Coverage, pts: &[Pt], dash: Dash, width: u32) {
    let width = width.max(1);
    for part in dash_polyline(pts, &dash.pattern(width)) {
        layer.polyline(&part, f64::from(width));
    }
}
