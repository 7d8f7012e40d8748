//! The step driver: one time step as the sequence of its phases, each a method of the
//! room that owns what it writes, taking what it reads and handing on what the next reads:
//!
//! 1. [`plan`](super::control): the step control before the solve ([`StepPlan`]);
//! 2. [`solve_into`](super::assembly): assemble and solve for the velocities;
//! 3. [`decide`](super::decision): the consistent ratchet decision on those velocities;
//! 4. [`sample_if_due`](super::observe): a stress sample, when one is due;
//! 5. [`choose`](super::control): the step's length from its own solve;
//! 6. [`integrate`](super::integrate): stretches and positions over the step;
//! 7. [`advance_cell`](super::neighbours): the cell, the clock and the neighbour list;
//! 8. [`update_contacts`](super::transitions): contacts formed and broken at the new
//!    positions (and the lagged decision).
//!
//! The imposed flow is read once, when the step starts ([`Background`]).
//!
//! [`StepPlan`]: super::control::StepPlan

use super::{Engine, Solution};
use oddflow_boundary::Boundary;
use oddflow_contact::FrictionLaw;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// One time step of at most `max_dt`; returns its length.
    pub(crate) fn step(&mut self, max_dt: f64) -> Result<f64, String> {
        self.with_solution(|e, sol| e.step_with(sol, max_dt))
    }

    /// One time step, solving into and passing on `sol`.
    fn step_with(&mut self, sol: &mut Solution, max_dt: f64) -> Result<f64, String> {
        let bg = self.background();
        let plan = self.plan(max_dt);
        self.solve_into(sol, plan.implicit())?;
        self.decide(sol, bg)?;
        self.sample_if_due(sol, plan.implicit());
        let dt = self.choose(sol, &plan, bg);
        self.integrate(sol, dt, bg)?;
        self.advance_cell(sol, dt, bg)?;
        self.update_contacts(&sol.vel);
        Ok(dt)
    }
}
