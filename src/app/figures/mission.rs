//! The figures of a mission (issue 16): the deployment history through its phases, the swing of body 2
//! about body 1, the sensitivity of the capsule's perigee to the release angle, and the capsule's
//! descent to the interface.

use super::{save_grid, PALETTE};
use crate::app::mission::{ReleaseResult, SweepPoint, TetherCutResult};
use crate::app::plot::{Dash, Figure, LegendPos, MarkerShape, PlotError, Series};
use crate::chain::measures::to_orbital;
use crate::chain::mission::{sample_angle, MissionRun};
use crate::chain::release::TrackPoint;
use std::path::Path;

/// The deployment history (2 x 2 panels against time in hours): released length (km), release rate
/// (m/s), in-plane angle theta (deg; negative: body 2 ahead of the local vertical) and the centre of
/// mass's distance from the Earth's centre minus the equatorial radius `r_eq` (km); each phase in its own colour, named in the
/// legend; the release (if any) marked.
pub fn mission_history(
    title: &str,
    mr: &MissionRun,
    r_eq: f64,
    release: Option<&ReleaseResult>,
    path: &Path,
) -> Result<(), PlotError> {
    type Pick = fn(&crate::chain::simulate::Sample, f64) -> f64;
    let panels: [(&str, Pick); 4] = [
        ("released length l, km", |s, _| s.l * 1e-3),
        ("release rate V_l, m/s", |s, _| s.v_l),
        (
            "in-plane angle theta, deg (< 0: ahead of the vertical)",
            |s, _| sample_angle(s).to_degrees(),
        ),
        ("centre of mass |r| - R_eq (6378.137 km), km", |s, r| {
            ((s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt() - r) * 1e-3
        }),
    ];
    let figs: Vec<Figure> = panels
        .iter()
        .enumerate()
        .map(|(k, (label, pick))| {
            let mut f =
                Figure::new(format!("{title}: {label}"), "t, h", *label).legend(if k == 0 {
                    LegendPos::UpperLeft
                } else {
                    LegendPos::None
                });
            for (i, ph) in mr.phases.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                let pts = mr.run.samples[ph.samples.0..ph.samples.1]
                    .iter()
                    .map(|s| (s.t / 3600.0, pick(s, r_eq)));
                f = f.series(
                    Series::new(format!("{i}: {}", ph.name), pts)
                        .color(c.0, c.1, c.2)
                        .width(2),
                );
            }
            if let (true, Some(s)) = (release.is_some(), mr.run.samples.last()) {
                f = f.marker(s.t / 3600.0, pick(s, r_eq), "release");
            }
            f
        })
        .collect();
    save_grid(&figs, 2, path, (1600, 1100))
}

/// The swing: body 2 seen from body 1 in the centre of mass's orbital axes (along-track against
/// radial, km, equal scales) over the phases from `from_phase` on, with the release point marked.
pub fn mission_swing(
    title: &str,
    mr: &MissionRun,
    from_phase: usize,
    path: &Path,
) -> Result<(), PlotError> {
    let mut f = Figure::new(
        format!("{title}: body 2 seen from body 1"),
        "along-track y, km (> 0: ahead)",
        "radial x, km (< 0: below)",
    )
    .equal_aspect(true)
    .legend(LegendPos::OutsideRight);
    for (i, ph) in mr.phases.iter().enumerate().skip(from_phase) {
        let c = PALETTE[i % PALETTE.len()];
        let pts = mr.run.samples[ph.samples.0..ph.samples.1].iter().map(|s| {
            let d = to_orbital(s, std::array::from_fn(|j| s.body2[j] - s.body1[j]));
            (d[1] * 1e-3, d[0] * 1e-3)
        });
        f = f.series(
            Series::new(format!("{i}: {}", ph.name), pts)
                .color(c.0, c.1, c.2)
                .width(2),
        );
    }
    f = f.series(
        Series::new("body 1", [(0.0, 0.0)])
            .color(0, 0, 0)
            .markers(MarkerShape::Circle)
            .no_line(),
    );
    if let Some(s) = mr.run.samples.last() {
        let d = to_orbital(s, std::array::from_fn(|j| s.body2[j] - s.body1[j]));
        f = f.marker(d[1] * 1e-3, d[0] * 1e-3, "release");
    }
    save_grid(&[f], 1, path, (1300, 900))
}

/// The sensitivity of the release to its angle (two panels against the release angle theta, deg): the
/// capsule's osculating perigee altitude (km) with the interface altitude `interface` (m) as a dashed
/// line, and its velocity relative to the centre of mass (along-track and radial, m/s); the mission's
/// own release marked.
pub fn release_sweep(
    title: &str,
    points: &[SweepPoint],
    own: &ReleaseResult,
    interface: f64,
    path: &Path,
) -> Result<(), PlotError> {
    let x: Vec<f64> = points.iter().map(|p| p.theta.to_degrees()).collect();
    let lowest = points
        .iter()
        .map(|p| p.release.flight.release.perigee_altitude() * 1e-3)
        .fold(interface * 1e-3, f64::min);
    let top = interface * 1e-3 + 0.5 * (interface * 1e-3 - lowest).max(50.0);
    let (x0, x1) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
        (a.0.min(*v), a.1.max(*v))
    });
    let perigee = Figure::new(
        format!("{title}: capsule perigee against the release angle"),
        "release angle theta, deg (< 0: before the vertical)",
        "osculating perigee altitude, km",
    )
    .y_range(lowest - 0.05 * (top - lowest), top)
    .legend(LegendPos::UpperRight)
    .series(
        Series::new(
            "perigee after release",
            points.iter().map(|p| {
                (
                    p.theta.to_degrees(),
                    p.release.flight.release.perigee_altitude() * 1e-3,
                )
            }),
        )
        .color(0, 90, 200)
        .width(2)
        .markers(MarkerShape::Circle),
    )
    .series(
        Series::new(
            format!("interface {} km", interface * 1e-3),
            [(x0, interface * 1e-3), (x1, interface * 1e-3)],
        )
        .color(0, 0, 0)
        .dash(Dash::Dashed)
        .width(1),
    )
    .marker(
        own.theta.to_degrees(),
        own.flight.release.perigee_altitude() * 1e-3,
        "the mission's release",
    );
    let dv = Figure::new(
        format!("{title}: capsule velocity relative to the centre of mass"),
        "release angle theta, deg (< 0: before the vertical)",
        "velocity relative to the centre of mass, m/s",
    )
    .legend(LegendPos::UpperLeft)
    .series(
        Series::new(
            "along-track",
            points
                .iter()
                .map(|p| (p.theta.to_degrees(), p.release.dv_cm[1])),
        )
        .color(200, 0, 0)
        .width(2)
        .markers(MarkerShape::Circle),
    )
    .series(
        Series::new(
            "radial (> 0: up)",
            points
                .iter()
                .map(|p| (p.theta.to_degrees(), p.release.dv_cm[0])),
        )
        .color(0, 150, 60)
        .width(2)
        .markers(MarkerShape::Square),
    );
    save_grid(&[perigee, dv], 2, path, (1600, 650))
}

/// The capsule's free flight: geodetic altitude (km) against the time after release (min), and its
/// ground track (geodetic latitude against the longitude east, continued past 180 deg so the track is
/// one line) to the interface; with `cut`, beside it the end body's flight with the tether after the
/// alternative tether cut.
pub fn capsule_flight(
    title: &str,
    r: &ReleaseResult,
    cut: Option<&TetherCutResult>,
    path: &Path,
) -> Result<(), PlotError> {
    let tracks: Vec<Track<'_>> =
        std::iter::once(("capsule", r.flight.track.as_slice(), r.t, (0, 90, 200)))
            .chain(cut.map(|c| {
                (
                    "or: carrier with the tether",
                    c.flight.track.as_slice(),
                    c.t,
                    (200, 80, 0),
                )
            }))
            .collect();
    let legend = if cut.is_some() {
        LegendPos::UpperRight
    } else {
        LegendPos::None
    };
    let mut alt = Figure::new(
        format!("{title}: altitude after release"),
        "time after release, min",
        "geodetic altitude, km",
    )
    .legend(legend);
    // room above and below the tracks for the markers' labels
    let lats = tracks
        .iter()
        .flat_map(|(_, t, _, _)| t.iter().map(|p| p.latitude.to_degrees()));
    let (lo, hi) = lats.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let pad = 0.08 * (hi - lo).max(1.0);
    let mut ground = Figure::new(
        format!("{title}: ground track to the interface"),
        "longitude east, deg (continued past 180)",
        "geodetic latitude, deg",
    )
    .y_range(lo - pad, hi + pad)
    .legend(if cut.is_some() {
        LegendPos::UpperLeft
    } else {
        LegendPos::None
    });
    for (k, (name, track, t0, (cr, cg, cb))) in tracks.iter().enumerate() {
        alt = alt.series(
            Series::new(
                *name,
                track.iter().map(|p| ((p.t - t0) / 60.0, p.altitude * 1e-3)),
            )
            .color(*cr, *cg, *cb)
            .width(2),
        );
        let pts = unwrapped_ground_track(track);
        ground = ground.series(
            Series::new(*name, pts.clone())
                .color(*cr, *cg, *cb)
                .width(2),
        );
        if let (Some(first), Some(last)) = (pts.first(), pts.last()) {
            if k == 0 {
                ground = ground.marker(first.0, first.1, "release");
            }
            ground = ground.marker(last.0, last.1, "interface");
        }
    }
    save_grid(&[alt, ground], 2, path, (1600, 650))
}

/// A track to draw: its name, points, release time (s) and colour.
type Track<'a> = (&'a str, &'a [TrackPoint], f64, (u8, u8, u8));

/// (longitude, latitude) in degrees of a track, the longitude unwrapped (continued past +-180 deg) so
/// that the track is one line.
fn unwrapped_ground_track(track: &[TrackPoint]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(track.len());
    for p in track {
        let mut v = p.longitude.to_degrees();
        if let Some(&(q, _)) = out.last() {
            while v - q > 180.0 {
                v -= 360.0;
            }
            while v - q < -180.0 {
                v += 360.0;
            }
        }
        out.push((v, p.latitude.to_degrees()));
    }
    out
}
