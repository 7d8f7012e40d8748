//! What the two holds of the consistent decision share: their work space, the responses
//! revision 3 keeps within a block of steps, the candidates (engaged contacts the present
//! velocities reverse), and the extra solves on the step's factorisation.

use super::super::Background;
use super::super::{Engine, Solution};
use super::lcp::HOLD_TOLERANCE;
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw, spring_force};
use oddflow_sparse::DOF;
use std::collections::BTreeMap;

/// Steps per block: kept responses live at most this long, and checkpoints fall on block
/// starts ([`refined`](super::refined)).
pub(crate) const HOLD_BLOCK: u64 = 32;

/// One engaged contact whose full spring would reverse its decision variable, with the
/// fraction α of its spring that is applied.
#[derive(Clone, Copy, Debug)]
pub(in crate::engine) struct Held {
    pub(in crate::engine) k: usize,
    pub(in crate::engine) alpha: f64,
}

/// Work space of the consistency pass, reused from step to step.
#[derive(Debug, Default)]
pub(in crate::engine) struct HoldBuffers {
    /// Contacts held on the switching surface in the current step, and which pairs they
    /// are.
    pub(in crate::engine) held: Vec<Held>,
    pub(in crate::engine) is_held: Vec<bool>,
    /// V₁: the velocities with every engaged contact at its full spring.
    pub(in crate::engine) base: Vec<f64>,
    /// Responses v_l to removing each held contact's spring, one column each.
    pub(in crate::engine) responses: Vec<f64>,
    /// d₁, the response matrix D (row-major) and β of the box problem.
    pub(in crate::engine) d1: Vec<f64>,
    pub(in crate::engine) dm: Vec<f64>,
    pub(in crate::engine) beta: Vec<f64>,
    /// Engagements and releases the pass decided in the current step.
    pub(in crate::engine) switches: usize,
    /// Profile only: the pairs (i, j) that were columns and that were held in the step
    /// before, sorted, and a scratch list.
    pub(super) prev_columns: Vec<(u32, u32)>,
    pub(super) prev_held: Vec<(u32, u32)>,
    pub(super) ids: Vec<(u32, u32)>,
    /// The held contacts' excess stretches, in the order of `held` (revision 3).
    pub(super) excess: Vec<f64>,
    /// Revision 3: the responses kept within the current block, and d and β at the start
    /// of a refinement round.
    pub(in crate::engine) carried: Carried,
    pub(in crate::engine) d_start: Vec<f64>,
    pub(in crate::engine) beta_start: Vec<f64>,
}

/// What the hold iteration did: extra solves taken, and whether it converged before its
/// cap.
pub(in crate::engine) struct HoldOutcome {
    pub(in crate::engine) solves: usize,
    pub(in crate::engine) converged: bool,
}

/// Responses of held contacts kept within one block, per unit excess stretch, by pair
/// (i, j).
#[derive(Debug, Default)]
pub(in crate::engine) struct Carried {
    block: u64,
    index: BTreeMap<(u32, u32), usize>,
    columns: Vec<f64>,
    /// The response matrix the last hold of the block ended with (Broyden's corrections
    /// included), per unit excess stretch of the contact each column removes, and the
    /// pairs of its rows and columns.
    matrix: Vec<f64>,
    matrix_at: BTreeMap<(u32, u32), usize>,
}

impl Carried {
    /// Forgets every kept response when `step` starts a new block.
    pub(in crate::engine) fn enter_block(&mut self, step: u64) {
        let block = step / HOLD_BLOCK;
        if block != self.block || step % HOLD_BLOCK == 0 {
            self.block = block;
            self.index.clear();
            self.columns.clear();
            self.matrix.clear();
            self.matrix_at.clear();
        }
    }

    /// Keeps the m×m response matrix `dm` (row-major) of the contacts `ids`, whose
    /// columns were computed for the excess stretches `excess`.
    pub(in crate::engine) fn keep_matrix(
        &mut self,
        ids: &[(u32, u32)],
        dm: &[f64],
        excess: &[f64],
    ) {
        let m = ids.len();
        self.matrix.clear();
        self.matrix
            .extend((0..m * m).map(|i| dm[i] / excess[i % m]));
        self.matrix_at.clear();
        self.matrix_at
            .extend(ids.iter().enumerate().map(|(at, &id)| (id, at)));
    }

    /// Entry (row `r`, column `l`) of the kept matrix per unit excess, where both pairs
    /// are in it.
    pub(in crate::engine) fn matrix_entry(&self, r: (u32, u32), l: (u32, u32)) -> Option<f64> {
        let m = self.matrix_at.len();
        let (&a, &b) = (self.matrix_at.get(&r)?, self.matrix_at.get(&l)?);
        Some(self.matrix[a * m + b])
    }

    pub(in crate::engine) fn column(&self, id: (u32, u32), ndof: usize) -> Option<&[f64]> {
        self.index
            .get(&id)
            .map(|&at| &self.columns[at * ndof..(at + 1) * ndof])
    }

    /// Keeps (or replaces) the response of pair `id`, given for the excess stretch
    /// `excess`.
    pub(in crate::engine) fn keep(&mut self, id: (u32, u32), response: &[f64], excess: f64) {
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

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// One of the consistency pass's extra solves on the step's factorisation, in place:
    /// `columns` right sides in one multi-column solve, or one single solve (`None`),
    /// timed as the pass's solves. A non-finite velocity fails the step.
    pub(in crate::engine) fn extra_solve(
        &mut self,
        rhs: &mut [f64],
        columns: Option<usize>,
    ) -> Result<(), String> {
        self.counters.decision.columns_solve.resume();
        match columns {
            Some(n) => self.solver.solve_many_in_place(rhs, n),
            None => self.solver.solve_in_place(rhs),
        }
        self.counters.decision.columns_solve.pause();
        if rhs.iter().any(|x| !x.is_finite()) {
            return Err("non-finite velocity from a consistency solve".into());
        }
        Ok(())
    }

    /// Tangential load of contact k's engaged teeth on the right side (force on i,
    /// torques on i and j): the spring of the stretch beyond what free teeth keep,
    /// scaled by `scale`, added to `rhs`.
    pub(in crate::engine) fn add_tangential(
        &self,
        sol: &Solution,
        rhs: &mut [f64],
        k: usize,
        scale: f64,
    ) {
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

    /// Adds to the held set the engaged contacts, loaded beyond what free teeth keep, whose
    /// decision variable the current velocities make negative.
    pub(in crate::engine) fn add_candidates(
        &self,
        sol: &Solution,
        buf: &mut HoldBuffers,
        bg: Background,
    ) {
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if c.active
                && c.stuck
                && c.stretch != self.free_stretch(k, sol.geo[k].gap)
                && !buf.is_held[k]
            {
                let d = self.decision(sol, &sol.vel, k, bg);
                if d < -HOLD_TOLERANCE {
                    buf.held.push(Held { k, alpha: 1.0 });
                    buf.is_held[k] = true;
                }
            }
        }
    }
}
