//! Tension laws of the nominal deployment: law (24) with the force limits (26), and the relay law (27).
//!
//! A law is piecewise smooth: it has *modes* (for law (24): following the formula, held at F_min, held at
//! F_max; for (27): before and after t_n), a smooth tension in each mode, and switching functions whose
//! sign changes end a mode. The nominal program integrates each mode with a smooth right-hand side and
//! locates every switch as an event ([`crate::control::program`]); no switch is stepped over.
//!
//! A user adds a law by implementing [`TensionLaw`].

use crate::nominal::coefficients::v_e;
use crate::nominal::NominalModel;
use crate::params::{ParamError, SystemParams};

/// A tension law F_n(t, state) with modes and switching functions.
///
/// The state has the layout of [`crate::nominal::STATE_LEN`]: `[L, L', theta, theta', beta, beta', W]`.
pub trait TensionLaw: Send + Sync {
    /// Short name for reports.
    fn name(&self) -> String;
    /// Name of mode `mode`.
    fn mode_name(&self, mode: usize) -> &'static str;
    /// The mode in force at (t, y), judged from the switching functions' signs.
    fn initial_mode(&self, t: f64, y: &[f64]) -> usize;
    /// Tension in `mode` (N); smooth in (t, y) within a mode.
    fn tension(&self, mode: usize, t: f64, y: &[f64]) -> f64;
    /// Number of switching functions (the same in every mode).
    fn switch_count(&self) -> usize;
    /// Switching functions at (t, y) in `mode`; a sign change of `g[k]` ends the mode.
    fn switches(&self, mode: usize, t: f64, y: &[f64], g: &mut [f64]);
    /// The mode entered when switching function `k` changes sign in `mode` at (t, y).
    fn next_mode(&self, mode: usize, k: usize, t: f64, y: &[f64]) -> usize;
    /// The law's parameters as (name with unit, value in SI), for reports; none by default.
    fn parameters(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}

/// Law (24): F_n = v_e Omega^2 [a (L - L_end) + b V / Omega + 3 L_end], with the limits (26):
/// F_n = F_min while (24) gives less, and (optionally) F_n = F_max while it gives more.
///
/// With F_n from (24), the vertical positions theta = 0, pi with L = L_end, L' = 0 are equilibria of
/// (20)-(22) (the tidal force L v_e 3 Omega^2 balances 3 v_e Omega^2 L_end).
#[derive(Debug, Clone, PartialEq)]
pub struct Law24 {
    /// Gain a (dimensionless).
    pub a: f64,
    /// Gain b (dimensionless).
    pub b: f64,
    /// End length L_end, m.
    pub l_end: f64,
    /// Orbital rate Omega used by the law, rad/s.
    pub omega: f64,
    /// The system whose v_e(L) the law uses (eq. 19). For the paper's model this is the deployed system;
    /// a weightless comparison may use its own (rho = 0) or the weighted one.
    pub ve_system: SystemParams,
    /// Lower limit F_min of (26), N (None: no limit).
    pub f_min: Option<f64>,
    /// Upper limit F_max of (26), N (None: no limit).
    pub f_max: Option<f64>,
}

/// Modes of [`Law24`].
pub mod law24_mode {
    /// F_n from formula (24).
    pub const FORMULA: usize = 0;
    /// F_n = F_min (formula gives less).
    pub const AT_MIN: usize = 1;
    /// F_n = F_max (formula gives more).
    pub const AT_MAX: usize = 2;
}

impl Law24 {
    /// Validate and build: `a` and `b` finite, `l_end > 0` (and within the tether on board of
    /// `ve_system`), `omega > 0`, `0 < f_min < f_max` where given.
    pub fn new(
        a: f64,
        b: f64,
        l_end: f64,
        omega: f64,
        ve_system: SystemParams,
        f_min: Option<f64>,
        f_max: Option<f64>,
    ) -> Result<Self, ParamError> {
        crate::params::finite("law.a", a)?;
        crate::params::finite("law.b", b)?;
        crate::params::positive("law.L_end", l_end)?;
        ve_system.check_length("law.L_end", l_end)?;
        crate::params::positive("omega", omega)?;
        if let Some(f) = f_min {
            crate::params::positive("law.F_min", f)?;
        }
        if let Some(f) = f_max {
            crate::params::positive("law.F_max", f)?;
            if let Some(lo) = f_min {
                if f <= lo {
                    return Err(ParamError::new(
                        "law.F_max",
                        f,
                        format!("must be > F_min = {lo} N"),
                    ));
                }
            }
        }
        Ok(Self {
            a,
            b,
            l_end,
            omega,
            ve_system,
            f_min,
            f_max,
        })
    }

    /// Formula (24) without limits, N.
    pub fn formula(&self, y: &[f64]) -> f64 {
        let om = self.omega;
        v_e(&self.ve_system, y[0])
            * om
            * om
            * (self.a * (y[0] - self.l_end) + self.b * y[1] / om + 3.0 * self.l_end)
    }
}

impl TensionLaw for Law24 {
    fn parameters(&self) -> Vec<(&'static str, f64)> {
        vec![("a", self.a), ("b", self.b), ("L_end_m", self.l_end)]
    }
    fn name(&self) -> String {
        format!("law (24), a = {}, b = {}", self.a, self.b)
    }
    fn mode_name(&self, mode: usize) -> &'static str {
        match mode {
            law24_mode::AT_MIN => "F_min",
            law24_mode::AT_MAX => "F_max",
            _ => "law24",
        }
    }
    fn initial_mode(&self, _t: f64, y: &[f64]) -> usize {
        let f = self.formula(y);
        match (self.f_min, self.f_max) {
            (Some(lo), _) if f < lo => law24_mode::AT_MIN,
            (_, Some(hi)) if f > hi => law24_mode::AT_MAX,
            _ => law24_mode::FORMULA,
        }
    }
    fn tension(&self, mode: usize, _t: f64, y: &[f64]) -> f64 {
        match mode {
            law24_mode::AT_MIN => self.f_min.unwrap_or_else(|| self.formula(y)),
            law24_mode::AT_MAX => self.f_max.unwrap_or_else(|| self.formula(y)),
            _ => self.formula(y),
        }
    }
    fn switch_count(&self) -> usize {
        2
    }
    fn switches(&self, _mode: usize, _t: f64, y: &[f64], g: &mut [f64]) {
        let f = self.formula(y);
        // absent limits never switch: constant functions
        g[0] = self.f_min.map_or(1.0, |lo| f - lo);
        g[1] = self.f_max.map_or(1.0, |hi| hi - f);
    }
    fn next_mode(&self, mode: usize, k: usize, _t: f64, _y: &[f64]) -> usize {
        match (k, mode) {
            (0, law24_mode::AT_MIN) => law24_mode::FORMULA,
            (0, _) => law24_mode::AT_MIN,
            (1, law24_mode::AT_MAX) => law24_mode::FORMULA,
            (1, _) => law24_mode::AT_MAX,
            _ => mode,
        }
    }
}

/// Relay law (27): F_n = F_min for t < t_n, F_n = F_max for t >= t_n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relay27 {
    /// Tension before the switch, N.
    pub f_min: f64,
    /// Tension after the switch, N.
    pub f_max: f64,
    /// Switching time t_n, s (from the start of the deployment).
    pub t_n: f64,
}

impl Relay27 {
    /// Validate and build: `0 < f_min`, `f_max > 0`, `t_n >= 0`, all finite.
    pub fn new(f_min: f64, f_max: f64, t_n: f64) -> Result<Self, ParamError> {
        Ok(Self {
            f_min: crate::params::positive("law.F_min", f_min)?,
            f_max: crate::params::positive("law.F_max", f_max)?,
            t_n: crate::params::non_negative("law.t_n", t_n)?,
        })
    }
}

impl TensionLaw for Relay27 {
    fn parameters(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("F_min_N", self.f_min),
            ("F_max_N", self.f_max),
            ("t_n_s", self.t_n),
        ]
    }
    fn name(&self) -> String {
        format!(
            "relay law (27), F_min = {} N, F_max = {} N, t_n = {} s",
            self.f_min, self.f_max, self.t_n
        )
    }
    fn mode_name(&self, mode: usize) -> &'static str {
        if mode == 0 {
            "F_min"
        } else {
            "F_max"
        }
    }
    fn initial_mode(&self, t: f64, _y: &[f64]) -> usize {
        usize::from(t >= self.t_n)
    }
    fn tension(&self, mode: usize, _t: f64, _y: &[f64]) -> f64 {
        if mode == 0 {
            self.f_min
        } else {
            self.f_max
        }
    }
    fn switch_count(&self) -> usize {
        1
    }
    fn switches(&self, mode: usize, t: f64, _y: &[f64], g: &mut [f64]) {
        g[0] = if mode == 0 { t - self.t_n } else { 1.0 };
    }
    fn next_mode(&self, _mode: usize, _k: usize, _t: f64, _y: &[f64]) -> usize {
        1
    }
}

/// A prescribed nominal tension given as a table (issue 16, the `tension_table` phase of a mission):
/// F_n(t) piecewise linear in time through the rows (t_0 + t_k, F_k), k = 0..n-1, and held at the last
/// value F_{n-1} after the table's end. The table's times are counted from its start `t0` (s, absolute:
/// the start of the phase it drives, as the relay's t_n of (27) is absolute); before `t0` the first
/// interval is extended linearly (a program never asks for it).
///
/// Not a law of the paper: a user's program of the tension, integrated by the nominal model (20)-(22)
/// like any [`TensionLaw`]. Each interval between two rows is a mode (the tension is linear, so smooth,
/// inside it); a switching function `t - (t0 + t_{k+1})` ends interval k, so the nominal program
/// restarts its integration at every row and no kink of the table is stepped over. With n rows, mode
/// k < n-1 is the interval [t_k, t_{k+1}] and mode n-1 the hold at F_{n-1} after the table.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedTension {
    /// Start time of the table, s (absolute).
    t0: f64,
    /// The rows' times from `t0`, s: strictly increasing, the first 0.
    t: Vec<f64>,
    /// The rows' tensions, N (>= 0).
    f: Vec<f64>,
}

impl TabulatedTension {
    /// Validate and build from the start time `t0` (s), the rows' times `t` (s from `t0`) and tensions
    /// `f` (N): at least 2 rows, as many times as tensions, `t[0] = 0`, the times finite and strictly
    /// increasing, the tensions finite and >= 0. The errors name the key `t_s[k]` or `tension_N[k]`.
    pub fn new(t0: f64, t: Vec<f64>, f: Vec<f64>) -> Result<Self, ParamError> {
        crate::params::finite("t0", t0)?;
        if t.len() < 2 {
            return Err(ParamError::new(
                "t_s",
                t.len() as f64,
                "(rows) a table needs at least 2 rows",
            ));
        }
        if f.len() != t.len() {
            return Err(ParamError::new(
                "tension_N",
                f.len() as f64,
                format!("(rows) must have as many rows as t_s ({})", t.len()),
            ));
        }
        if t[0] != 0.0 {
            return Err(ParamError::new(
                "t_s[0]",
                t[0],
                "must be 0 s (the table starts at the phase's start)",
            ));
        }
        for k in 1..t.len() {
            if !(t[k].is_finite() && t[k] > t[k - 1]) {
                return Err(ParamError::new(
                    format!("t_s[{k}]"),
                    t[k],
                    format!(
                        "must be finite and > t_s[{}] = {} s (strictly increasing)",
                        k - 1,
                        t[k - 1]
                    ),
                ));
            }
        }
        for (k, v) in f.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(ParamError::new(
                    format!("tension_N[{k}]"),
                    *v,
                    "must be finite and >= 0 N (a tether only pulls)",
                ));
            }
        }
        Ok(Self { t0, t, f })
    }

    /// Start time of the table, s.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// The rows' times from the start, s.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The rows' tensions, N.
    pub fn tensions(&self) -> &[f64] {
        &self.f
    }

    /// The table's tension at time `t` (s, absolute), N: linear between rows, the last row's value
    /// after the table, the first interval extended before its start.
    pub fn value(&self, t: f64) -> f64 {
        self.tension(self.initial_mode(t, &[]), t, &[])
    }
}

impl TensionLaw for TabulatedTension {
    fn parameters(&self) -> Vec<(&'static str, f64)> {
        let n = self.t.len();
        let (lo, hi) = self
            .f
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        vec![
            ("rows", n as f64),
            ("table_end_s", self.t[n - 1]),
            ("F_first_N", self.f[0]),
            ("F_last_N", self.f[n - 1]),
            ("F_lowest_N", lo),
            ("F_highest_N", hi),
        ]
    }
    fn name(&self) -> String {
        format!(
            "tension table, {} rows over {} s, then {} N",
            self.t.len(),
            self.t[self.t.len() - 1],
            self.f[self.f.len() - 1]
        )
    }
    fn mode_name(&self, mode: usize) -> &'static str {
        if mode + 1 >= self.t.len() {
            "table's last value"
        } else {
            "table"
        }
    }
    fn initial_mode(&self, t: f64, _y: &[f64]) -> usize {
        table_row(&self.t, self.t0, t)
    }
    fn tension(&self, mode: usize, t: f64, _y: &[f64]) -> f64 {
        let n = self.t.len();
        if mode + 1 >= n {
            return self.f[n - 1];
        }
        let (ta, tb) = (self.t[mode], self.t[mode + 1]);
        let s = (t - self.t0 - ta) / (tb - ta);
        self.f[mode] + s * (self.f[mode + 1] - self.f[mode])
    }
    fn switch_count(&self) -> usize {
        1
    }
    fn switches(&self, mode: usize, t: f64, _y: &[f64], g: &mut [f64]) {
        g[0] = table_switch(&self.t, self.t0, mode, t);
    }
    fn next_mode(&self, mode: usize, _k: usize, t: f64, y: &[f64]) -> usize {
        // the next interval, or a later one when the located instant is already past it (rows closer
        // than the root's location)
        (mode + 1)
            .max(self.initial_mode(t, y))
            .min(self.t.len() - 1)
    }
}

/// A prescribed nominal length program (issue 16, the `length_table` phase of a mission): L(t) through
/// the rows (t0 + t_k, L_k) by the monotone cubic Hermite interpolant (Fritsch-Carlson slopes: the
/// weighted harmonic mean of the neighbouring secants, 0 at a local extremum of the rows, the
/// three-point end formula limited to keep the ends monotone), and the nominal tension by inverse
/// dynamics of the nominal model's length equation (20): F_n such that L''(state, F_n) is the
/// program's L''(t).
///
/// Why monotone Hermite and not a C2 spline: a braking mechanism cannot reel in, and a C2 spline
/// overshoots between rows (a table that stops at a length makes it swing back past it), asking the
/// program to retrieve where the table does not; the monotone interpolant never leaves the rows' range
/// on an interval and keeps L' >= 0 wherever the rows do not decrease. The price: it is C1, so L'' and
/// with it the tension jump at the rows; each interval is a mode (as in [`TabulatedTension`]), so the
/// nominal program restarts at each row. After the table's end L'' = 0 (mode n-1): the program's
/// rate holds its last value (0 when the last two rows are equal).
///
/// The inverse dynamics reuse the model's own equations ([`NominalModel::accelerations`]): (20) is
/// affine in F_n (L'' = A - (F_n + R_e)/M_e), so F_n = (L''_prog - L''(y, 0)) / (L''(y, 1) - L''(y, 0))
/// from two evaluations; (21)-(22) do not contain F_n, so integrating the whole model under this
/// tension integrates the in-plane and out-of-plane equations with L(t) prescribed.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedLength {
    model: NominalModel,
    t0: f64,
    t: Vec<f64>,
    l: Vec<f64>,
    d: Vec<f64>,
}

/// Fritsch-Carlson slopes of the monotone cubic Hermite interpolant through (t_k, y_k), in y per t.
fn monotone_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
    let del: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![del[0], del[0]];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        if del[k - 1] * del[k] > 0.0 {
            let (w1, w2) = (2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]);
            d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    d[0] = end(h[0], h[1], del[0], del[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
    d
}

impl PrescribedLength {
    /// Validate and build for `model` from the start time `t0` (s), the rows' times `t` (s from `t0`)
    /// and lengths `l` (m): at least 2 rows, as many lengths as times, `t[0] = 0`, the times finite and
    /// strictly increasing, the lengths finite, > 0 and within the tether on board. The errors name
    /// the keys `t_s[k]`, `length_m[k]`. With `v0` (m/s) the first row's slope is `v0` (the rate the
    /// phase starts with, so that the program starts on the chain's state) instead of the end formula
    /// (monotone on the first interval while 0 <= v0 <= 3 times its secant).
    pub fn new(
        model: NominalModel,
        t0: f64,
        t: Vec<f64>,
        l: Vec<f64>,
        v0: Option<f64>,
    ) -> Result<Self, ParamError> {
        // the times' checks are the tension table's
        TabulatedTension::new(t0, t.clone(), vec![0.0; t.len()])?;
        if l.len() != t.len() {
            return Err(ParamError::new(
                "length_m",
                l.len() as f64,
                format!("(rows) must have as many rows as t_s ({})", t.len()),
            ));
        }
        for (k, v) in l.iter().enumerate() {
            let key = format!("length_m[{k}]");
            crate::params::positive(&key, *v)?;
            model.sys.check_length(&key, *v)?;
        }
        let mut d = monotone_slopes(&t, &l);
        if let Some(v) = v0 {
            d[0] = crate::params::finite("V0", v)?;
        }
        Ok(Self { model, t0, t, l, d })
    }

    /// Start time, s (absolute).
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// End time of the table, s (absolute).
    pub fn t_end(&self) -> f64 {
        self.t0 + self.t[self.t.len() - 1]
    }

    /// The program's (L, L', L'') at time `t` (s, absolute) in interval `mode` (m, m/s, m/s^2); after
    /// the table (mode n-1) the last row's length moved at its last rate, L'' = 0.
    pub fn length_in(&self, mode: usize, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        if mode + 1 >= n {
            let dt = t - self.t_end();
            return (self.l[n - 1] + self.d[n - 1] * dt, self.d[n - 1], 0.0);
        }
        let k = mode;
        let h = self.t[k + 1] - self.t[k];
        let s = (t - self.t0 - self.t[k]) / h;
        let (y0, y1, m0, m1) = (self.l[k], self.l[k + 1], h * self.d[k], h * self.d[k + 1]);
        let (s2, s3) = (s * s, s * s * s);
        let l = (2.0 * s3 - 3.0 * s2 + 1.0) * y0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * y1
            + (s3 - s2) * m1;
        let dl = ((6.0 * s2 - 6.0 * s) * y0
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (-6.0 * s2 + 6.0 * s) * y1
            + (3.0 * s2 - 2.0 * s) * m1)
            / h;
        let ddl = ((12.0 * s - 6.0) * y0
            + (6.0 * s - 4.0) * m0
            + (-12.0 * s + 6.0) * y1
            + (6.0 * s - 2.0) * m1)
            / (h * h);
        (l, dl, ddl)
    }

    /// The program's (L, L', L'') at time `t` (s, absolute), m, m/s, m/s^2.
    pub fn length(&self, t: f64) -> (f64, f64, f64) {
        self.length_in(self.initial_mode(t, &[]), t)
    }

    /// The inverse dynamics: the tension F_n (N) under which the model's L'' at the state `y` (layout
    /// [`crate::nominal::STATE_LEN`], its first six) is `l_dd` (m/s^2).
    pub fn inverse_tension(&self, y: &[f64], l_dd: f64) -> f64 {
        let m = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let a0 = self.model.accelerations(&m, 0.0)[0];
        let a1 = self.model.accelerations(&m, 1.0)[0];
        (l_dd - a0) / (a1 - a0)
    }
}

impl TensionLaw for PrescribedLength {
    fn parameters(&self) -> Vec<(&'static str, f64)> {
        let n = self.t.len();
        vec![
            ("rows", n as f64),
            ("table_end_s", self.t[n - 1]),
            ("L_first_m", self.l[0]),
            ("L_last_m", self.l[n - 1]),
            ("V_first_m_per_s", self.d[0]),
        ]
    }
    fn name(&self) -> String {
        format!(
            "length table, {} rows over {} s, {} m to {} m",
            self.t.len(),
            self.t[self.t.len() - 1],
            self.l[0],
            self.l[self.l.len() - 1]
        )
    }
    fn mode_name(&self, mode: usize) -> &'static str {
        if mode + 1 >= self.t.len() {
            "after the length table"
        } else {
            "length table"
        }
    }
    fn initial_mode(&self, t: f64, _y: &[f64]) -> usize {
        table_row(&self.t, self.t0, t)
    }
    fn tension(&self, mode: usize, t: f64, y: &[f64]) -> f64 {
        self.inverse_tension(y, self.length_in(mode, t).2)
    }
    fn switch_count(&self) -> usize {
        1
    }
    fn switches(&self, mode: usize, t: f64, _y: &[f64], g: &mut [f64]) {
        g[0] = table_switch(&self.t, self.t0, mode, t);
    }
    fn next_mode(&self, mode: usize, _k: usize, t: f64, y: &[f64]) -> usize {
        (mode + 1)
            .max(self.initial_mode(t, y))
            .min(self.t.len() - 1)
    }
}

/// The row interval [t_k, t_{k+1}) of a table's times `times` (s, from its start `t0`, s absolute) that
/// holds `t` (s): k, and n - 1 at and after the table's end (the tables' mode at t; before the start, 0).
fn table_row(times: &[f64], t0: f64, t: f64) -> usize {
    let rel = t - t0;
    times
        .partition_point(|x| *x <= rel)
        .saturating_sub(1)
        .min(times.len() - 1)
}

/// The tables' switch function in row interval `mode` at `t` (s): t - (t0 + t_{mode+1}), crossing zero at
/// the next row; 1 (no switch) after the last row.
fn table_switch(times: &[f64], t0: f64, mode: usize, t: f64) -> f64 {
    if mode + 1 < times.len() {
        t - (t0 + times[mode + 1])
    } else {
        1.0
    }
}
