//! The run's counters, in the manner of rapier's `Counters`: one value with a sub-struct
//! per stage of the step, each written only by the room that runs the stage, and timers
//! that resume and pause around the work they time. Timers are off unless the run is
//! profiled ([`crate::run_profiled`]), so a plain run reads no clock inside the step;
//! counts are always kept (they cost an addition). Timers are set before the first step;
//! what the engine's construction timed is not counted. [`Counters::profile`] is the flat
//! [`Profile`] that summaries and benchmarks read.

use super::Profile;
use super::stats::phase_cpu_seconds;
use std::time::Instant;

/// A stopwatch that resumes and pauses: wall seconds, and the thread's CPU seconds when
/// asked for; a no-op while off.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Timer {
    on: bool,
    cpu: bool,
    started: Option<(Instant, f64)>,
    seconds: f64,
    cpu_seconds: f64,
}

impl Timer {
    fn new(on: bool, cpu: bool) -> Self {
        Timer {
            on,
            cpu: on && cpu,
            ..Timer::default()
        }
    }

    /// Starts timing (nothing while off).
    #[inline]
    pub(crate) fn resume(&mut self) {
        if self.on {
            let cpu = if self.cpu { phase_cpu_seconds() } else { 0.0 };
            self.started = Some((Instant::now(), cpu));
        }
    }

    /// Stops timing and adds the time since [`Timer::resume`].
    #[inline]
    pub(crate) fn pause(&mut self) {
        if let Some((t0, c0)) = self.started.take() {
            self.seconds += t0.elapsed().as_secs_f64();
            if self.cpu {
                self.cpu_seconds += phase_cpu_seconds() - c0;
            }
        }
    }

    /// Wall seconds timed so far.
    pub(crate) fn seconds(&self) -> f64 {
        self.seconds
    }

    /// CPU seconds of the thread timed so far (0 unless asked for).
    pub(crate) fn cpu_seconds(&self) -> f64 {
        self.cpu_seconds
    }
}

/// The neighbour list and the matrix pattern ([`neighbours`](super::neighbours)).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NeighbourCounters {
    pub(crate) search: Timer,
    pub(crate) symbolic: Timer,
    pub(crate) rebuilds: u64,
}

/// Assembly, factorisation and solve ([`assembly`](super::assembly)).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SolveCounters {
    pub(crate) assembly: Timer,
    pub(crate) factorisation: Timer,
    pub(crate) solve: Timer,
}

/// The consistent decision ([`decision`](super::decision)).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DecisionCounters {
    /// The whole pass, and its multi-column solves.
    pub(crate) pass: Timer,
    pub(crate) columns_solve: Timer,
    pub(crate) held: u64,
    pub(crate) held_repeat: u64,
    pub(crate) columns: u64,
    pub(crate) columns_repeat: u64,
    pub(crate) column_steps: u64,
    pub(crate) switches: u64,
    pub(crate) switch_steps: u64,
    pub(crate) refine_rounds: u64,
    pub(crate) fresh_columns: u64,
}

/// The step control ([`control`](super::control)).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ControlCounters {
    /// Its time counts with the update ([`Profile::contact_update`]).
    pub(crate) choose: Timer,
    pub(crate) error_estimate: f64,
    pub(crate) cap_steps: [u64; 3],
}

/// Every counter of a run.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Counters {
    pub(crate) neighbours: NeighbourCounters,
    pub(crate) solve: SolveCounters,
    pub(crate) decision: DecisionCounters,
    pub(crate) control: ControlCounters,
    /// Moving particles and stretches ([`integrate`](super::integrate)) and contact
    /// states ([`transitions`](super::transitions)).
    pub(crate) integrate: Timer,
    pub(crate) transitions: Timer,
    /// Stress samples ([`observe`](super::observe)).
    pub(crate) stress: Timer,
}

impl Counters {
    /// Turns the timers on (`timed`), in CPU seconds of the thread too for the
    /// factorisation, the solves and the consistency pass (`cpu`); the counts so far are
    /// kept.
    pub(crate) fn time(&mut self, timed: bool, cpu: bool) {
        let (wall, both) = (Timer::new(timed, false), Timer::new(timed, cpu));
        self.neighbours.search = wall;
        self.neighbours.symbolic = wall;
        self.solve.assembly = wall;
        self.solve.factorisation = both;
        self.solve.solve = both;
        self.decision.pass = both;
        self.decision.columns_solve = both;
        self.control.choose = wall;
        self.integrate = wall;
        self.transitions = wall;
        self.stress = wall;
    }

    /// The flat profile of the counters (the factorisation's own counts and sizes, the
    /// packing and the timed window are the caller's).
    pub(crate) fn profile(&self) -> Profile {
        let (n, s, d, c) = (&self.neighbours, &self.solve, &self.decision, &self.control);
        Profile {
            neighbour: n.search.seconds(),
            symbolic: n.symbolic.seconds(),
            assembly: s.assembly.seconds(),
            factorisation: s.factorisation.seconds(),
            // the consistency pass counts as solving
            solve: s.solve.seconds() + d.pass.seconds(),
            contact_update: self.integrate.seconds()
                + self.transitions.seconds()
                + c.choose.seconds(),
            stress: self.stress.seconds(),
            rebuilds: n.rebuilds,
            held: d.held,
            held_repeat: d.held_repeat,
            columns: d.columns,
            columns_repeat: d.columns_repeat,
            column_steps: d.column_steps,
            switches: d.switches,
            switch_steps: d.switch_steps,
            column_seconds: d.columns_solve.seconds(),
            consistency_seconds: d.pass.seconds(),
            factorisation_cpu: s.factorisation.cpu_seconds(),
            solve_cpu: s.solve.cpu_seconds(),
            column_cpu: d.columns_solve.cpu_seconds(),
            consistency_cpu: d.pass.cpu_seconds(),
            refine_rounds: d.refine_rounds,
            fresh_columns: d.fresh_columns,
            error_estimate: c.error_estimate,
            control_seconds: c.choose.seconds(),
            cap_steps: c.cap_steps,
            ..Profile::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Timer;

    #[test]
    fn a_timer_adds_what_it_timed_between_resume_and_pause_and_nothing_while_off() {
        let mut on = Timer::new(true, false);
        on.resume();
        std::thread::sleep(std::time::Duration::from_millis(5));
        on.pause();
        let first = on.seconds();
        assert!(first >= 0.004, "{first}");
        // paused: time passing is not counted
        std::thread::sleep(std::time::Duration::from_millis(5));
        on.pause();
        assert_eq!(on.seconds(), first);
        on.resume();
        on.pause();
        assert!(on.seconds() >= first);
        let mut off = Timer::new(false, true);
        off.resume();
        std::thread::sleep(std::time::Duration::from_millis(2));
        off.pause();
        assert_eq!((off.seconds(), off.cpu_seconds()), (0.0, 0.0));
    }
}
