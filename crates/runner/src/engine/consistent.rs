//! The consistent engagement decision (numerics revision 2, [`Events::Consistent`]): the
//! engaged set is made consistent with the velocities it produces, within the step.
//!
//! On entry the velocities V₁ solve the system with every engaged contact at its full
//! spring. Engaged contacts whose decision variable χ·w that solve makes negative are
//! candidates to be held: each applies the fraction α = 1 − β of its spring. χ·w is affine
//! in β, d = d₁ + D β, with D_kl = χ_k Δw_k under the response v_l = R⁻¹(−T_l) to removing
//! contact l's spring (one solve on the same factorisation per candidate). β solves the
//! box complementarity problem β ∈ [0, 1]: β_k = 0 ⇒ d_k ≥ 0, β_k = 1 ⇒ d_k ≤ 0, else
//! d_k = 0 ([`projected_gauss_seidel`] on the small dense D), and V = V₁ + Σ β_l v_l.
//! Engaged contacts that V reverses join the candidates and the problem is solved again.
//! A held contact keeps its teeth engaged with the stretch α ξ, the load that holds it on
//! the switching surface; one with β = 1 lets go. Then free contacts with χ·w > 0 engage
//! from zero stretch (which leaves the velocities unchanged), and engaged ones at zero
//! stretch with χ·w < 0 let go.
//!
//! [`Events::Consistent`]: crate::scene::Events::Consistent

use super::transitions::{Clock, engage, release};
use super::{Engine, Solution};
use crate::scene::Events;
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw, spring_force};
use oddflow_geometry::{Mat2, Vec2};
use oddflow_sparse::DOF;
use std::time::Instant;

/// Largest number of extra solves per step spent making the engaged set consistent.
const CONSISTENCY_SOLVES: usize = 64;
/// Tolerance on the decision variable χ·w (in a|ṡ|) of a contact held on the switching
/// surface.
pub(super) const HOLD_TOLERANCE: f64 = 1e-9;
/// Largest number of projected Gauss–Seidel sweeps on one box problem.
const PGS_SWEEPS: usize = 500;
/// The sweeps stop once no β_k moves by this much or more in a sweep.
const PGS_TOLERANCE: f64 = 1e-13;

/// One engaged contact whose full spring would reverse its decision variable, with the
/// fraction α of its spring that is applied.
#[derive(Clone, Copy, Debug)]
pub(super) struct Held {
    pub(super) k: usize,
    pub(super) alpha: f64,
}

/// Work space of the consistency pass, reused from step to step.
#[derive(Debug, Default)]
pub(super) struct HoldBuffers {
    /// Contacts held on the switching surface in the current step, and which pairs they
    /// are.
    pub(super) held: Vec<Held>,
    pub(super) is_held: Vec<bool>,
    /// V₁: the velocities with every engaged contact at its full spring.
    pub(super) base: Vec<f64>,
    /// Responses v_l to removing each held contact's spring, one column each.
    pub(super) responses: Vec<f64>,
    /// d₁, the response matrix D (row-major) and β of the box problem.
    pub(super) d1: Vec<f64>,
    pub(super) dm: Vec<f64>,
    pub(super) beta: Vec<f64>,
    /// Engagements and releases the pass decided in the current step.
    pub(super) switches: usize,
    /// Profile only: the pairs (i, j) that were columns and that were held in the step
    /// before, sorted, and a scratch list.
    prev_columns: Vec<(u32, u32)>,
    prev_held: Vec<(u32, u32)>,
    ids: Vec<(u32, u32)>,
    /// Revision 3: the responses kept within the current block, and d and β at the start
    /// of a refinement round.
    pub(super) carried: super::refine::Carried,
    pub(super) d_start: Vec<f64>,
    pub(super) beta_start: Vec<f64>,
}

/// What the hold iteration did: extra solves taken, and whether it converged before its
/// cap.
pub(super) struct HoldOutcome {
    pub(super) solves: usize,
    pub(super) converged: bool,
}

/// Projected Gauss–Seidel on the box complementarity problem of the m×m matrix `dm`
/// (row-major) and vector `d1`: β ∈ [0, 1]^m with d = d₁ + D β ≥ 0 where β_k = 0, ≤ 0 where
/// β_k = 1, and = 0 in between. `beta` holds the starting point and receives the result;
/// a non-positive diagonal sets β_k = 1. Returns the sweeps taken (at most
/// [`PGS_SWEEPS`]).
pub(super) fn projected_gauss_seidel(dm: &[f64], d1: &[f64], beta: &mut [f64]) -> u64 {
    let m = d1.len();
    let mut sweeps = 0;
    for _ in 0..PGS_SWEEPS {
        sweeps += 1;
        let mut change: f64 = 0.0;
        for r in 0..m {
            let diag = dm[r * m + r];
            let mut d = d1[r];
            for l in 0..m {
                d += dm[r * m + l] * beta[l];
            }
            let new = if diag > 0.0 {
                (beta[r] - d / diag).clamp(0.0, 1.0)
            } else {
                1.0
            };
            change = change.max((new - beta[r]).abs());
            beta[r] = new;
        }
        if change < PGS_TOLERANCE {
            break;
        }
    }
    sweeps
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Decision variable of contact k under the velocities `v` and the geometry of `sol`:
    /// χ·w for rules that engage on the centres' motion, χ times the surface slip for those
    /// that engage on the slip.
    #[inline]
    pub(crate) fn decision(
        &self,
        sol: &Solution,
        v: &[f64],
        k: usize,
        gamma: Mat2,
        spin: f64,
    ) -> f64 {
        let (slip, w) = self.pair_motion(sol, v, k, gamma, spin);
        F::decision(if self.rule.engages_on_slip() { slip } else { w })
    }

    /// Change of contact k's decision variable under a velocity response `v` (no affine
    /// part: the decision variable is affine in the responses' weights).
    #[inline]
    pub(super) fn decision_response(&self, sol: &Solution, v: &[f64], k: usize) -> f64 {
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

    /// One of the consistency pass's extra solves on the step's factorisation, in place:
    /// `columns` right sides in one multi-column solve, or one single solve (`None`),
    /// timed as the pass's solves. A non-finite velocity fails the step.
    pub(super) fn extra_solve(
        &mut self,
        rhs: &mut [f64],
        columns: Option<usize>,
    ) -> Result<(), String> {
        let t0 = Instant::now();
        let c0 = self.phase_cpu();
        match columns {
            Some(n) => self.solver.solve_many_in_place(rhs, n),
            None => self.solver.solve_in_place(rhs),
        }
        self.profile.column_seconds += t0.elapsed().as_secs_f64();
        self.profile.column_cpu += self.phase_cpu() - c0;
        if rhs.iter().any(|x| !x.is_finite()) {
            return Err("non-finite velocity from a consistency solve".into());
        }
        Ok(())
    }

    /// Tangential load of contact k's engaged teeth on the right side (force on i,
    /// torques on i and j): the spring of the stretch beyond what free teeth keep,
    /// scaled by `scale`, added to `rhs`.
    pub(super) fn add_tangential(&self, sol: &Solution, rhs: &mut [f64], k: usize, scale: f64) {
        let pr = self.st.pairs[k];
        let (i, j) = (pr.i as usize, pr.j as usize);
        let g = &sol.geo[k];
        let excess = ContactState {
            stretch: self.st.contacts[k].stretch - self.free_stretch(k, g.gap),
            ..self.st.contacts[k]
        };
        let s = spring_force(g, &excess, &self.contact, true);
        let f = s.tangential * scale;
        rhs[DOF * i] += f.x;
        rhs[DOF * i + 1] += f.y;
        rhs[DOF * i + 2] += s.torque_i * scale;
        rhs[DOF * j] -= f.x;
        rhs[DOF * j + 1] -= f.y;
        rhs[DOF * j + 2] += s.torque_j * scale;
    }

    /// Makes the engaged set consistent with the velocities it produces (the module's
    /// method); `sol` holds V₁ on entry and V on return.
    pub(crate) fn make_consistent(&mut self, sol: &mut Solution) -> Result<(), String> {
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
            self.hold_direct_or_refined(sol, &mut buf)?
        } else if hold {
            self.hold_reversed(sol, &mut buf, CONSISTENCY_SOLVES)?
        } else {
            HoldOutcome {
                solves: 0,
                converged: true,
            }
        };
        let clock = self.clock();
        if clock.in_window {
            self.st.engagement.extra_solves += outcome.solves as u64;
            if !outcome.converged {
                self.st.engagement.unconverged_steps += 1;
            }
        }
        let released = self.apply_holds(sol, &buf.held, clock);
        self.count_repeats(&mut buf);
        self.hold = buf;
        let settled = self.settle_free(sol, hold, clock);
        self.hold.switches = released + settled;
        self.profile.switches += self.hold.switches as u64;
        self.profile.switch_steps += u64::from(self.hold.switches > 0);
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
    ) -> Result<HoldOutcome, String> {
        let cap = if self.flags.refines_always() {
            0
        } else {
            CONSISTENCY_SOLVES
        };
        let direct = self.hold_reversed(sol, buf, cap)?;
        if direct.converged {
            return Ok(direct);
        }
        buf.held.clear();
        buf.is_held.fill(false);
        buf.responses.clear();
        buf.beta.clear();
        sol.vel.copy_from_slice(&buf.base);
        let refined = self.hold_refined(sol, buf)?;
        Ok(HoldOutcome {
            solves: direct.solves + refined.solves,
            converged: true,
        })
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
        let p = &mut self.profile;
        p.columns += columns;
        p.columns_repeat += columns_repeat;
        p.column_steps += u64::from(columns > 0);
        p.held += held;
        p.held_repeat += held_repeat;
    }

    /// The hold iteration: finds the engaged contacts the current velocities reverse,
    /// solves the box problem over all candidates so far, and updates `sol.vel` to
    /// V = V₁ + Σ β_l v_l, until no new candidate appears or the solves would pass `cap`.
    fn hold_reversed(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
        cap: usize,
    ) -> Result<HoldOutcome, String> {
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        let ndof = sol.vel.len();
        let mut solves = 0usize;
        loop {
            let before = buf.held.len();
            self.add_candidates(sol, buf, gamma, spin);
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
            self.box_problem(sol, buf, gamma, spin);
            self.st.engagement.pgs_sweeps +=
                projected_gauss_seidel(&buf.dm, &buf.d1, &mut buf.beta);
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

    /// Adds to the held set the engaged contacts, loaded beyond what free teeth keep, whose
    /// decision variable the current velocities make negative.
    pub(super) fn add_candidates(
        &self,
        sol: &Solution,
        buf: &mut HoldBuffers,
        gamma: Mat2,
        spin: f64,
    ) {
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if c.active
                && c.stuck
                && c.stretch != self.free_stretch(k, sol.geo[k].gap)
                && !buf.is_held[k]
            {
                let d = self.decision(sol, &sol.vel, k, gamma, spin);
                if d < -HOLD_TOLERANCE {
                    buf.held.push(Held { k, alpha: 1.0 });
                    buf.is_held[k] = true;
                }
            }
        }
    }

    /// d₁ under the full springs (V₁) and the response matrix D of the held set, with β
    /// extended by zeros for the new candidates.
    fn box_problem(&self, sol: &Solution, buf: &mut HoldBuffers, gamma: Mat2, spin: f64) {
        let ndof = sol.vel.len();
        buf.d1.clear();
        for h in &buf.held {
            buf.d1.push(self.decision(sol, &buf.base, h.k, gamma, spin));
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
                release(c, free, clock, &mut self.st.engagement);
                released += 1;
            } else {
                c.stretch = free + h.alpha * (c.stretch - free);
                held_now += 1;
            }
        }
        if clock.in_window {
            self.st.engagement.held_contacts += held_now;
        }
        released
    }

    /// Engagement of free contacts under the final velocities, and (rules that let go on
    /// reversal, `hold`) release of engaged ones that carry no load of their own.
    /// Returns how many switched.
    fn settle_free(&mut self, sol: &Solution, hold: bool, clock: Clock) -> usize {
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        let mut switched = 0;
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if !c.active
                || (c.stuck && (!hold || c.stretch != self.free_stretch(k, sol.geo[k].gap)))
            {
                continue;
            }
            // sticks() reads the chirality itself, so undo it on the decision variable
            let d = self.decision(sol, &sol.vel, k, gamma, spin);
            let x = F::decision(d);
            let stuck = F::sticks(x, c.stuck);
            if stuck != c.stuck {
                switched += 1;
                let keep = self.switch_stretch(&c);
                let c = &mut self.st.contacts[k];
                if stuck {
                    engage(c, keep, clock);
                } else {
                    release(c, keep, clock, &mut self.st.engagement);
                }
            }
        }
        switched
    }
}

#[cfg(test)]
mod tests {
    use super::projected_gauss_seidel;

    #[test]
    fn projected_gauss_seidel_solves_an_interior_and_a_bound_problem() {
        // D = [[2, 1], [1, 2]], d₁ = (−1, −1): interior solution D β = −d₁, β = (1/3, 1/3)
        let dm = [2.0, 1.0, 1.0, 2.0];
        let mut beta = [0.0; 2];
        projected_gauss_seidel(&dm, &[-1.0, -1.0], &mut beta);
        for b in beta {
            assert!((b - 1.0 / 3.0).abs() < 1e-12, "{b}");
        }
        // d₁ = (−5, 1): the unconstrained solution (11/3, −7/3) leaves the box; the
        // complementarity solution is β = (1, 0): d = (−3, 2), d₀ ≤ 0 at β₀ = 1 and
        // d₁ ≥ 0 at β₁ = 0
        let mut beta = [0.0; 2];
        projected_gauss_seidel(&dm, &[-5.0, 1.0], &mut beta);
        assert_eq!(beta, [1.0, 0.0]);
    }
}
