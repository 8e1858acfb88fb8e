//! Iso-lines and filled regions of a field sampled on a rectilinear grid (marching squares), and
//! the polyline helpers that go with them.
//!
//! Both use the same reading of the grid: along a cell edge the field is linear between the edge's
//! two nodes, a node counts as inside (above the level) when `z >= level`, a saddle cell is resolved
//! by the mean of its four corners, and a cell with a non-finite corner is skipped. So the boundary
//! of a [`region_polygons`] fill is exactly the [`contour_lines`] iso-line of the same level.

use std::collections::HashMap;

/// Joins polylines into one point list for a single [`Series`](super::Series), separated by `(NaN, NaN)` points.
///
/// [`Series`](super::Series) already breaks its line at any point with a non-finite coordinate (nothing is drawn to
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
    let val = node_value(z);
    let (nx, ny) = (x.len(), y.len());
    levels
        .iter()
        .map(|&level| {
            if !level.is_finite() || nx < 2 || ny < 2 {
                return (level, Vec::new());
            }
            let point = |e: GridEdge| crossing(x, y, &val, level, e);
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

/// The value of node `(i, j)` of `z` (NaN where a row is short or missing).
fn node_value(z: &[Vec<f64>]) -> impl Fn(usize, usize) -> f64 + '_ {
    move |i, j| {
        z.get(j)
            .and_then(|row| row.get(i))
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// The point where `level` crosses grid edge `e`, by linear interpolation between its two nodes (the
/// same from both cells that share the edge).
fn crossing(
    x: &[f64],
    y: &[f64],
    val: &impl Fn(usize, usize) -> f64,
    level: f64,
    e: GridEdge,
) -> (f64, f64) {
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
}

/// The part of the plane where a field sampled on a rectilinear grid is at or above `level`, as
/// convex polygons (one or two per grid cell), in data units: [`GridRegion::new`]'s polygons.
pub fn region_polygons(x: &[f64], y: &[f64], z: &[Vec<f64>], level: f64) -> Vec<Polyline> {
    GridRegion::new(x, y, z, level).polygons()
}

/// A region of the plane on a rectilinear grid, cell by cell: in each cell, convex polygons
/// (counter-clockwise in data units, x to the right and y up).
///
/// [`GridRegion::new`] makes the region where a sampled field is at or above a level, read as by
/// [`contour_lines`] (module documentation): in a cell the region is bounded by the straight
/// segment(s) between the crossings on its edges, so its boundary is exactly the iso-line of that
/// level. Every piece is convex (a corner, a trapezoid, the cell less a corner, the whole cell, or
/// for a connected saddle the cell less two opposite corners; a separated saddle gives two
/// corners), which is what the anti-aliased polygon fill draws. Cells with a non-finite corner are
/// empty. Regions of several fields on the same grid combine with [`GridRegion::intersect`], whose
/// boundary then runs along the iso-lines of the fields that bound it.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRegion {
    x: Vec<f64>,
    y: Vec<f64>,
    /// The pieces of cell `(i, j)` at index `j * (nx - 1) + i`.
    cells: Vec<Vec<Polyline>>,
}

/// Relative tolerance of [`GridRegion::contains`]: a point within this fraction of the cell size
/// outside a piece's edge counts as inside (points on an iso-line are inside).
const CONTAINS_TOL: f64 = 1e-9;

impl GridRegion {
    /// The region where `z >= level` (`z[j][i]` at `(x[i], y[j])`, both axes increasing). A
    /// non-finite level or a grid of fewer than two nodes per axis gives an empty region.
    pub fn new(x: &[f64], y: &[f64], z: &[Vec<f64>], level: f64) -> GridRegion {
        let val = node_value(z);
        let (nx, ny) = (x.len(), y.len());
        let n_cells = nx.saturating_sub(1) * ny.saturating_sub(1);
        let mut cells = vec![Vec::new(); n_cells];
        if !level.is_finite() || nx < 2 || ny < 2 {
            return GridRegion {
                x: x.to_vec(),
                y: y.to_vec(),
                cells,
            };
        }
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let pieces = &mut cells[j * (nx - 1) + i];
                // Corners counter-clockwise from (i, j), each followed by the edge to the next one.
                let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                let edges = [
                    GridEdge::H(i, j),
                    GridEdge::V(i + 1, j),
                    GridEdge::H(i, j + 1),
                    GridEdge::V(i, j),
                ];
                let c = corners.map(|(a, b)| val(a, b));
                if c.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                let above = c.map(|v| v >= level);
                let node = |k: usize| (x[corners[k].0], y[corners[k].1]);
                let cut = |k: usize| crossing(x, y, &val, level, edges[k]);
                let saddle = above[0] == above[2] && above[1] == above[3] && above[0] != above[1];
                let centre_above = 0.25 * (c[0] + c[1] + c[2] + c[3]) >= level;
                if saddle && !centre_above {
                    // Two separate corners: a triangle at each inside corner.
                    for k in (0..4).filter(|&k| above[k]) {
                        let prev = (k + 3) % 4;
                        pieces.push(vec![cut(prev), node(k), cut(k)]);
                    }
                    continue;
                }
                // Walk round the cell: the inside corners and the crossings between them.
                let mut poly = Vec::with_capacity(6);
                for k in 0..4 {
                    if above[k] {
                        poly.push(node(k));
                    }
                    if above[k] != above[(k + 1) % 4] {
                        poly.push(cut(k));
                    }
                }
                if poly.len() >= 3 {
                    pieces.push(poly);
                }
            }
        }
        GridRegion {
            x: x.to_vec(),
            y: y.to_vec(),
            cells,
        }
    }

    /// All pieces, cell by cell (row by row in y), in data units.
    pub fn polygons(&self) -> Vec<Polyline> {
        self.cells.iter().flatten().cloned().collect()
    }

    /// The region inside both `self` and `other`, cell by cell (each piece of one clipped by each
    /// piece of the other). The grids must be the same (else the result is empty).
    pub fn intersect(&self, other: &GridRegion) -> GridRegion {
        let same = self.x == other.x && self.y == other.y;
        let cells = self
            .cells
            .iter()
            .zip(&other.cells)
            .map(|(a, b)| {
                if !same {
                    return Vec::new();
                }
                a.iter()
                    .flat_map(|p| b.iter().map(move |q| clip_convex(p, q)))
                    .filter(|r| r.len() >= 3 && polygon_area(r) > 0.0)
                    .collect()
            })
            .collect();
        GridRegion {
            x: self.x.clone(),
            y: self.y.clone(),
            cells: if same {
                cells
            } else {
                vec![Vec::new(); self.cells.len()]
            },
        }
    }

    /// Whether `p` lies in the region (on its boundary counts as in, within a relative 1e-9 of the grid's size).
    pub fn contains(&self, p: (f64, f64)) -> bool {
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx < 2 || ny < 2 {
            return false;
        }
        let (x, y) = (&self.x, &self.y);
        let (dx, dy) = (x[nx - 1] - x[0], y[ny - 1] - y[0]);
        let tol = CONTAINS_TOL * dx.abs().max(dy.abs());
        if !(p.0 >= x[0] - tol
            && p.0 <= x[nx - 1] + tol
            && p.1 >= y[0] - tol
            && p.1 <= y[ny - 1] + tol)
        {
            return false;
        }
        // The cells the point can be in (two or four on a cell edge or node).
        let cells = |v: &[f64], q: f64| -> Vec<usize> {
            let k = v.partition_point(|&a| a <= q).clamp(1, v.len() - 1) - 1;
            let mut out = vec![k];
            if k > 0 && (q - v[k]).abs() <= tol {
                out.push(k - 1);
            }
            if k + 2 < v.len() && (v[k + 1] - q).abs() <= tol {
                out.push(k + 1);
            }
            out
        };
        cells(x, p.0).iter().any(|&i| {
            cells(y, p.1).iter().any(|&j| {
                self.cells[j * (nx - 1) + i]
                    .iter()
                    .any(|poly| inside_convex(poly, p, tol))
            })
        })
    }
}

/// Twice the signed area of the triangle `a`, `b`, `p` (positive when `p` is left of `a`-`b`).
fn cross(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
}

/// Whether `p` is inside the counter-clockwise convex polygon `poly`, or within `tol` of it.
fn inside_convex(poly: &[(f64, f64)], p: (f64, f64), tol: f64) -> bool {
    let n = poly.len();
    (0..n).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        len == 0.0 || cross(a, b, p) >= -tol * len
    })
}

/// Area of a polygon (shoelace).
fn polygon_area(p: &[(f64, f64)]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|k| p[k].0 * p[(k + 1) % n].1 - p[(k + 1) % n].0 * p[k].1)
        .sum::<f64>()
        .abs()
}

/// The intersection of two counter-clockwise convex polygons (Sutherland-Hodgman: `subject` clipped
/// by each edge of `clip`).
fn clip_convex(subject: &[(f64, f64)], clip: &[(f64, f64)]) -> Polyline {
    let mut out: Polyline = subject.to_vec();
    let m = clip.len();
    for k in 0..m {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[k], clip[(k + 1) % m]);
        let input = std::mem::take(&mut out);
        let n = input.len();
        for q in 0..n {
            let (p0, p1) = (input[(q + n - 1) % n], input[q]);
            let (d0, d1) = (cross(a, b, p0), cross(a, b, p1));
            if d1 >= 0.0 {
                if d0 < 0.0 {
                    out.push(intersection(p0, p1, d0, d1));
                }
                out.push(p1);
            } else if d0 >= 0.0 {
                out.push(intersection(p0, p1, d0, d1));
            }
        }
    }
    out
}

/// The point of segment `p0`-`p1` where the signed distances `d0`, `d1` (of opposite signs)
/// interpolate to zero.
fn intersection(p0: (f64, f64), p1: (f64, f64), d0: f64, d1: f64) -> (f64, f64) {
    let s = d0 / (d0 - d1);
    (p0.0 + s * (p1.0 - p0.0), p0.1 + s * (p1.1 - p0.1))
}

/// The parts of `lines` where `keep(point) >= 0`, as polylines.
///
/// Each segment is sampled at `samples` points (at least 1: only its end points), and a piece is cut
/// where `keep` changes sign between samples, at the linearly interpolated zero; points where `keep`
/// is NaN count as outside. For example, iso-lines of one field kept inside the region where
/// region (with [`GridRegion::contains`], as `1` inside and `-1` outside).
pub fn keep_where(
    lines: &[Polyline],
    samples: usize,
    keep: impl Fn((f64, f64)) -> f64,
) -> Vec<Polyline> {
    let n = samples.max(1);
    let mut out = Vec::new();
    for line in lines {
        let mut cur: Polyline = Vec::new();
        let mut prev: Option<((f64, f64), f64)> = None;
        let mut visit = |p: (f64, f64), cur: &mut Polyline, out: &mut Vec<Polyline>| {
            let v = keep(p);
            let inside = v >= 0.0;
            if let Some((q, w)) = prev {
                let was = w >= 0.0;
                if was != inside && v.is_finite() && w.is_finite() && w != v {
                    let s = w / (w - v);
                    let at = (q.0 + s * (p.0 - q.0), q.1 + s * (p.1 - q.1));
                    cur.push(at);
                    if was {
                        if cur.len() >= 2 {
                            out.push(std::mem::take(cur));
                        }
                        cur.clear();
                    }
                } else if was && !inside {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(cur));
                    }
                    cur.clear();
                }
            }
            if inside {
                cur.push(p);
            }
            prev = Some((p, v));
        };
        for (k, &p) in line.iter().enumerate() {
            if k > 0 {
                let q = line[k - 1];
                for m in 1..n {
                    let f = m as f64 / n as f64;
                    visit(
                        (q.0 + f * (p.0 - q.0), q.1 + f * (p.1 - q.1)),
                        &mut cur,
                        &mut out,
                    );
                }
            }
            visit(p, &mut cur, &mut out);
        }
        if cur.len() >= 2 {
            out.push(cur);
        }
    }
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Shoelace area of a polygon.
    fn area(p: &[(f64, f64)]) -> f64 {
        let n = p.len();
        0.5 * (0..n)
            .map(|k| p[k].0 * p[(k + 1) % n].1 - p[(k + 1) % n].0 * p[k].1)
            .sum::<f64>()
            .abs()
    }

    fn grid(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
    }

    /// Area tolerance for a field that is linear along every cell edge and in x only: the region is
    /// exact up to rounding.
    const LINEAR_AREA_TOL: f64 = 1e-12;

    #[test]
    fn region_of_a_linear_field_is_a_half_plane() {
        let (x, y) = (grid(7), grid(5));
        let z: Vec<Vec<f64>> = y
            .iter()
            .map(|_| x.iter().map(|&a| a - 0.3).collect())
            .collect();
        let total: f64 = region_polygons(&x, &y, &z, 0.0)
            .iter()
            .map(|p| area(p))
            .sum();
        assert!((total - 0.7).abs() < LINEAR_AREA_TOL, "{total}");
        let r = GridRegion::new(&x, &y, &z, 0.0);
        assert!(r.contains((0.3, 0.5)) && r.contains((0.9, 1.0)));
        assert!(!r.contains((0.29, 0.5)) && !r.contains((1.5, 0.5)));
        // Intersected with y <= 0.6: the area is 0.7 * 0.6.
        let zy: Vec<Vec<f64>> = y
            .iter()
            .map(|&b| x.iter().map(|_| 0.6 - b).collect())
            .collect();
        let both = r.intersect(&GridRegion::new(&x, &y, &zy, 0.0));
        let total: f64 = both.polygons().iter().map(|p| area(p)).sum();
        assert!((total - 0.42).abs() < LINEAR_AREA_TOL, "{total}");
        assert!(both.contains((0.5, 0.6)) && !both.contains((0.5, 0.61)));
    }

    #[test]
    fn region_of_a_disc_approaches_its_area_and_matches_the_iso_line() {
        // z = r0^2 - r^2: inside a disc of radius r0; the polygons' area converges to pi r0^2 at
        // second order in the cell size (0.6 % at 41 nodes per side here).
        let (x, y) = (grid(41), grid(41));
        let r0 = 0.3;
        let z: Vec<Vec<f64>> = y
            .iter()
            .map(|&b| {
                x.iter()
                    .map(|&a| r0 * r0 - (a - 0.5).powi(2) - (b - 0.5).powi(2))
                    .collect()
            })
            .collect();
        let total: f64 = region_polygons(&x, &y, &z, 0.0)
            .iter()
            .map(|p| area(p))
            .sum();
        let exact = std::f64::consts::PI * r0 * r0;
        assert!((total / exact - 1.0).abs() < 0.01, "{total} vs {exact}");
        // The polygons' vertices that are not nodes lie on the iso-line (as a set, the same points).
        let lines = contour_lines(&x, &y, &z, &[0.0]);
        let on_line: Vec<(f64, f64)> = lines[0].1.iter().flatten().copied().collect();
        for p in region_polygons(&x, &y, &z, 0.0).iter().flatten() {
            let is_node = x.contains(&p.0) && y.contains(&p.1);
            if !is_node {
                assert!(on_line
                    .iter()
                    .any(|q| (q.0 - p.0).abs() < 1e-12 && (q.1 - p.1).abs() < 1e-12));
            }
        }
    }

    #[test]
    fn keep_where_cuts_at_the_zero() {
        let lines = vec![vec![(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]];
        let kept = keep_where(&lines, 4, |p| 1.5 - p.0);
        assert_eq!(kept.len(), 1);
        let last = *kept[0].last().unwrap();
        assert!((last.0 - 1.5).abs() < 1e-12, "{last:?}");
        let kept = keep_where(&lines, 8, |p| (p.0 - 0.5).abs() - 0.25);
        assert_eq!(kept.len(), 2);
    }
}
