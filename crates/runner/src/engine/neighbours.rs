//! The pair list and the matrix pattern: rebuilding the neighbour list (contact states
//! carried over by pair identity), the symbolic analysis of a new pattern, and when a
//! rebuild is due.

use super::Background;
use super::Engine;
use oddflow_boundary::{Boundary, wrap};
use oddflow_contact::{ContactState, FrictionLaw};
use oddflow_geometry::Mat2Ext;

/// Largest centre distance at which two particles of radii a and b interact, given the
/// lubrication cut-off `h_max` on the reduced gap.
#[inline]
fn pair_range(h_max: f64) -> impl Fn(f64, f64) -> f64 {
    move |a, b| (a + b) * (1.0 + 0.5 * h_max)
}

/// Frobenius norm of the velocity gradient: the fastest rate at which the affine flow
/// stretches a distance.
#[inline]
pub(super) fn gradient_norm(bg: Background) -> f64 {
    (bg.gamma.m11 * bg.gamma.m11
        + bg.gamma.m12 * bg.gamma.m12
        + bg.gamma.m21 * bg.gamma.m21
        + bg.gamma.m22 * bg.gamma.m22)
        .sqrt()
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Wraps the particles into the primary cell and rebuilds the pair list and the matrix
    /// pattern, carrying contact states over by pair identity.
    pub(super) fn rebuild(&mut self) -> Result<(), String> {
        let h = self.st.cell.basis();
        let hinv = h.inv();
        for p in self.st.positions.iter_mut() {
            *p = wrap(h, hinv, *p);
        }
        std::mem::swap(&mut self.old_pairs, &mut self.st.pairs);
        std::mem::swap(&mut self.old_contacts, &mut self.st.contacts);
        let skin = self.scene.numerics.skin;
        let range = pair_range(self.scene.numerics.h_max);
        self.counters.neighbours.search.resume();
        self.grid.pairs(
            h,
            &self.st.positions,
            &self.radii,
            self.max_range,
            |a, b| range(a, b) + skin,
            &mut self.st.pairs,
        );
        self.counters.neighbours.search.pause();
        let (old_pairs, old_states) = (&self.old_pairs, &self.old_contacts);
        self.st.contacts.clear();
        let mut k = 0;
        for p in &self.st.pairs {
            while k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) < (p.i, p.j) {
                k += 1;
            }
            let carried = k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) == (p.i, p.j);
            self.st.contacts.push(if carried {
                old_states[k]
            } else {
                ContactState::default()
            });
        }
        self.st.drift.iter_mut().for_each(|d| *d = 0.0);
        self.st.affine_since = 0.0;
        // the pattern depends on which pairs are listed, not on their image shifts: an
        // unchanged list keeps its symbolic analysis
        let same = old_pairs.len() == self.st.pairs.len()
            && old_pairs
                .iter()
                .zip(&self.st.pairs)
                .all(|(a, b)| (a.i, a.j) == (b.i, b.j));
        if !same || !self.solver.has_pattern() {
            self.analyse()?;
        }
        self.counters.neighbours.rebuilds += 1;
        Ok(())
    }

    /// The matrix pattern of the current pair list and its symbolic analysis.
    pub(super) fn analyse(&mut self) -> Result<(), String> {
        self.counters.neighbours.symbolic.resume();
        let analysed = self
            .solver
            .set_pattern(self.st.pairs.iter().map(|p| (p.i as usize, p.j as usize)));
        self.counters.neighbours.symbolic.pause();
        analysed
    }

    /// Advances the cell and the clock over the step of length `dt`, and rebuilds the pair
    /// list when the cell was recombined or a particle may have moved half the skin.
    pub(super) fn advance_cell(&mut self, dt: f64, bg: Background) -> Result<(), String> {
        let recombined = self.st.cell.advance(dt);
        self.st.strain += dt;
        self.st.steps += 1;
        self.st.affine_since += dt;
        if recombined || self.needs_rebuild(bg) {
            self.rebuild()?;
        }
        Ok(())
    }

    /// Whether a particle may have moved half the skin since the last rebuild: twice the
    /// largest non-affine drift plus the affine stretch of the largest pair range.
    pub(super) fn needs_rebuild(&self, bg: Background) -> bool {
        let max_drift = self.st.drift.iter().cloned().fold(0.0, f64::max);
        let g = gradient_norm(bg);
        let affine = self.max_range * ((g * self.st.affine_since).exp() - 1.0);
        2.0 * max_drift + affine > self.scene.numerics.skin
    }
}
