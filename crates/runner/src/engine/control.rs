//! Step control by the rates the stress depends on ([`StepControl::PairRms`], numerics
//! revision 3).
//!
//! The stress is a sum over interacting pairs: lubrication forces of the gaps within the
//! cut-off, spring forces of the overlaps and of the tangential stretches. In one explicit
//! step a pair's gap or overlap changes by dt·v_n and a stretch by dt·slip, so the error the
//! step makes in the stress is set by those pair rates in an average over pairs, not by
//! the fastest particle. The control takes dt = d_max / max(1, s) with s the root mean
//! square of the pair rates, the norm of adaptive step control over many components
//! (E. Hairer, S. P. Nørsett and G. Wanner, *Solving Ordinary Differential Equations I*,
//! Springer 1993, §II.4; G. Söderlind, "Digital filters in adaptive time-stepping", ACM
//! TOMS 29, 2003, on controlling steps by such a norm); the maximum of the old control is
//! what grows with N. The rates are those of the step's own solve, so the rule keeps no
//! state beyond the step and a resumed run takes the same steps.
//!
//! Two caps keep what the norm averages away safe, each local to what it concerns: a
//! closing pair covers at most [`OVERLAP_ROOM`] of its remaining distance to the overlap
//! bound in one step, and a particle moves at most [`SKIN_SHARE`] of the neighbour skin in
//! one step relative to the flow (so that no pair passes through the skin unlisted). A
//! particle that takes part in no interacting pair enters only the second, which at the
//! default skin binds only at non-affine speeds above 12.5 a|ṡ| (d_max = 2e-3), where the
//! old control took steps over six times shorter.

use super::{Engine, OVERLAP_BOUND, Solution};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;
use oddflow_geometry::{Mat2, Mat2Ext, Vec2};
use oddflow_sparse::DOF;

/// Share of its room to the overlap bound that a closing pair may cover in one step.
pub(super) const OVERLAP_ROOM: f64 = 0.25;
/// Share of the neighbour skin that a particle may move in one step (relative to the flow):
/// the list is rebuilt after the step in which a particle may have moved half the skin, so
/// a pair can come at most twice this share of the skin closer than the list guarantees,
/// within that one step.
pub(super) const SKIN_SHARE: f64 = 0.25;

/// What the control found in one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PairRates {
    /// Interacting pairs counted.
    pub(crate) pairs: usize,
    /// Root mean square of the pair rates (0 without interacting pairs).
    pub(crate) rms: f64,
    /// Longest step the caps allow (∞ when none binds).
    pub(crate) cap: f64,
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The rates of the interacting pairs and the caps under the velocities of `sol`.
    pub(crate) fn pair_rates(&self, sol: &Solution, gamma: Mat2, spin: f64) -> PairRates {
        let mut sum = 0.0;
        let mut pairs = 0usize;
        let mut cap = f64::INFINITY;
        let v = &sol.vel;
        for k in 0..self.st.pairs.len() {
            let c = &self.st.contacts[k];
            let g = &sol.geo[k];
            if self.coefficients(g, c).is_none() {
                continue;
            }
            let pr = self.st.pairs[k];
            let (i, j) = (DOF * pr.i as usize, DOF * pr.j as usize);
            let du = Vec2::new(v[j] - v[i], v[j + 1] - v[i + 1]) + gamma.mul_vec(g.separation);
            let vn = du.dot(&g.normal);
            let mut rate2 = vn * vn;
            if F::TANGENTIAL && c.active && self.spring_on(c) {
                let (slip, _) = self.pair_motion(sol, v, k, gamma, spin);
                rate2 += slip * slip;
            }
            sum += rate2;
            pairs += 1;
            if vn < 0.0 {
                // at the bound itself the run stops on the overlap check
                let room = (OVERLAP_BOUND + g.gap).max(1e-9);
                cap = cap.min(OVERLAP_ROOM * room / -vn);
            }
        }
        let skin = SKIN_SHARE * self.scene.numerics.skin;
        for p in 0..self.radii.len() {
            let u = sol.u(p).norm();
            if u > 0.0 {
                cap = cap.min(skin / u);
            }
        }
        let rms = if pairs > 0 {
            (sum / pairs as f64).sqrt()
        } else {
            0.0
        };
        PairRates { pairs, rms, cap }
    }

    /// The speed that sets the step under [`StepControl::PairRms`]: dt = d_max / speed is
    /// the shorter of d_max / max(1, rms) and the caps.
    ///
    /// [`StepControl::PairRms`]: crate::scene::StepControl::PairRms
    pub(super) fn pair_rms_speed(&self, sol: &Solution, gamma: Mat2, spin: f64) -> f64 {
        let r = self.pair_rates(sol, gamma, spin);
        let d_max = self.scene.numerics.d_max;
        r.rms.max(1.0).max(d_max / r.cap)
    }
}

/// Views for the tests.
#[cfg(test)]
impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The speeds that set the step under the old and the new control, dt = d_max / speed,
    /// for the engine's own solution with the velocities `vel` (relative to the flow).
    pub(crate) fn step_speeds(&self, vel: &[f64]) -> (f64, f64) {
        let mut sol = self.sol.clone();
        sol.vel.copy_from_slice(vel);
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        (
            self.fastest(&sol, gamma, spin),
            self.pair_rms_speed(&sol, gamma, spin),
        )
    }
}
