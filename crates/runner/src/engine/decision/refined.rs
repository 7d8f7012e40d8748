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

/// Rounds of the refinement before the kept responses are computed afresh.
const ROUNDS_BEFORE_REFRESH: usize = 10;
/// Rounds in all before the step gives up with an error (the exact responses converge in
/// one; this bounds a numerically broken step).
const ROUNDS_MAX: usize = 40;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The pair (i, j) of listed pair k.
    #[inline]
    fn pair_id(&self, k: usize) -> (u32, u32) {
        let p = self.st.pairs[k];
        (p.i, p.j)
    }

    /// Contact k's stretch beyond what its free teeth keep.
    #[inline]
    fn excess_stretch(&self, sol: &Solution, k: usize) -> f64 {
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
        buf.carried.enter_block(self.st.steps);
        let (mut solves, mut rounds, mut converged) = (0usize, 0usize, false);
        loop {
            // engaged contacts the present velocities reverse join the set with β = 0
            let before = buf.held.len();
            self.add_candidates(sol, buf, bg);
            let grew = buf.held.len() > before;
            if grew {
                solves += self.keep_missing(sol, buf, before, false)?;
                buf.beta.resize(buf.held.len(), 0.0);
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
            }
            let gap = self.round(sol, buf, grew || refresh || rounds == 1, bg)?;
            solves += 1;
            converged = gap <= HOLD_TOLERANCE;
        }
        self.counters.decision.refine_rounds += rounds as u64;
        for (h, b) in buf.held.iter_mut().zip(&buf.beta) {
            h.alpha = 1.0 - b;
        }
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

    /// One round: the box problem of D̃ about the present β and the decision variables
    /// d of the present velocities (exact for that β: new candidates enter with β = 0),
    /// then the exact velocities for its solution by one solve. Returns how far the new
    /// β and the new velocities' d are from complementary.
    fn round(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
        rebuild: bool,
        bg: Background,
    ) -> Result<f64, String> {
        let ndof = sol.vel.len();
        let m = buf.held.len();
        if rebuild {
            buf.dm.clear();
            buf.dm.resize(m * m, 0.0);
            for l in 0..m {
                let k = buf.held[l].k;
                let column = buf.carried.column(self.pair_id(k), ndof).expect("kept");
                let excess = self.excess_stretch(sol, k);
                for (r, h) in buf.held.iter().enumerate() {
                    buf.dm[r * m + l] = excess * self.decision_response(sol, column, h.k);
                }
            }
        }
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
