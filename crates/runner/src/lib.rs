//! The runner: turns a [`Scene`] into a simulation (initial configuration, assembly and
//! sparse solve, time integration, sampling, checkpoints) and returns its [`RunResult`].
//! [`run`] is the one entry point; it knows nothing of tokio, SQL or campaigns.

mod angles;
mod cell;
mod checkpoint;
#[cfg(test)]
mod control_tests;
mod describe;
mod engine;
#[cfg(test)]
mod order_tests;
mod output;
mod packing;
mod result;
#[cfg(test)]
mod rule_tests;
mod sampling;
mod scene;
pub mod series;
mod simulate;
#[cfg(test)]
mod source_tests;
mod sources;
#[cfg(test)]
mod tests;
mod timing;
pub mod trajectory;

pub use angles::{ANGLE_BINS, ContactsByAngle};
pub use checkpoint::{CheckpointInfo, read_checkpoint};
pub use describe::{ANGLE_UNITS, CONTACT_UNITS, SERIES_UNITS, SUMMARY_UNITS};
pub use output::write_atomic;
pub use packing::{LARGE_RADIUS, PACKING_TOLERANCE, cell_area, radii, species};
pub use result::{EngagementSummary, ObservableSteady, Progress, RunError, RunResult, SteadyState};
pub use scene::{
    CUSTOM, ENGAGEMENT_FROM, ERROR_TOLERANCE, Events, Flow, Given, Integrator, MU_MAX, Model,
    NUMERICS_REVISION, Numerics, PARTICLES_MIN, PHI_MAX, PRESETS, Preset, Relaxation, Rule,
    STRESS_TOLERANCE, Scene, StepControl, default_stiffness,
};
pub use series::{TimeSeries, Window};
pub use simulate::CONTACT_COLUMNS;
pub use sources::{MeanSpin, SOURCE_COLUMNS, SourcePart, StressBySource};

use cell::Cell;
pub use engine::{BenchFlags, Profile};
use oddflow_boundary::{KraynikReinelt, LeesEdwards};
use oddflow_contact::{Coulomb, FrictionLaw, Frictionless, InfinitelyFrictional, Ratchet};
use simulate::simulate;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Where and how often a run writes its full state so that it can resume.
#[derive(Clone, Debug)]
pub struct Checkpointing {
    /// File of the checkpoint (written atomically: temp file, fsync, rename).
    pub path: PathBuf,
    /// Strain between two checkpoints.
    pub every: f64,
}

/// Optional side outputs and controls of a run.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Directory for the time series and snapshots; `None` writes nothing.
    pub out_dir: Option<PathBuf>,
    /// Strains at which snapshots are written (to `out_dir`).
    pub snapshot_strains: Vec<f64>,
    /// Strain Δγ between two frames of the trajectory (`trajectory.xyz` and
    /// `contacts.dump` in `out_dir`, [`trajectory`]); `None` writes none.
    pub trajectory_every: Option<f64>,
    /// Checkpointing; when the file exists and belongs to the same scene, the run resumes
    /// from it, and the result is bit-identical to an uninterrupted run.
    pub checkpoint: Option<Checkpointing>,
    /// Set to `true` to stop at the next step (a checkpoint is written first when asked for).
    pub stop: Option<&'a AtomicBool>,
    /// Called every few steps with the strain reached.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    /// Threads of one run (0 or 1: sequential). With more, the numeric factorisation runs
    /// over the elimination tree on a rayon pool of that size.
    /// Results are bit-identical for every thread count: each sum keeps its order (test
    /// `results_are_bit_identical_for_a_thread_count`).
    pub threads: usize,
    /// The build writing the outputs (`oddflow --version`), recorded in summary.json.
    pub build: Option<&'a str>,
    /// A configuration to start from instead of the seed's packing ([`Initial`]); a
    /// checkpoint to resume from still comes first.
    pub initial: Option<Initial>,
}

/// A configuration to start a run from (`oddflow run --init FILE`): positions in the
/// order of [`radii`]`(N)`, and the cell, whose basis must be one the flow's boundary
/// takes (the Lees–Edwards cell at some shift, the Kraynik–Reinelt cell at some phase).
/// The contact history (tangential stretches, stuck teeth) and the step control's memory
/// are not in a configuration: a run started from the frame of another run at strain γ
/// has the stress of that frame to rounding, then parts from the run's own continuation
/// at the level of the integration error.
#[derive(Clone, Debug)]
pub struct Initial {
    /// Particle centres, in the frame of the cell's centre.
    pub positions: Vec<[f64; 2]>,
    /// The cell vectors a1 and a2.
    pub basis: [[f64; 2]; 2],
    /// Where the configuration came from, recorded in summary.json as `init`.
    pub source: String,
}

/// Runs one scene to its total strain.
pub fn run(scene: &Scene, opts: &RunOptions<'_>) -> Result<RunResult, RunError> {
    run_with(scene, opts, BenchFlags::default(), false).map(|(r, _)| r)
}

/// Runs one scene and also returns the time spent in each phase; `flags` can undo the
/// savings a scene makes, for benchmarks.
pub fn run_profiled(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
) -> Result<(RunResult, Profile), RunError> {
    run_with(scene, opts, flags, true)
}

/// A run with `flags` and the phase timers on (`timed`) or off; the counts are kept
/// either way.
pub fn run_with(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
    timed: bool,
) -> Result<(RunResult, Profile), RunError> {
    scene.validate().map_err(RunError::InvalidScene)?;
    let go = || match scene.flow {
        Flow::Shear => with_friction::<LeesEdwards>(scene, opts, flags, timed),
        Flow::Extension => with_friction::<KraynikReinelt>(scene, opts, flags, timed),
    };
    if opts.threads <= 1 {
        return go();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| RunError::InvalidScene(format!("threads = {}: {e}", opts.threads)))?;
    pool.install(go)
}

/// A frictionless law that still keeps tangential state (benchmarks only).
#[derive(Clone, Copy, Debug, Default)]
struct FrictionlessTracked;

impl FrictionLaw for FrictionlessTracked {
    const TANGENTIAL: bool = true;
    const SWITCHING: bool = true;
    fn sticks_on(_: f64, _: bool) -> bool {
        false
    }
}

fn with_friction<B: Cell>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
    timed: bool,
) -> Result<(RunResult, Profile), RunError> {
    match scene.model {
        Model::Smooth if flags.tangential_for_smooth => {
            simulate::<B, FrictionlessTracked>(scene, opts, flags, timed)
        }
        Model::Smooth => simulate::<B, Frictionless>(scene, opts, flags, timed),
        Model::Gear => simulate::<B, InfinitelyFrictional>(scene, opts, flags, timed),
        Model::RatchetCw => simulate::<B, Ratchet<true>>(scene, opts, flags, timed),
        Model::RatchetCcw => simulate::<B, Ratchet<false>>(scene, opts, flags, timed),
        Model::Coulomb => simulate::<B, Coulomb>(scene, opts, flags, timed),
    }
}
