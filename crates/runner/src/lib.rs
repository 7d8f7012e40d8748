//! The runner: turns a [`Scene`] into a simulation (initial configuration, assembly and
//! sparse solve, time integration, sampling, checkpoints) and returns its [`RunResult`].
//! `run` is the one entry point; it knows nothing of tokio, SQL or campaigns.

mod result;
mod scene;

pub use result::{Progress, RunError, RunResult};
pub use scene::{Flow, Integrator, Model, Numerics, Scene, default_stiffness, PARTICLES_MIN, PHI_MAX};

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
    /// Checkpointing; when the file exists and belongs to the same scene, the run resumes
    /// from it, and the result is bit-identical to an uninterrupted run.
    pub checkpoint: Option<Checkpointing>,
    /// Set to `true` to stop at the next step (a checkpoint is written first when asked for).
    pub stop: Option<&'a AtomicBool>,
    /// Called every few steps with the strain reached.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
}

/// Runs one scene to its total strain.
pub fn run(scene: &Scene, opts: &RunOptions<'_>) -> Result<RunResult, RunError> {
    scene.validate().map_err(RunError::InvalidScene)?;
    let _ = opts;
    Err(RunError::InvalidScene("engine not built yet".into()))
}
