//! The ratchet decision: when teeth engage and let go, in one room.
//!
//! - [`lagged`]: numerics revision 1, the decision on the previous step's velocities,
//!   taken where contacts form and break;
//! - this module: the consistent decision of revisions 2 and 3, within the step — the
//!   hold of engaged contacts on the switching surface by mode ([`consistent`], revision
//!   2, direct; [`refined`], revision 3, by refinement), then the engagement of free
//!   contacts;
//! - [`hold`]: what both holds share; [`lcp`]: the box complementarity problem as pure
//!   functions;
//! - [`unload`]: the release of the rules that hold until their spring unloads;
//! - [`switch`]: the one engage / release every path uses.
//!
//! What sticks, given a decision variable, is the friction law's
//! ([`FrictionLaw::sticks_on`]), so the chirality is applied once, in
//! [`Engine::decision`].
//!
//! The consistent decision (numerics revision 2, [`Events::Consistent`]): the
//! engaged set is made consistent with the velocities it produces, within the step.
//!
//! On entry the velocities V₁ solve the system with every engaged contact at its full
//! spring. Engaged contacts whose decision variable χ·w that solve makes negative are
//! candidates to be held: each applies the fraction α = 1 − β of its spring. χ·w is affine
//! in β, d = d₁ + D β, with D_kl = χ_k Δw_k under the response v_l = R⁻¹(−T_l) to removing
//! contact l's spring (one solve on the same factorisation per candidate). β solves the
//! box complementarity problem β ∈ [0, 1]: β_k = 0 ⇒ d_k ≥ 0, β_k = 1 ⇒ d_k ≤ 0, else
//! d_k = 0 ([`lcp::solve_box`], block principal pivoting on the small dense D), and V = V₁ + Σ β_l v_l.
//! Engaged contacts that V reverses join the candidates and the problem is solved again.
//! A held contact keeps its teeth engaged with the stretch α ξ, the load that holds it on
//! the switching surface; one with β = 1 lets go. Then free contacts with χ·w > 0 engage
//! from zero stretch (which leaves the velocities unchanged), and engaged ones at zero
//! stretch with χ·w < 0 let go.
//!
//! [`Events::Consistent`]: crate::scene::Events::Consistent

mod consistent;
mod hold;
mod lagged;
mod lcp;
mod refined;
mod switch;
mod unload;

pub(crate) use hold::HOLD_BLOCK;
pub(in crate::engine) use hold::HoldBuffers;
pub(in crate::engine) use switch::{Clock, engage, release};

use super::{Background, Engine, Solution};
use crate::scene::Events;
use consistent::CONSISTENCY_SOLVES;
use hold::{Held, HoldOutcome};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;
use oddflow_geometry::Vec2;
use oddflow_sparse::DOF;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Decision variable of contact k under the velocities `v` and the geometry of `sol`:
    /// χ·w for rules that engage on the centres' motion, χ times the surface slip for those
    /// that engage on the slip.
    #[inline]
    pub(crate) fn decision(&self, sol: &Solution, v: &[f64], k: usize, bg: Background) -> f64 {
        let (slip, w) = self.pair_motion(sol, v, k, bg);
        F::decision(if self.rule.engages_on_slip() { slip } else { w })
    }

    /// Change of contact k's decision variable under a velocity response `v` (no affine
    /// part: the decision variable is affine in the responses' weights).
    #[inline]
    pub(in crate::engine) fn decision_response(&self, sol: &Solution, v: &[f64], k: usize) -> f64 {
        let pr = self.st.pairs[k];
        let (i, j) = (pr.i as usize, pr.j as usize);
        let g = &sol.geo[k];
        let du = Vec2::new(v[DOF * j] - v[DOF * i], v[DOF * j + 1] - v[DOF * i + 1]);
        let mut x = du.dot(&(g.tangent()));
        if self.rule.engages_on_slip() {
            x -= g.radius_i * v[DOF * i + 2] + g.radius_j * v[DOF * j + 2];
        }
        F::decision(x)
    }

    /// The consistent decision of a step on the velocities of its solve (switching laws
    /// under [`Events::Consistent`] and [`Events::Refined`]; nothing otherwise), timed as
    /// part of the solve and as the consistency pass.
    pub(in crate::engine) fn decide(
        &mut self,
        sol: &mut Solution,
        bg: Background,
    ) -> Result<(), String> {
        if !(F::SWITCHING && self.scene.numerics.events.consistent()) {
            return Ok(());
        }
        self.counters.decision.pass.resume();
        let decided = self.make_consistent(sol, bg);
        self.counters.decision.pass.pause();
        decided
    }

    /// Makes the engaged set consistent with the velocities it produces (the module's
    /// method); `sol` holds V₁ on entry and V on return.
    pub(crate) fn make_consistent(
        &mut self,
        sol: &mut Solution,
        bg: Background,
    ) -> Result<(), String> {
        let mut buf = std::mem::take(&mut self.hold);
        buf.held.clear();
        buf.is_held.clear();
        buf.is_held.resize(self.st.pairs.len(), false);
        buf.base.clear();
        buf.base.extend_from_slice(&sol.vel);
        buf.responses.clear();
        buf.beta.clear();
        // teeth that hold until their spring unloads are never held on a switching surface
        let hold = !self.rule.releases_on_unload();
        let outcome = if hold && self.scene.numerics.events == Events::Refined {
            self.hold_direct_or_refined(sol, &mut buf, bg)?
        } else if hold {
            self.hold_reversed(sol, &mut buf, CONSISTENCY_SOLVES, bg)?
        } else {
            HoldOutcome {
                solves: 0,
                converged: true,
            }
        };
        let clock = self.clock();
        if clock.in_window {
            self.st.engagement.hold.extra_solves += outcome.solves as u64;
            if !outcome.converged {
                self.st.engagement.hold.unconverged_steps += 1;
            }
        }
        let released = self.apply_holds(sol, &buf.held, clock);
        self.count_repeats(&mut buf);
        self.hold = buf;
        let settled = self.settle_free(sol, hold, clock, bg);
        self.hold.switches = released + settled;
        self.counters.decision.switches += self.hold.switches as u64;
        self.counters.decision.switch_steps += u64::from(self.hold.switches > 0);
        Ok(())
    }

    /// The hold of revision 3: the direct one of revision 2 (a fresh column per candidate)
    /// while the step's candidates fit in [`CONSISTENCY_SOLVES`] columns, and where they do
    /// not, the refinement from V₁ without a cap ([`refine`](super::refine)). Both solve
    /// the same box problem to [`HOLD_TOLERANCE`].
    fn hold_direct_or_refined(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
        bg: Background,
    ) -> Result<HoldOutcome, String> {
        let cap = if self.flags.refines_always() {
            0
        } else {
            CONSISTENCY_SOLVES
        };
        buf.carried.enter_block(self.st.steps);
        let direct = self.hold_reversed(sol, buf, cap, bg)?;
        // the direct hold's fresh columns (and, where it ended, its exact D) are kept
        // for the refinement, now or later in the block
        self.keep_direct_columns(sol, buf);
        if direct.converged {
            self.keep_matrix(sol, buf);
            return Ok(direct);
        }
        buf.held.clear();
        buf.is_held.fill(false);
        buf.responses.clear();
        buf.beta.clear();
        sol.vel.copy_from_slice(&buf.base);
        let refined = self.hold_refined(sol, buf, bg)?;
        Ok(HoldOutcome {
            solves: direct.solves + refined.solves,
            converged: true,
        })
    }

    /// Keeps the responses the direct hold solved, one per candidate it took, per unit
    /// excess stretch.
    fn keep_direct_columns(&self, sol: &Solution, buf: &mut HoldBuffers) {
        let ndof = sol.vel.len();
        let HoldBuffers {
            held,
            responses,
            carried,
            ..
        } = buf;
        for (h, v) in held.iter().zip(responses.chunks_exact(ndof)) {
            carried.keep(self.pair_id(h.k), v, self.excess_stretch(sol, h.k));
        }
    }

    /// Profile counts of the step's columns and held contacts, and of those that were
    /// columns or held in the step before too (pairs identified by their particles).
    fn count_repeats(&mut self, buf: &mut HoldBuffers) {
        let pairs = &self.st.pairs;
        let id = |k: usize| (pairs[k].i, pairs[k].j);
        let repeats = |now: &mut Vec<(u32, u32)>, before: &mut Vec<(u32, u32)>| {
            now.sort_unstable();
            let r = now
                .iter()
                .filter(|x| before.binary_search(x).is_ok())
                .count();
            std::mem::swap(now, before);
            (before.len() as u64, r as u64)
        };
        buf.ids.clear();
        buf.ids.extend(buf.held.iter().map(|h| id(h.k)));
        let (columns, columns_repeat) = repeats(&mut buf.ids, &mut buf.prev_columns);
        buf.ids.clear();
        let held = buf.held.iter().filter(|h| h.alpha > 0.0 && h.alpha < 1.0);
        buf.ids.extend(held.map(|h| id(h.k)));
        let (held, held_repeat) = repeats(&mut buf.ids, &mut buf.prev_held);
        let p = &mut self.counters.decision;
        p.columns += columns;
        p.columns_repeat += columns_repeat;
        p.column_steps += u64::from(columns > 0);
        p.held += held;
        p.held_repeat += held_repeat;
    }

    /// Held contacts keep the load that holds them (stretch α ξ beyond what free teeth
    /// keep); those with α = 0 let go, keeping the free teeth's part of their stretch.
    /// Returns how many let go.
    fn apply_holds(&mut self, sol: &Solution, held: &[Held], clock: Clock) -> usize {
        let mut held_now = 0u64;
        let mut released = 0;
        for h in held {
            if h.alpha == 1.0 {
                continue;
            }
            let free = self.free_stretch(h.k, sol.geo[h.k].gap);
            let c = &mut self.st.contacts[h.k];
            if h.alpha == 0.0 {
                release(c, free, clock, &mut self.st.engagement.episodes);
                released += 1;
            } else {
                c.stretch = free + h.alpha * (c.stretch - free);
                held_now += 1;
            }
        }
        if clock.in_window {
            self.st.engagement.hold.held_contacts += held_now;
        }
        released
    }

    /// Engagement of free contacts under the final velocities, and (rules that let go on
    /// reversal, `hold`) release of engaged ones that carry no load of their own.
    /// Returns how many switched.
    fn settle_free(&mut self, sol: &Solution, hold: bool, clock: Clock, bg: Background) -> usize {
        let mut switched = 0;
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if !c.active
                || (c.stuck && (!hold || c.stretch != self.free_stretch(k, sol.geo[k].gap)))
            {
                continue;
            }
            let d = self.decision(sol, &sol.vel, k, bg);
            let stuck = F::sticks_on(d, c.stuck);
            if stuck != c.stuck {
                switched += 1;
                let keep = self.switch_stretch(&c);
                let c = &mut self.st.contacts[k];
                if stuck {
                    engage(c, keep, clock);
                } else {
                    release(c, keep, clock, &mut self.st.engagement.episodes);
                }
            }
        }
        switched
    }
}
