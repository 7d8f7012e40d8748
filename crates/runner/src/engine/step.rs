//! The step driver: the order of the phases of one time step and its length.

use super::{Engine, Solution};
use crate::scene::{Integrator, StepControl};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;
use oddflow_geometry::Mat2;
use std::time::Instant;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// One time step of at most `max_dt`; returns its length.
    pub(crate) fn step(&mut self, max_dt: f64) -> Result<f64, String> {
        self.with_solution(|e, sol| e.step_with(sol, max_dt))
    }

    /// One time step, solving into and passing on `sol`.
    fn step_with(&mut self, sol: &mut Solution, max_dt: f64) -> Result<f64, String> {
        let (d_max, integrator) = (self.scene.numerics.d_max, self.scene.numerics.integrator);
        let implicit = matches!(
            integrator,
            Integrator::ImplicitSprings | Integrator::ImplicitContacts
        );
        let control = self.scene.numerics.step_control;
        // implicit springs are linearised over a step set by the previous step's speeds
        // (or planned by the error control)
        let dt_implicit = if control.by_error() {
            self.planned_step().min(max_dt)
        } else {
            (d_max / self.st.last_speed.max(1.0)).min(max_dt)
        };
        self.solve_into(sol, implicit.then_some(dt_implicit))?;
        if F::SWITCHING && self.scene.numerics.events.consistent() {
            let t0 = Instant::now();
            let c0 = self.phase_cpu();
            self.make_consistent(sol)?;
            let seconds = t0.elapsed().as_secs_f64();
            self.profile.solve += seconds;
            self.profile.consistency_seconds += seconds;
            self.profile.consistency_cpu += self.phase_cpu() - c0;
        }
        if self.st.sampler.due(self.st.strain) {
            let t0 = Instant::now();
            let s = self.sample(sol, implicit.then_some(dt_implicit));
            self.st.sampler.record(s);
            self.profile.stress += t0.elapsed().as_secs_f64();
        }
        let t_update = Instant::now();
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        let (speed, dt) = match control {
            StepControl::Error | StepControl::Stress => {
                let dt = self.error_control(sol, (gamma, spin), dt_implicit, !implicit);
                (d_max / dt, dt)
            }
            StepControl::Fastest | StepControl::PairRms => {
                let speed = if control == StepControl::Fastest {
                    self.fastest(sol, gamma, spin)
                } else {
                    self.pair_rms_speed(sol, gamma, spin)
                };
                let dt = if implicit {
                    dt_implicit
                } else {
                    (d_max / speed).min(max_dt)
                };
                (speed, dt)
            }
        };
        self.st.last_speed = speed;
        let midpoint = integrator == Integrator::Midpoint;
        if midpoint {
            self.corrector(sol, dt)?;
        }
        self.advance_stretches(sol, dt, gamma, spin, true);
        self.move_particles(sol, dt, gamma, midpoint);
        self.profile.contact_update += t_update.elapsed().as_secs_f64();
        let recombined = self.st.cell.advance(dt);
        self.st.strain += dt;
        self.st.steps += 1;
        self.st.affine_since += dt;
        if recombined || self.needs_rebuild(gamma) {
            self.rebuild()?;
        }
        let t0 = Instant::now();
        self.update_contacts(&sol.vel);
        self.profile.contact_update += t0.elapsed().as_secs_f64();
        Ok(dt)
    }

    /// CPU seconds of the thread when the profile times phases in CPU time, else 0.
    #[inline]
    pub(super) fn phase_cpu(&self) -> f64 {
        if self.flags.phase_cpu {
            super::stats::phase_cpu_seconds()
        } else {
            0.0
        }
    }

    /// The speed that sets the step: the largest non-affine particle speed and contact
    /// surface slip, and at least 1 (in a|ṡ|).
    pub(super) fn fastest(&self, sol: &Solution, gamma: Mat2, spin: f64) -> f64 {
        let mut speed: f64 = 1.0;
        for p in 0..self.radii.len() {
            speed = speed.max(sol.u(p).norm());
        }
        if F::TANGENTIAL {
            for k in 0..self.st.pairs.len() {
                if self.st.contacts[k].active {
                    let (slip, _) = self.pair_motion(sol, &sol.vel, k, gamma, spin);
                    speed = speed.max(slip.abs());
                }
            }
        }
        speed
    }
}
