//! The pair list and the matrix pattern: rebuilding the neighbour list (contact states
//! carried over by pair identity), the symbolic analysis of a new pattern, and when a
//! rebuild is due.

use super::Background;
use super::{Engine, Solution};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;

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
        self.wrap_positions(h);
        std::mem::swap(&mut self.old_pairs, &mut self.st.pairs);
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
        self.carry_contacts();
        self.st.drift.iter_mut().for_each(|d| *d = 0.0);
        self.st.affine_since = 0.0;
        // the pattern depends on which pairs are listed, not on their image shifts: an
        // unchanged list keeps its symbolic analysis
        let old_pairs = &self.old_pairs;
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

    /// Advances the cell and the clock over the step of length `dt` taken with the
    /// velocities of `sol`, and rebuilds the pair list when the cell was recombined or a
    /// particle may have moved half the skin.
    pub(super) fn advance_cell(
        &mut self,
        sol: &Solution,
        dt: f64,
        bg: Background,
    ) -> Result<(), String> {
        for (p, d) in self.st.drift.iter_mut().enumerate() {
            *d += sol.u(p).norm() * dt;
        }
        let recombined = self.st.cell.advance(dt);
        self.st.strain += dt;
        self.st.steps += 1;
        self.st.affine_since += dt;
        if recombined || self.needs_rebuild(bg) {
            self.rebuild()?;
        }
        Ok(())
    }

    /// Runs `f` with the cell advanced by `dt` within its current basis (no recombination),
    /// as the midpoint's corrector solves there, and puts the cell back as it was.
    pub(super) fn with_cell_advanced<R>(&mut self, dt: f64, f: impl FnOnce(&mut Self) -> R) -> R {
        let start = self.st.cell.clone();
        self.st.cell.advance_within(dt);
        let r = f(self);
        self.st.cell = start;
        r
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
