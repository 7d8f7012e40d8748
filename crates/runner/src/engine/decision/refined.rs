//! The hold of numerics revision 3 ([`Events::Refined`]): the box problem of
//! [`consistent`](super::consistent) solved by refinement on the step's factorisation,
//! with the responses of the held contacts carried over from earlier steps.
//!
//! The held set barely changes from one step to the next (98.6 % of the contacts held in a
//! step were held in the step before, ratchet I at N = 500, docs/bench/ratchet.md), and a
//! contact's response v_l = R⁻¹(−T_l) to removing its spring changes little while the
//! contact network moves by a few d_max. So the response of each held contact is kept
//! (per unit of its stretch beyond what free teeth keep) and reused to build an
//! approximate response matrix D̃; only contacts without a kept response take a column
//! of the multi-column solve. The box problem is then solved by the iteration
//!
//!   β' = box solution of d + D̃ (β' − β),   V = V₁ + R⁻¹(−Σ β'_l T_l),   d = d(V),
//!
//! one single solve per round, until d and β' are complementary to the decision
//! tolerance: its fixed points are exactly the solutions of the box problem with the
//! true D, whatever D̃ is, so the result is that of revision 2 to the tolerance. When
//! the rounds do not converge the kept responses are computed afresh, which makes
//! D̃ = D and the next round exact.
//!
//! Determinism: the kept responses are forgotten at the start of every block of
//! [`HOLD_BLOCK`](super::hold::HOLD_BLOCK) steps, and a run writes its checkpoints only at block starts, so the
//! responses a step uses are a function of the saved state and a resumed run repeats the
//! uninterrupted one bit for bit.
//!
//! [`Events::Refined`]: crate::scene::Events::Refined

use super::super::Background;
use super::super::{Engine, Solution};
use super::hold::{HoldBuffers, HoldOutcome};
use super::lcp::{HOLD_TOLERANCE, broyden, complementarity_gap, solve_box};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;

/// Where a round's D̃ comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fill {
    /// As it stands (the last round's, with Broyden's correction).
    None,
    /// Every entry from the kept responses (after they were computed afresh).
    Columns,
    /// The first round of a step: the entries between contacts of the matrix the last
    /// hold of the block ended with, the others from the kept responses.
    Carried,
    /// New candidates from this index on: their rows and columns from the kept
    /// responses, the rest as it stands.
    From(usize),
}

/// Rounds of the refinement before the kept responses are computed afresh.
const ROUNDS_BEFORE_REFRESH: usize = 10;
/// Rounds in all before the step gives up with an error (the exact responses converge in
/// one; this bounds a numerically broken step).
const ROUNDS_MAX: usize = 40;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The pair (i, j) of listed pair k.
    #[inline]
    pub(super) fn pair_id(&self, k: usize) -> (u32, u32) {
        let p = self.st.pairs[k];
        (p.i, p.j)
    }

    /// Contact k's stretch beyond what its free teeth keep.
    #[inline]
    pub(super) fn excess_stretch(&self, sol: &Solution, k: usize) -> f64 {
        self.st.contacts[k].stretch - self.free_stretch(k, sol.geo[k].gap)
    }

    /// The hold of revision 3 (the module's method): `sol.vel` holds V₁ on entry and V on
    /// return, `buf.held` the candidates with their α.
    pub(in crate::engine) fn hold_refined(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
        bg: Background,
    ) -> Result<HoldOutcome, String> {
        let (mut solves, mut rounds, mut converged) = (0usize, 0usize, false);
        loop {
            // engaged contacts the present velocities reverse join the set with β = 0
            let before = buf.held.len();
            self.add_candidates(sol, buf, bg);
            let grew = buf.held.len() > before;
            let mut fill = Fill::None;
            if grew {
                solves += self.keep_missing(sol, buf, before, false)?;
                buf.beta.resize(buf.held.len(), 0.0);
                fill = Fill::From(before);
            } else if converged || buf.held.is_empty() {
                break;
            }
            rounds += 1;
            if rounds > ROUNDS_MAX {
                return Err(format!(
                    "the hold did not converge in {ROUNDS_MAX} rounds ({} contacts held)",
                    buf.held.len()
                ));
            }
            let refresh = rounds % ROUNDS_BEFORE_REFRESH == 0;
            if refresh {
                solves += self.keep_missing(sol, buf, 0, true)?;
                fill = Fill::Columns;
            } else if rounds == 1 {
                fill = Fill::Carried;
            }
            let gap = self.round(sol, buf, fill, bg)?;
            solves += 1;
            converged = gap <= HOLD_TOLERANCE;
        }
        self.counters.decision.refine_rounds += rounds as u64;
        for (h, b) in buf.held.iter_mut().zip(&buf.beta) {
            h.alpha = 1.0 - b;
        }
        self.keep_matrix(sol, buf);
        Ok(HoldOutcome {
            solves,
            converged: true,
        })
    }

    /// Computes, in one multi-column solve, the responses of the held contacts from
    /// index `from` on that have none kept (all of them with `all`), and keeps them.
    /// Returns the columns solved.
    fn keep_missing(
        &mut self,
        sol: &Solution,
        buf: &mut HoldBuffers,
        from: usize,
        all: bool,
    ) -> Result<usize, String> {
        let ndof = sol.vel.len();
        let missing: Vec<usize> = buf.held[from..]
            .iter()
            .map(|h| h.k)
            .filter(|&k| all || buf.carried.column(self.pair_id(k), ndof).is_none())
            .collect();
        if missing.is_empty() {
            return Ok(0);
        }
        buf.responses.clear();
        buf.responses.resize(missing.len() * ndof, 0.0);
        for (c, &k) in missing.iter().enumerate() {
            self.add_tangential(sol, &mut buf.responses[c * ndof..(c + 1) * ndof], k, -1.0);
        }
        self.extra_solve(&mut buf.responses, Some(missing.len()))?;
        self.counters.decision.fresh_columns += missing.len() as u64;
        for (c, &k) in missing.iter().enumerate() {
            let excess = self.excess_stretch(sol, k);
            buf.carried.keep(
                self.pair_id(k),
                &buf.responses[c * ndof..(c + 1) * ndof],
                excess,
            );
        }
        Ok(missing.len())
    }

    /// Keeps the response matrix the hold ended with for the next step of the block.
    pub(in crate::engine) fn keep_matrix(&self, sol: &Solution, buf: &mut HoldBuffers) {
        buf.ids.clear();
        buf.ids.extend(buf.held.iter().map(|h| self.pair_id(h.k)));
        buf.excess.clear();
        buf.excess
            .extend(buf.held.iter().map(|h| self.excess_stretch(sol, h.k)));
        buf.carried.keep_matrix(&buf.ids, &buf.dm, &buf.excess);
    }

    /// Entry (r, l) of D̃ from contact l's kept response `column` for its excess stretch
    /// `excess`: the change of contact r's decision variable when l's spring is removed.
    fn entry_from_column(
        &self,
        sol: &Solution,
        buf: &HoldBuffers,
        r: usize,
        (excess, column): (f64, &[f64]),
    ) -> f64 {
        excess * self.decision_response(sol, column, buf.held[r].k)
    }

    /// Fills D̃ as `fill` says (see [`Fill`]). Each held contact's pair, excess stretch and
    /// kept response are looked up once.
    fn fill_matrix(&self, sol: &Solution, buf: &mut HoldBuffers, fill: Fill) {
        if fill == Fill::None {
            return;
        }
        let (m, ndof) = (buf.held.len(), sol.vel.len());
        buf.ids.clear();
        buf.ids.extend(buf.held.iter().map(|h| self.pair_id(h.k)));
        buf.excess.clear();
        buf.excess
            .extend(buf.held.iter().map(|h| self.excess_stretch(sol, h.k)));
        let kept = |l: usize| {
            let column = buf.carried.column(buf.ids[l], ndof).expect("kept");
            (buf.excess[l], column)
        };
        let mut dm = vec![0.0; m * m];
        let old = match fill {
            Fill::From(old) => old,
            _ => 0,
        };
        // the old block keeps its entries (and this step's corrections)
        for r in 0..old {
            dm[r * m..r * m + old].copy_from_slice(&buf.dm[r * old..(r + 1) * old]);
        }
        for l in 0..m {
            let column = kept(l);
            for r in 0..m {
                if r < old && l < old {
                    continue;
                }
                let carried = match fill {
                    Fill::Carried => buf
                        .carried
                        .matrix_entry(buf.ids[r], buf.ids[l])
                        .map(|x| x * buf.excess[l]),
                    _ => None,
                };
                dm[r * m + l] =
                    carried.unwrap_or_else(|| self.entry_from_column(sol, buf, r, column));
            }
        }
        buf.dm = dm;
    }

    /// One round: the box problem of D̃ about the present β and the decision variables
    /// d of the present velocities (exact for that β: new candidates enter with β = 0),
    /// then the exact velocities for its solution by one solve. Returns how far the new
    /// β and the new velocities' d are from complementary.
    fn round(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
        fill: Fill,
        bg: Background,
    ) -> Result<f64, String> {
        let ndof = sol.vel.len();
        let m = buf.held.len();
        self.fill_matrix(sol, buf, fill);
        // d₁ of the linearisation d ≈ d₁ + D̃ β about the present β
        buf.d1.clear();
        buf.d_start.clear();
        buf.beta_start.clear();
        buf.beta_start.extend_from_slice(&buf.beta);
        for (r, h) in buf.held.iter().enumerate() {
            let d = self.decision(sol, &sol.vel, h.k, bg);
            let shift: f64 = (0..m).map(|l| buf.dm[r * m + l] * buf.beta[l]).sum();
            buf.d_start.push(d);
            buf.d1.push(d - shift);
        }
        self.st.engagement.hold.pgs_sweeps += solve_box(&buf.dm, &buf.d1, &mut buf.beta);
        // exact velocities for this β: V = V₁ + R⁻¹(−Σ β_l T_l)
        buf.responses.clear();
        buf.responses.resize(ndof, 0.0);
        for (h, &b) in buf.held.iter().zip(&buf.beta) {
            if b != 0.0 {
                self.add_tangential(sol, &mut buf.responses, h.k, -b);
            }
        }
        self.extra_solve(&mut buf.responses, None)?;
        for ((v, &b), &dv) in sol.vel.iter_mut().zip(&buf.base).zip(&buf.responses) {
            *v = b + dv;
        }
        buf.d1.clear();
        for h in &buf.held {
            buf.d1.push(self.decision(sol, &sol.vel, h.k, bg));
        }
        broyden(
            &mut buf.dm,
            &buf.beta_start,
            &buf.beta,
            &buf.d_start,
            &buf.d1,
        );
        Ok(complementarity_gap(&buf.beta, &buf.d1, &buf.dm))
    }
}
