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
//! [`HOLD_BLOCK`] steps, and a run writes its checkpoints only at block starts, so the
//! responses a step uses are a function of the saved state and a resumed run repeats the
//! uninterrupted one bit for bit.
//!
//! [`Events::Refined`]: crate::scene::Events::Refined

use super::consistent::{HOLD_TOLERANCE, HoldBuffers, HoldOutcome, projected_gauss_seidel};
use super::{Engine, Solution};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;
use oddflow_geometry::Mat2;
use std::collections::BTreeMap;

/// Steps per block: kept responses live at most this long, and checkpoints fall on block
/// starts.
pub(crate) const HOLD_BLOCK: u64 = 32;
/// Rounds of the refinement before the kept responses are computed afresh.
const ROUNDS_BEFORE_REFRESH: usize = 10;
/// Rounds in all before the step gives up with an error (the exact responses converge in
/// one; this bounds a numerically broken step).
const ROUNDS_MAX: usize = 40;

/// Responses of held contacts kept within one block, per unit excess stretch, by pair
/// (i, j).
#[derive(Debug, Default)]
pub(super) struct Carried {
    block: u64,
    index: BTreeMap<(u32, u32), usize>,
    columns: Vec<f64>,
}

impl Carried {
    /// Forgets every kept response when `step` starts a new block.
    fn enter_block(&mut self, step: u64) {
        let block = step / HOLD_BLOCK;
        if block != self.block || step % HOLD_BLOCK == 0 {
            self.block = block;
            self.index.clear();
            self.columns.clear();
        }
    }

    fn column(&self, id: (u32, u32), ndof: usize) -> Option<&[f64]> {
        self.index
            .get(&id)
            .map(|&at| &self.columns[at * ndof..(at + 1) * ndof])
    }

    /// Keeps (or replaces) the response of pair `id`, given for the excess stretch
    /// `excess`.
    fn keep(&mut self, id: (u32, u32), response: &[f64], excess: f64) {
        let ndof = response.len();
        let at = *self.index.entry(id).or_insert_with(|| {
            self.columns.resize(self.columns.len() + ndof, 0.0);
            self.columns.len() / ndof - 1
        });
        for (x, &y) in self.columns[at * ndof..(at + 1) * ndof]
            .iter_mut()
            .zip(response)
        {
            *x = y / excess;
        }
    }
}

/// How far β and d are from complementary: |d| where 0 < β < 1, how negative d is at
/// β = 0 and how positive at β = 1, except for a contact whose diagonal of the m×m
/// response matrix `dm` is not positive (removing its spring does not raise its own
/// decision variable), which [`projected_gauss_seidel`] lets go, β = 1.
fn complementarity_gap(beta: &[f64], d: &[f64], dm: &[f64]) -> f64 {
    let m = beta.len();
    let mut worst: f64 = 0.0;
    for (r, (&b, &x)) in beta.iter().zip(d).enumerate() {
        let gap = if b >= 1.0 && dm[r * m + r] <= 0.0 {
            0.0
        } else if b <= 0.0 {
            (-x).max(0.0)
        } else if b >= 1.0 {
            x.max(0.0)
        } else {
            x.abs()
        };
        worst = worst.max(gap);
    }
    worst
}

/// Broyden's update of the m×m response matrix `dm` (row-major) from one round: β went
/// from `beta0` to `beta1` and the exact decision variables from `d0` to `d1`, so that
/// the updated matrix maps the step in β onto the change of d exactly (C. G. Broyden, "A
/// class of methods for solving nonlinear simultaneous equations", Math. Comp. 19, 1965).
fn broyden(dm: &mut [f64], beta0: &[f64], beta1: &[f64], d0: &[f64], d1: &[f64]) {
    let m = beta0.len();
    let s: Vec<f64> = beta1.iter().zip(beta0).map(|(a, b)| a - b).collect();
    let ss: f64 = s.iter().map(|x| x * x).sum();
    if ss == 0.0 {
        return;
    }
    for r in 0..m {
        let predicted: f64 = (0..m).map(|l| dm[r * m + l] * s[l]).sum();
        let u = (d1[r] - d0[r] - predicted) / ss;
        for l in 0..m {
            dm[r * m + l] += u * s[l];
        }
    }
}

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
    pub(super) fn hold_refined(
        &mut self,
        sol: &mut Solution,
        buf: &mut HoldBuffers,
    ) -> Result<HoldOutcome, String> {
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        buf.carried.enter_block(self.st.steps);
        let (mut solves, mut rounds, mut converged) = (0usize, 0usize, false);
        loop {
            // engaged contacts the present velocities reverse join the set with β = 0
            let before = buf.held.len();
            self.add_candidates(sol, buf, gamma, spin);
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
            let gap = self.round(sol, buf, grew || refresh || rounds == 1, (gamma, spin))?;
            solves += 1;
            converged = gap <= HOLD_TOLERANCE;
        }
        self.profile.refine_rounds += rounds as u64;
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
        self.profile.fresh_columns += missing.len() as u64;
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
        (gamma, spin): (Mat2, f64),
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
            let d = self.decision(sol, &sol.vel, h.k, gamma, spin);
            let shift: f64 = (0..m).map(|l| buf.dm[r * m + l] * buf.beta[l]).sum();
            buf.d_start.push(d);
            buf.d1.push(d - shift);
        }
        self.st.engagement.pgs_sweeps += projected_gauss_seidel(&buf.dm, &buf.d1, &mut buf.beta);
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
            buf.d1.push(self.decision(sol, &sol.vel, h.k, gamma, spin));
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

#[cfg(test)]
mod tests {
    use super::complementarity_gap;

    #[test]
    fn the_complementarity_gap_reads_each_bound_and_the_interior() {
        // β = 0 wants d ≥ 0, β = 1 wants d ≤ 0, 0 < β < 1 wants d = 0
        let eye3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let (beta, d) = ([0.0, 1.0, 0.5], [0.3, -0.2, 0.0]);
        assert_eq!(complementarity_gap(&beta, &d, &eye3), 0.0);
        assert_eq!(complementarity_gap(&[0.0], &[-0.25], &[1.0]), 0.25);
        assert_eq!(complementarity_gap(&[1.0], &[0.5], &[1.0]), 0.5);
        let eye2 = [1.0, 0.0, 0.0, 1.0];
        assert_eq!(
            complementarity_gap(&[0.5, 0.0], &[-0.125, 1.0], &eye2),
            0.125
        );
        // a contact with a non-positive diagonal is let go whatever its d
        assert_eq!(complementarity_gap(&[1.0], &[0.5], &[-1.0]), 0.0);
    }
}
