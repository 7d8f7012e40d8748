//! The run itself, for `oddflow run` and `oddflow rerun`: signals that stop it at its
//! next step with a checkpoint, the progress bar (or lines off a terminal), its folder's
//! record, and its end as the folder records it.

use crate::interrupt::{Messages, Received, Stopped, spawn_interrupt_handler};
use crate::progress::{ProgressLines, progress_bar};
use crate::run_dir::{Folder, Status};
use crate::setup::runtime;
use oddflow_runner::{BenchFlags, Initial, Profile, RunError, RunOptions, RunResult, Scene};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// What `oddflow run` says on SIGTERM or Ctrl-C.
const RUN_INTERRUPTED: Messages = Messages {
    first: "interrupt: stopping at the next step; a run with --out writes its checkpoint (interrupt again to quit at once)",
    second: "second interrupt: quitting now; `oddflow run --resume DIR` continues from the last checkpoint written",
};

/// Runs `scene` (from `initial` when given) with its outputs in `folder`, on `threads`
/// threads with `flags`, the phase timers on when `profile`.
pub(crate) fn execute(
    scene: &Scene,
    mut folder: Option<&mut Folder>,
    initial: Option<Initial>,
    threads: usize,
    flags: BenchFlags,
    profile: bool,
) -> anyhow::Result<(RunResult, Profile)> {
    let stop = Arc::new(AtomicBool::new(false));
    let rt = runtime()?;
    let _signals = rt.enter();
    let received = spawn_interrupt_handler(stop.clone(), RUN_INTERRUPTED);
    let bar = progress_bar();
    let lines = ProgressLines::new(bar.is_none());
    let progress = |p: oddflow_runner::Progress| {
        if let Some(b) = &bar {
            b.set_position((1000.0 * p.strain / p.total) as u64);
            b.set_message(format!("{:.3}/{}", p.strain, p.total));
        }
        lines.report(&p);
    };
    let opts = RunOptions {
        out_dir: folder.as_deref().map(|f| f.dir.clone()),
        snapshot_strains: folder.as_deref().map(Folder::snapshots).unwrap_or_default(),
        trajectory_every: folder.as_deref().and_then(|f| f.manifest.trajectory_every),
        checkpoint: folder.as_deref().map(Folder::checkpointing),
        stop: Some(&stop),
        progress: Some(&progress),
        threads,
        build: Some(oddflow_orchestrator::BUILD),
        initial,
    };
    if let Some(f) = folder.as_deref_mut() {
        f.record(Status::Running, None)?;
    }
    tracing::info!(model = %scene.model, flow = %scene.flow, phi = scene.phi, rate = scene.rate, seed = scene.seed, particles = scene.particles, "starting run");
    // the switches always apply; the phase timers run only when the profile is asked for
    let result = oddflow_runner::run_with(scene, &opts, flags, profile);
    // a configuration refused by the runner (its cell, its overlaps) is the file's fault
    let result = match (result, &opts.initial) {
        (Err(RunError::InvalidScene(why)), Some(init)) => Err(RunError::InvalidScene(format!(
            "--init {}: {why}",
            init.source
        ))),
        (r, _) => r,
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    ended(folder, result, &received)
}

/// A run's end as its folder records it; an interrupted run ends in a [`Stopped`] that
/// says how to resume it.
fn ended<T>(
    folder: Option<&mut Folder>,
    result: Result<(RunResult, T), RunError>,
    received: &Received,
) -> anyhow::Result<(RunResult, T)> {
    match (result, folder) {
        (Ok(r), Some(f)) => {
            f.record(Status::Finished, Some(r.0.strain))?;
            Ok(r)
        }
        (Ok(r), None) => Ok(r),
        (Err(RunError::Interrupted { strain }), folder) => {
            let (signal, code) = received.exit().unwrap_or(("a signal", 130));
            let kept = match folder {
                Some(f) => {
                    f.record(Status::Interrupted, Some(strain))?;
                    let dir = f.dir.display();
                    format!(
                        "checkpoint, partial timeseries.csv and summary.json (\"partial\": true) written to {dir}; continue with: oddflow run --resume {dir}"
                    )
                }
                None => {
                    "nothing was kept (with --out DIR a run writes a checkpoint to resume from)"
                        .to_owned()
                }
            };
            Err(Stopped {
                code,
                message: format!("interrupted by {signal} at strain {strain:.4}: {kept}"),
            }
            .into())
        }
        (Err(e), folder) => {
            if let Some(f) = folder {
                // the error is what the user needs; a failure to record it is only logged
                if let Err(record) = f.record(Status::Failed, None) {
                    tracing::warn!("{record:#}");
                }
            }
            Err(anyhow::Error::new(e).context("run failed"))
        }
    }
}
