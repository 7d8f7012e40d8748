//! The timed window of a run's profile: benchmarks time runs of different sizes over the
//! same strain window, so the window opens at a given strain ([`BenchFlags::time_from`];
//! 0 times the whole run after packing), in CPU seconds of the simulation thread.

use crate::BenchFlags;
use crate::engine::{Profile, thread_cpu_seconds};
use std::time::Instant;

/// Where the timed window opened: strain, wall and CPU seconds, steps, and the phase
/// profile at that moment.
struct Mark {
    strain: f64,
    wall: f64,
    cpu: Option<f64>,
    steps: u64,
    profile: Profile,
}

/// The clock of a run: its start, the CPU time after packing, and the timed window.
pub(crate) struct Timing {
    start: Instant,
    time_from: f64,
    packing_seconds: f64,
    cpu_after_packing: Option<f64>,
    mark: Option<Mark>,
}

impl Timing {
    /// A clock started at `start`, with the packing just done.
    pub(crate) fn after_packing(start: Instant, flags: BenchFlags) -> Self {
        Timing {
            start,
            time_from: flags.time_from,
            packing_seconds: start.elapsed().as_secs_f64(),
            cpu_after_packing: thread_cpu_seconds(),
            mark: None,
        }
    }

    /// Opens the window when the strain reached has come to its start.
    pub(crate) fn open_if_due(
        &mut self,
        strain: f64,
        steps: u64,
        profile: impl FnOnce() -> Profile,
    ) {
        if self.mark.is_none() && self.time_from > 0.0 && strain >= self.time_from - 1e-12 {
            self.mark = Some(Mark {
                strain,
                wall: self.start.elapsed().as_secs_f64(),
                cpu: thread_cpu_seconds(),
                steps,
                profile: profile(),
            });
        }
    }

    /// Wall seconds since the start.
    pub(crate) fn wall_seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// The profile of the timed window, given the run's final `profile`, `steps` and
    /// total wall seconds `wall`.
    pub(crate) fn window(&self, profile: Profile, steps: u64, wall: f64) -> Profile {
        let cpu_now = thread_cpu_seconds();
        let cpu_since = |then: Option<f64>| match (cpu_now, then) {
            (Some(a), Some(b)) => a - b,
            _ => f64::NAN,
        };
        match &self.mark {
            Some(m) => Profile {
                window_cpu_seconds: cpu_since(m.cpu),
                packing: self.packing_seconds,
                window_from: m.strain,
                window_seconds: wall - m.wall,
                window_steps: steps - m.steps,
                ..profile.since(&m.profile)
            },
            None => Profile {
                window_cpu_seconds: cpu_since(self.cpu_after_packing),
                packing: self.packing_seconds,
                window_seconds: wall - self.packing_seconds,
                window_steps: steps,
                ..profile
            },
        }
    }
}
