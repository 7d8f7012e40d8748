//! Time integration of the positions and of the tangential stretches, and the midpoint
//! predictor–corrector.

use super::Background;
use super::{Engine, Solution};
use crate::scene::{Integrator, Relaxation};
use oddflow_boundary::{Boundary, wrap};
use oddflow_contact::FrictionLaw;
use oddflow_geometry::{Mat2, Mat2Ext};

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Advances the stretches and the particles over the step of length `dt` with the
    /// velocities of `sol` (with the midpoint's corrector first).
    pub(super) fn integrate(
        &mut self,
        sol: &mut Solution,
        dt: f64,
        bg: Background,
    ) -> Result<(), String> {
        self.counters.integrate.resume();
        let midpoint = self.scene.numerics.integrator == Integrator::Midpoint;
        let corrected = if midpoint {
            self.corrector(sol, dt, bg)
        } else {
            Ok(())
        };
        if corrected.is_ok() {
            self.advance_stretches(sol, dt, bg, true);
            self.move_particles(sol, dt, bg, midpoint);
        }
        self.counters.integrate.pause();
        corrected
    }

    /// Moves the particles over dt with the velocities of `sol` (relative to the flow)
    /// plus the affine flow, taken where the velocities were solved for (the midpoint's
    /// positions with the predictor–corrector).
    pub(super) fn move_particles(
        &mut self,
        sol: &Solution,
        dt: f64,
        bg: Background,
        midpoint: bool,
    ) {
        for p in 0..self.radii.len() {
            let u = sol.u(p);
            let x = self.st.positions[p];
            let at = if midpoint { self.midpoint[p] } else { x };
            self.st.positions[p] = x + (u + bg.gamma.mul_vec(at)) * dt;
        }
    }

    /// Midpoint predictor–corrector: moves to the half step with the predictor's
    /// velocities (contact states frozen, cell advanced without recombination), solves
    /// there into `sol`, which then holds the corrector's velocities and geometry;
    /// positions and stretches are restored so that the caller takes the full step with
    /// them.
    pub(super) fn corrector(
        &mut self,
        sol: &mut Solution,
        dt: f64,
        bg: Background,
    ) -> Result<(), String> {
        let half = 0.5 * dt;
        self.saved_stretch.clear();
        self.saved_stretch
            .extend(self.st.contacts.iter().map(|c| c.stretch));
        self.advance_stretches(sol, half, bg, false);
        self.midpoint.clear();
        for p in 0..self.radii.len() {
            let x = self.st.positions[p];
            self.midpoint
                .push(x + (sol.u(p) + bg.gamma.mul_vec(x)) * half);
        }
        std::mem::swap(&mut self.midpoint, &mut self.st.positions);
        let solved = self.with_cell_advanced(half, |e| e.solve_into(sol, None));
        std::mem::swap(&mut self.midpoint, &mut self.st.positions);
        for (c, &s) in self.st.contacts.iter_mut().zip(&self.saved_stretch) {
            c.stretch = s;
        }
        solved
    }

    /// Wraps the particles into the primary cell of basis `h` (when the pair list is
    /// rebuilt).
    pub(super) fn wrap_positions(&mut self, h: Mat2) {
        let hinv = h.inv();
        for p in self.st.positions.iter_mut() {
            *p = wrap(h, hinv, *p);
        }
    }

    /// Integrates the tangential stretch of stuck contacts over dt with the slip of the
    /// velocities and geometry of `sol` (nothing for smooth particles).
    /// With `full` (the step itself, not the predictor's half step), also records how
    /// often a stuck contact's slip reverses from one step to the next (the signature of a
    /// tangential spring integrated at its stability edge), and lets go of engaged teeth
    /// whose spring has unloaded, χ·ξ < 0, under the rules that hold until then.
    pub(super) fn advance_stretches(
        &mut self,
        sol: &Solution,
        dt: f64,
        bg: Background,
        full: bool,
    ) {
        if !F::TANGENTIAL {
            return;
        }
        let clock = self.clock();
        let count = full && clock.in_window;
        let unload = full && self.releases_on_unload();
        let local = self.implicit_stretch();
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if c.active && self.spring_on(&c) {
                let (mut slip, _) = self.pair_motion(sol, &sol.vel, k, bg);
                if local {
                    slip = self.relax_locally(slip, sol, k, dt);
                }
                if count && c.last_slip != 0.0 {
                    self.st.engagement.springs.stuck_steps += 1;
                    if slip * c.last_slip < 0.0 {
                        self.st.engagement.springs.slip_reversals += 1;
                    }
                }
                let mut c = c;
                c.stretch += slip * dt;
                c.last_slip = slip;
                if unload {
                    self.release_if_unloaded(&mut c, slip, clock);
                }
                self.st.contacts[k] = c;
            } else if c.last_slip != 0.0 {
                self.st.contacts[k].last_slip = 0.0;
            }
        }
    }

    /// Contact k's slip as the implicit-stretch advance takes it over dt: times the local
    /// relaxation factor of the scene's [`Relaxation`] in its own pair's resistance,
    /// x = dt k_t a m: 1/(1 + x), or the exact (1 − e⁻ˣ)/x.
    #[inline]
    pub(super) fn relax_locally(&self, slip: f64, sol: &Solution, k: usize, dt: f64) -> f64 {
        let kt = self.contact.kt * sol.geo[k].mean_radius();
        let x = dt * kt * sol.mobility[k];
        if self.scene.numerics.relaxation == Relaxation::Linear {
            slip / (1.0 + x)
        } else if x > 1e-6 {
            slip * (-(-x).exp_m1() / x)
        } else {
            slip * (1.0 - 0.5 * x)
        }
    }
}
