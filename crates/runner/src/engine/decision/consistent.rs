//! The hold of numerics revision 2 ([`Events::Consistent`]), direct: one fresh response
//! column per candidate, at most [`CONSISTENCY_SOLVES`] a step (a step with more holds
//! none), and the box problem on the exact response matrix.
//!
//! On entry the velocities V₁ solve the system with every engaged contact at its full
//! spring. Engaged contacts whose decision variable χ·w that solve makes negative are
//! candidates to be held: each applies the fraction α = 1 − β of its spring. χ·w is affine
//! in β, d = d₁ + D β, with D_kl = χ_k Δw_k under the response v_l = R⁻¹(−T_l) to removing
//! contact l's spring (one solve on the same factorisation per candidate). β solves the
//! box complementarity problem ([`lcp`](super::lcp)), and V = V₁ + Σ β_l v_l. Engaged
//! contacts that V reverses join the candidates and the problem is solved again.
//!
//! [`Events::Consistent`]: crate::scene::Events::Consistent

use super::super::Background;
use super::super::{Engine, Solution};
use super::hold::{HoldBuffers, HoldOutcome};
use super::lcp::solve_box;
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;

/// Largest number of extra solves per step spent making the engaged set consistent.
pub(in crate::engine) const CONSISTENCY_SOLVES: usize = 64;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The hold iteration: finds the engaged contacts the current velocities reverse,
    /// solves the box problem over all candidates so far, and updates `sol.vel` to
    /// V = V₁ + Σ β_l v_l, until no new candidate appears or the solves would pass `cap`.
    pub(in crate::engine) fn hold_reversed(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
        cap: usize,
        bg: Background,
    ) -> Result<HoldOutcome, String> {
        let ndof = sol.vel.len();
        let mut solves = 0usize;
        loop {
            let before = buf.held.len();
            self.add_candidates(sol, buf, bg);
            if buf.held.len() == before {
                return Ok(HoldOutcome {
                    solves,
                    converged: true,
                });
            }
            let fresh = buf.held.len() - before;
            if solves + fresh > cap {
                buf.held.truncate(before);
                return Ok(HoldOutcome {
                    solves,
                    converged: false,
                });
            }
            // responses to removing each new candidate's spring, in one multi-column solve
            let start = buf.responses.len();
            buf.responses.resize(start + fresh * ndof, 0.0);
            for idx in before..buf.held.len() {
                let k = buf.held[idx].k;
                let at = start + (idx - before) * ndof;
                self.add_tangential(sol, &mut buf.responses[at..at + ndof], k, -1.0);
            }
            self.extra_solve(&mut buf.responses[start..], Some(fresh))?;
            solves += fresh;
            self.box_problem(sol, buf, bg);
            self.st.engagement.hold.pgs_sweeps += solve_box(&buf.dm, &buf.d1, &mut buf.beta);
            // V = V₁ + Σ β_l v_l
            sol.vel.copy_from_slice(&buf.base);
            for (l, v) in buf.responses.chunks_exact(ndof).enumerate() {
                if buf.beta[l] != 0.0 {
                    for (x, y) in sol.vel.iter_mut().zip(v) {
                        *x += buf.beta[l] * y;
                    }
                }
            }
            for (h, b) in buf.held.iter_mut().zip(&buf.beta) {
                h.alpha = 1.0 - b;
            }
        }
    }

    /// d₁ under the full springs (V₁) and the response matrix D of the held set, with β
    /// extended by zeros for the new candidates.
    fn box_problem(&self, sol: &Solution, buf: &mut HoldBuffers, bg: Background) {
        let ndof = sol.vel.len();
        buf.d1.clear();
        for h in &buf.held {
            buf.d1.push(self.decision(sol, &buf.base, h.k, bg));
        }
        let m = buf.held.len();
        buf.dm.clear();
        buf.dm.resize(m * m, 0.0);
        for (r, h) in buf.held.iter().enumerate() {
            for (l, v) in buf.responses.chunks_exact(ndof).enumerate() {
                buf.dm[r * m + l] = self.decision_response(sol, v, h.k);
            }
        }
        buf.beta.resize(m, 0.0);
    }
}
