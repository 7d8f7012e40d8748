//! Run statistics: engagement episodes of ratchet contacts and the consistency pass's
//! counts ([`Engagement`]), and the wall and CPU time of each phase of the time loop
//! ([`Profile`]), with the switches benchmarks use to undo a scene's savings
//! ([`BenchFlags`]).

use oddflow_contact::ContactState;
use serde::{Deserialize, Serialize};

/// Number of log₂ buckets of the engagement-lifetime histogram (1, 2–3, 4–7, … steps).
pub const LIFETIME_BUCKETS: usize = 16;

/// Statistics of frictional contacts over the averaging window, one part per room that
/// counts it (saved in checkpoints; the parts are flattened, so the saved form is one
/// object).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Engagement {
    /// Engagement episodes, ended by the decision's switches.
    #[serde(flatten)]
    pub episodes: Episodes,
    /// The consistency pass's counts, kept by the decision.
    #[serde(flatten)]
    pub hold: HoldCounts,
    /// Stuck springs' slips, counted as the stretches advance.
    #[serde(flatten)]
    pub springs: SpringCounts,
    /// Steps taken inside the window, counted by the contact transitions.
    pub window_steps: u64,
}

/// Engagement episodes (a ratchet contact from the step its teeth engage to the step they
/// let go, or the contact ends), counted when the episode ends at a strain inside the
/// averaging window.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Episodes {
    /// Episodes ended.
    #[serde(rename = "episodes")]
    pub count: u64,
    /// Sum of their lifetimes in steps.
    pub steps: u64,
    /// Sum of their lifetimes in strain.
    pub strain: f64,
    /// Episodes by lifetime in steps: bucket b holds lifetimes in [2^b, 2^(b+1)).
    pub histogram: [u64; LIFETIME_BUCKETS],
}

/// Counts of the consistency pass.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HoldCounts {
    /// Sum over steps of the number of contacts held on the switching surface.
    pub held_contacts: u64,
    /// Extra triangular solves taken to make the engaged set consistent.
    pub extra_solves: u64,
    /// Steps whose consistency iteration stopped at its cap before converging.
    pub unconverged_steps: u64,
    /// Work of the consistency pass's box problems (whole run), in passes over the m×m
    /// matrix: principal pivoting iterations, plus projected Gauss–Seidel sweeps where
    /// the pivoting handed over.
    #[serde(default)]
    pub pgs_sweeps: u64,
}

/// Counts of stuck contacts' slips.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpringCounts {
    /// Steps of stuck contacts that were stuck the step before too.
    #[serde(default)]
    pub stuck_steps: u64,
    /// Of those, steps whose surface slip had the opposite sign the step before.
    #[serde(default)]
    pub slip_reversals: u64,
}

impl Engagement {
    /// The summary over a window of `strain` with `particles` particles.
    pub(crate) fn summary(&self, particles: usize, strain: f64) -> crate::EngagementSummary {
        let per = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        let (ep, hold, springs) = (&self.episodes, &self.hold, &self.springs);
        let episodes = ep.count as f64;
        let steps = self.window_steps as f64;
        crate::EngagementSummary {
            episodes: ep.count,
            lifetime_steps: per(ep.steps as f64, episodes),
            lifetime_strain: per(ep.strain, episodes),
            releases_per_particle_strain: per(episodes, particles as f64 * strain),
            short_fraction: per((ep.histogram[0] + ep.histogram[1]) as f64, episodes),
            held_per_step: per(hold.held_contacts as f64, steps),
            extra_solves_per_step: per(hold.extra_solves as f64, steps),
            unconverged_fraction: per(hold.unconverged_steps as f64, steps),
            slip_reversal_fraction: per(springs.slip_reversals as f64, springs.stuck_steps as f64),
            pgs_sweeps_per_step: per(hold.pgs_sweeps as f64, steps),
            histogram: ep.histogram.to_vec(),
        }
    }
}

impl Episodes {
    /// Ends the engagement episode of contact state `c` at (`step`, `strain`).
    pub(super) fn end(&mut self, c: &ContactState, step: u64, strain: f64) {
        self.record(step - c.engaged_step, strain - c.engaged_strain);
    }

    fn record(&mut self, steps: u64, strain: f64) {
        self.count += 1;
        self.steps += steps;
        self.strain += strain;
        let b = (63 - steps.max(1).leading_zeros() as usize).min(LIFETIME_BUCKETS - 1);
        self.histogram[b] += 1;
    }
}

/// Wall time per phase of the time loop and event counts, for the benchmark breakdown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Neighbour search (grid binning and pair list), seconds.
    pub neighbour: f64,
    /// Symbolic analysis (ordering and elimination structure), seconds.
    pub symbolic: f64,
    /// Assembly of R and the right side, seconds.
    pub assembly: f64,
    /// Numeric Cholesky factorisation, seconds.
    pub factorisation: f64,
    /// Triangular solves, seconds.
    pub solve: f64,
    /// Moving particles, stretches and contact states, seconds.
    pub contact_update: f64,
    /// Stress evaluation at samples, seconds.
    pub stress: f64,
    /// Initial configuration, seconds.
    pub packing: f64,
    /// Neighbour-list rebuilds (each with one symbolic analysis).
    pub rebuilds: u64,
    /// Symbolic analyses.
    pub analyses: u64,
    /// Numeric factorisations.
    pub factorisations: u64,
    /// Stored entries of the Cholesky factor at the end of the run (faer stores each
    /// supernode as a dense block, so the upper triangles of its diagonal blocks count).
    #[serde(default)]
    pub factor_entries: u64,
    /// Floating-point operations of one numeric factorisation at the end of the run.
    #[serde(default)]
    pub factor_flops: f64,
    /// Strain at which the timed window opened (0: the whole run is timed).
    #[serde(default)]
    pub window_from: f64,
    /// Wall seconds inside the timed window.
    #[serde(default)]
    pub window_seconds: f64,
    /// Time steps inside the timed window.
    #[serde(default)]
    pub window_steps: u64,
    /// CPU seconds of this thread inside the timed window (NaN where the platform does
    /// not report them).
    #[serde(default)]
    pub window_cpu_seconds: f64,
    /// Consistency pass: sum over steps of the contacts held on the switching surface
    /// (0 < α < 1), and of those that were held in the step before too.
    #[serde(default)]
    pub held: u64,
    #[serde(default)]
    pub held_repeat: u64,
    /// Sum over steps of the extra solve columns (one per candidate to be held), and of
    /// those whose contact was a column in the step before too.
    #[serde(default)]
    pub columns: u64,
    #[serde(default)]
    pub columns_repeat: u64,
    /// Steps that took at least one extra column.
    #[serde(default)]
    pub column_steps: u64,
    /// Engagements and releases decided by the consistency pass, and the steps with at
    /// least one.
    #[serde(default)]
    pub switches: u64,
    #[serde(default)]
    pub switch_steps: u64,
    /// Wall seconds of the consistency pass's multi-column solves, and of the whole pass
    /// (the pass is also counted in `solve`).
    #[serde(default)]
    pub column_seconds: f64,
    #[serde(default)]
    pub consistency_seconds: f64,
    /// CPU seconds of this thread in the numeric factorisation, the single solve, the
    /// multi-column solves and the whole consistency pass (measured with
    /// [`BenchFlags::phase_cpu`] only, else 0).
    #[serde(default)]
    pub factorisation_cpu: f64,
    #[serde(default)]
    pub solve_cpu: f64,
    #[serde(default)]
    pub column_cpu: f64,
    #[serde(default)]
    pub consistency_cpu: f64,
    /// Revision 3's hold: rounds of the refinement (one single solve each), and the
    /// columns solved for held contacts without a kept response (or when the kept ones
    /// were computed afresh).
    #[serde(default)]
    pub refine_rounds: u64,
    #[serde(default)]
    pub fresh_columns: u64,
    /// Sum over steps of the error control's estimate of the step's local error (a
    /// dimensionless sum, not a time; `step_control = "error"` or `"stress"` only).
    #[serde(default)]
    pub error_estimate: f64,
    /// Wall seconds of the step control: the error estimate, the caps and the choice of
    /// the next step (also counted in `contact_update`).
    #[serde(default)]
    pub control_seconds: f64,
    /// Steps of the error controls whose successor a cap shortened below what the
    /// controller wanted, by the cap that bound: closing pairs, the neighbour skin, the
    /// affine stretch of the neighbour list.
    #[serde(default)]
    pub cap_steps: [u64; 3],
}

/// CPU time consumed so far by the calling thread, in seconds (Linux scheduler
/// statistics; None elsewhere). Benchmarks compare CPU time, which other processes on a
/// shared machine perturb far less than wall time.
pub(crate) fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

impl Profile {
    /// Seconds of the timed window: CPU seconds of the thread where the platform reports
    /// them, wall seconds otherwise.
    pub fn window_time(&self) -> f64 {
        if self.window_cpu_seconds.is_finite() {
            self.window_cpu_seconds
        } else {
            self.window_seconds
        }
    }

    /// Phase times and counts accumulated since `earlier` was taken.
    pub fn since(&self, earlier: &Profile) -> Profile {
        Profile {
            neighbour: self.neighbour - earlier.neighbour,
            symbolic: self.symbolic - earlier.symbolic,
            assembly: self.assembly - earlier.assembly,
            factorisation: self.factorisation - earlier.factorisation,
            solve: self.solve - earlier.solve,
            contact_update: self.contact_update - earlier.contact_update,
            stress: self.stress - earlier.stress,
            rebuilds: self.rebuilds - earlier.rebuilds,
            analyses: self.analyses - earlier.analyses,
            factorisations: self.factorisations - earlier.factorisations,
            held: self.held - earlier.held,
            held_repeat: self.held_repeat - earlier.held_repeat,
            columns: self.columns - earlier.columns,
            columns_repeat: self.columns_repeat - earlier.columns_repeat,
            column_steps: self.column_steps - earlier.column_steps,
            switches: self.switches - earlier.switches,
            switch_steps: self.switch_steps - earlier.switch_steps,
            column_seconds: self.column_seconds - earlier.column_seconds,
            consistency_seconds: self.consistency_seconds - earlier.consistency_seconds,
            factorisation_cpu: self.factorisation_cpu - earlier.factorisation_cpu,
            solve_cpu: self.solve_cpu - earlier.solve_cpu,
            column_cpu: self.column_cpu - earlier.column_cpu,
            consistency_cpu: self.consistency_cpu - earlier.consistency_cpu,
            refine_rounds: self.refine_rounds - earlier.refine_rounds,
            fresh_columns: self.fresh_columns - earlier.fresh_columns,
            error_estimate: self.error_estimate - earlier.error_estimate,
            cap_steps: std::array::from_fn(|k| self.cap_steps[k] - earlier.cap_steps[k]),
            ..*self
        }
    }
}

/// Switches that undo the work a scene can skip, so benchmarks can time the saving.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BenchFlags {
    /// Redo the symbolic analysis at every step, even when the pattern is unchanged.
    pub analyse_every_step: bool,
    /// Give smooth particles tangential stretch bookkeeping (a frictionless law that keeps
    /// the state anyway).
    pub tangential_for_smooth: bool,
    /// Open the timed window of the profile at this strain (0: time the whole run), so
    /// that runs of different sizes can be timed over the same strain window.
    pub time_from: f64,
    /// Time the factorisation, the solves and the consistency pass in CPU seconds of the
    /// thread too (one scheduler read before and after each).
    pub phase_cpu: bool,
    /// Check, changes results only within the decision tolerance: the hold of revision 3
    /// refines on every step, also where the candidates fit in the direct columns (the
    /// crate's tests, and builds with the `experiments` feature).
    #[cfg(any(test, feature = "experiments"))]
    pub refine_always: bool,
}

impl BenchFlags {
    /// The switches [`BenchFlags::with_switches`] knows in this build.
    pub const SWITCHES: &'static [&'static str] = &[
        "phase-cpu",
        #[cfg(any(test, feature = "experiments"))]
        "refine-always",
    ];

    /// Whether the hold of revision 3 refines on every step (always `false` in builds
    /// without the check).
    #[inline]
    pub(crate) fn refines_always(&self) -> bool {
        #[cfg(any(test, feature = "experiments"))]
        return self.refine_always;
        #[cfg(not(any(test, feature = "experiments")))]
        false
    }

    /// Sets the switches named in the comma-separated `list` (one of [`Self::SWITCHES`]
    /// each).
    pub fn with_switches(mut self, list: &str) -> Result<Self, String> {
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match name {
                "phase-cpu" => self.phase_cpu = true,
                #[cfg(any(test, feature = "experiments"))]
                "refine-always" => self.refine_always = true,
                _ => {
                    return Err(format!(
                        "bench-switch: unknown value {name:?}; allowed: {}",
                        Self::SWITCHES.join(", ")
                    ));
                }
            }
        }
        Ok(self)
    }
}

thread_local! {
    /// This thread's scheduler statistics, kept open so that a read costs one pread.
    static SCHEDSTAT: Option<std::fs::File> =
        std::fs::File::open("/proc/thread-self/schedstat").ok();
}

/// CPU seconds of the calling thread (0 where the platform does not report them), read
/// through a file kept open per thread: cheap enough to bracket a phase of one step.
pub(crate) fn phase_cpu_seconds() -> f64 {
    use std::os::unix::fs::FileExt;
    SCHEDSTAT.with(|f| {
        let Some(f) = f else { return 0.0 };
        let mut buf = [0u8; 64];
        let n = f.read_at(&mut buf, 0).unwrap_or(0);
        std::str::from_utf8(&buf[..n])
            .ok()
            .and_then(|s| s.split_whitespace().next())
            .and_then(|t| t.parse::<f64>().ok())
            .map_or(0.0, |ns| ns * 1e-9)
    })
}

#[cfg(test)]
mod tests {
    use super::BenchFlags;
    use crate::{Flow, Model, RunOptions, Scene, run_profiled};

    #[test]
    fn switches_parse_and_unknown_ones_are_named() {
        let f = BenchFlags::default()
            .with_switches("phase-cpu, refine-always")
            .expect("known switches");
        assert!(f.phase_cpu && f.refine_always);
        let f = BenchFlags::default().with_switches(" phase-cpu ").unwrap();
        assert!(f.phase_cpu && !f.refine_always);
        // the experiments that were settled are gone: their names are refused like any
        let e = BenchFlags::default()
            .with_switches("engage-backdate")
            .unwrap_err();
        assert!(
            e.contains("bench-switch") && e.contains("\"engage-backdate\""),
            "{e}"
        );
        assert!(e.contains("allowed: phase-cpu, refine-always"), "{e}");
    }

    #[test]
    fn phase_timing_leaves_results_unchanged() {
        let scene = Scene::new(Model::RatchetCw, Flow::Shear, 0.7, 1, 1, 80, 0.1);
        let opts = RunOptions::default();
        let (plain, _) = run_profiled(&scene, &opts, BenchFlags::default()).expect("run");
        let timed = BenchFlags::default().with_switches("phase-cpu").unwrap();
        let (r, _) = run_profiled(&scene, &opts, timed).expect("run");
        assert_eq!(plain.eta.to_bits(), r.eta.to_bits());
        assert_eq!(plain.lambda.to_bits(), r.lambda.to_bits());
        assert_eq!(plain.steps, r.steps);
    }

    #[test]
    fn the_consistency_pass_counts_are_nested() {
        let scene = Scene::new(Model::RatchetCw, Flow::Shear, 0.7, 1, 1, 80, 0.1);
        let timed = BenchFlags::default().with_switches("phase-cpu").unwrap();
        let (r, p) = run_profiled(&scene, &RunOptions::default(), timed).expect("run");
        // every held contact was a column of its step; repeats are a subset
        assert!(p.columns > 0, "{p:?}");
        assert!(p.held <= p.columns && p.held_repeat <= p.held, "{p:?}");
        assert!(
            p.columns_repeat <= p.columns && p.column_steps <= r.steps,
            "{p:?}"
        );
        assert!(
            p.switch_steps <= r.steps && p.switches >= p.switch_steps,
            "{p:?}"
        );
        // the columns' time is part of the consistency pass's
        assert!(p.column_seconds <= p.consistency_seconds, "{p:?}");
        assert!(p.column_cpu <= p.consistency_cpu + 1e-3, "{p:?}");
    }
}
