//! The feedback law (23) of the braking mechanism, driven by a nominal program.

use crate::control::program::{NominalProgram, ProgramCursor, ProgramPoint};
use std::cell::Cell;

/// The feedback law (23) as the brake force of the mechanism, eq. (23) with the nominal program of the
/// same scenario (N):
///
/// F = [F_n(t) - rho V(t)^2 / 2] + p_l (l - L(t)) + p_V (V_l - V(t)),
///
/// with the program's tension F_n, length L (m) and rate V (m/s) at time t, the released length `l` and
/// release rate `v_l` of the mechanism, gains p_l (N/m) and p_V (N s/m). The bracket converts the nominal
/// model's generalized force F_n into the brake force of the mechanism: F_n is the mean of the exit tension
/// and the brake force, F_n = F + rho V^2/2 (`validation/NOMINAL.md`, section 1); the paper's (23) writes
/// F_n, which is the same law when rho V^2/2 is negligible. After the program's end its final length and
/// tension hold and its rate is 0.
///
/// Built with [`Feedback::new`]. It keeps the last program point it looked up (a one-entry memo keyed on
/// the time's bits): an integrator step evaluates the law and the tracked nominal several times at the
/// same instant (the brake force of the step, the root functions, the observer), and the program lookup
/// (a search, a Hermite interpolation and the law's tension) is then done once. The memo returns the very
/// point [`NominalProgram::at`] returns for that time, so the results are bitwise the same; other times
/// are looked up from the last one's place in the program ([`NominalProgram::at_from`], also bitwise
/// the same). It is a
/// [`Cell`]: a `Feedback` belongs to one run on one thread (it is not `Sync`); parallel studies build
/// one per run.
pub struct Feedback<'p, 'a> {
    /// The nominal program.
    pub program: &'p NominalProgram<'a>,
    /// Length gain p_l, N/m.
    pub p_l: f64,
    /// Rate gain p_V, N s/m.
    pub p_v: f64,
    /// Linear density of the tether, kg/m.
    pub rho: f64,
    /// The last lookup: the bits of its time and the program's point there.
    memo: Cell<Option<(u64, ProgramPoint)>>,
    /// Where the last lookup fell in the program ([`NominalProgram::at_from`]).
    cursor: Cell<ProgramCursor>,
}

impl<'p, 'a> Feedback<'p, 'a> {
    /// The law (23) following `program`, with the length gain `p_l` (N/m), the rate gain `p_v` (N s/m)
    /// and the tether's linear density `rho` (kg/m).
    pub fn new(program: &'p NominalProgram<'a>, p_l: f64, p_v: f64, rho: f64) -> Self {
        Self {
            program,
            p_l,
            p_v,
            rho,
            memo: Cell::new(None),
            cursor: Cell::new(ProgramCursor::default()),
        }
    }

    /// The program's point at `t` ([`NominalProgram::at`]), from the memo when `t` is the last time
    /// looked up (compared bit for bit).
    fn point(&self, t: f64) -> ProgramPoint {
        let bits = t.to_bits();
        if let Some((b, p)) = self.memo.get() {
            if b == bits {
                return p;
            }
        }
        let mut cursor = self.cursor.get();
        let p = self.program.at_from(t, &mut cursor);
        self.cursor.set(cursor);
        self.memo.set(Some((bits, p)));
        p
    }

    /// The brake force F (N) at time `t` (s) for the released length `l` (m) and rate `v_l` (m/s).
    pub fn force(&self, t: f64, l: f64, v_l: f64) -> f64 {
        let p = self.point(t);
        let vn = if t >= self.program.t_end() {
            0.0
        } else {
            p.v()
        };
        law23(
            p.f_n - 0.5 * self.rho * vn * vn,
            p.l(),
            vn,
            l,
            v_l,
            self.p_l,
            self.p_v,
        )
    }

    /// The program's length L(t) (m) and rate V(t) (m/s) the law steers to; after the program's end its
    /// final length and a rate of 0. At the end itself, the program's own final rate (its left limit):
    /// the chain's rate is continuous there, so an error measured against the post-end 0 would only
    /// show the reference's jump (V(t_end) ~ 0.01 m/s for law 24), not a tracking error.
    pub fn nominal(&self, t: f64) -> (f64, f64) {
        let p = self.point(t);
        if t > self.program.t_end() {
            (p.l(), 0.0)
        } else {
            (p.l(), p.v())
        }
    }

    /// The instants where the law's nominal inputs are not smooth (s): the program's switches (where F_n
    /// may jump, e.g. the relay law 27) and its end (where the program's rate is replaced by 0).
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.program.switches.iter().map(|s| s.t).collect();
        b.push(self.program.t_end());
        b
    }
}

/// Eq. (23) itself (N): F = F_0 + p_l (l - L) + p_V (V_l - V), with the nominal brake force `f0`, length
/// `l_nom` (m) and rate `v_nom` (m/s), the released length `l` and rate `v_l`, and the gains `p_l` (N/m) and
/// `p_v` (N s/m).
pub fn law23(f0: f64, l_nom: f64, v_nom: f64, l: f64, v_l: f64, p_l: f64, p_v: f64) -> f64 {
    f0 + p_l * (l - l_nom) + p_v * (v_l - v_nom)
}
