//! Progress reporting of a campaign run: one overall bar and one line per worker (job,
//! strain, ETA) on a terminal, plain `tracing` lines otherwise.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use oddflow_runner::Progress;

use crate::job::label;
use crate::scheduler::{Outcome, Reporter};
use crate::store::ClaimedJob;

fn describe(outcome: &Outcome) -> String {
    match outcome {
        Outcome::Done { wall_seconds } => format!("done in {wall_seconds:.1} s"),
        Outcome::Failed(e) => format!("failed: {e}"),
        Outcome::Retry(e) => format!("will retry: {e}"),
        Outcome::Interrupted(s) => {
            format!("interrupted at strain {s:.3}, checkpoint kept, back to pending")
        }
        Outcome::Lost => "re-queued by another process meanwhile; result dropped".into(),
    }
}

/// Plain log lines through `tracing` (for logs, CI and pipes).
#[derive(Debug, Default)]
pub struct LogReporter;

impl Reporter for LogReporter {
    fn begin(&self, campaign: &str, to_run: u64, done: u64) {
        tracing::info!("campaign {campaign}: {done} of {to_run} jobs to simulate are done");
    }

    fn job_started(&self, _slot: usize, job: &ClaimedJob, resumed: bool) {
        let from = if resumed {
            ", resuming from checkpoint"
        } else {
            ""
        };
        tracing::info!(
            "{} job {} {} started (attempt {}{from})",
            job.worker,
            job.id,
            label(&job.scene),
            job.attempt
        );
    }

    fn job_progress(&self, _slot: usize, _progress: &Progress) {}

    fn job_finished(&self, _slot: usize, job: &ClaimedJob, outcome: &Outcome) {
        let text = describe(outcome);
        match outcome {
            Outcome::Failed(_) | Outcome::Lost => {
                tracing::warn!("job {} {}: {text}", job.id, label(&job.scene))
            }
            _ => tracing::info!("job {} {}: {text}", job.id, label(&job.scene)),
        }
    }

    fn end(&self) {}
}

/// Bars on a terminal: one for the campaign, one per worker slot.
pub struct BarsReporter {
    multi: MultiProgress,
    overall: ProgressBar,
    workers: Vec<WorkerLine>,
}

struct WorkerLine {
    bar: ProgressBar,
    /// Label of the current job.
    label: Mutex<String>,
    /// Set at a job's start: the first progress report (which may be far along when the job
    /// resumed from a checkpoint) restarts the ETA estimate.
    fresh: AtomicBool,
}

/// Position units per unit strain on the worker bars.
const TICKS_PER_STRAIN: f64 = 1000.0;

impl BarsReporter {
    /// Bars drawn by `multi` (to stderr), one line per worker.
    pub fn new(multi: MultiProgress, workers: usize) -> BarsReporter {
        multi.set_draw_target(ProgressDrawTarget::stderr());
        let overall = multi.add(ProgressBar::new(0));
        overall.set_style(
            ProgressStyle::with_template("{prefix:.bold} [{elapsed_precise}] {bar:40.green/white} {pos}/{len} jobs, ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let worker_style =
            ProgressStyle::with_template("  {prefix} {bar:20.cyan/blue} {msg} ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar());
        let workers = (0..workers)
            .map(|i| {
                let bar = multi.add(ProgressBar::new(1));
                bar.set_style(worker_style.clone());
                bar.set_prefix(format!("w{i}"));
                bar.set_message("idle");
                WorkerLine {
                    bar,
                    label: Mutex::new(String::new()),
                    fresh: AtomicBool::new(false),
                }
            })
            .collect();
        overall.enable_steady_tick(Duration::from_millis(500));
        BarsReporter {
            multi,
            overall,
            workers,
        }
    }
}

impl Reporter for BarsReporter {
    fn begin(&self, campaign: &str, to_run: u64, done: u64) {
        self.overall.set_prefix(campaign.to_owned());
        self.overall.set_length(to_run);
        self.overall.set_position(done);
        self.overall.reset_eta();
    }

    fn job_started(&self, slot: usize, job: &ClaimedJob, resumed: bool) {
        let Some(line) = self.workers.get(slot) else {
            return;
        };
        let from = if resumed { " (resumed)" } else { "" };
        let text = format!("{}{from}", label(&job.scene));
        line.bar
            .set_length((job.scene.strain * TICKS_PER_STRAIN) as u64);
        line.bar.set_position(0);
        line.bar.reset_eta();
        line.bar.set_message(text.clone());
        if let Ok(mut l) = line.label.lock() {
            *l = text;
        }
        line.fresh.store(true, Ordering::Relaxed);
    }

    fn job_progress(&self, slot: usize, progress: &Progress) {
        let Some(line) = self.workers.get(slot) else {
            return;
        };
        line.bar
            .set_position((progress.strain * TICKS_PER_STRAIN) as u64);
        if line.fresh.swap(false, Ordering::Relaxed) {
            line.bar.reset_eta();
        }
        let text = line.label.lock().map(|l| l.clone()).unwrap_or_default();
        line.bar.set_message(format!(
            "{text} strain {:.2}/{:.2}",
            progress.strain, progress.total
        ));
    }

    fn job_finished(&self, slot: usize, job: &ClaimedJob, outcome: &Outcome) {
        if matches!(outcome, Outcome::Done { .. } | Outcome::Failed(_)) {
            self.overall.inc(1);
        }
        if !matches!(outcome, Outcome::Done { .. }) {
            self.multi.suspend(|| {
                eprintln!(
                    "job {} {}: {}",
                    job.id,
                    label(&job.scene),
                    describe(outcome)
                )
            });
        }
        if let Some(line) = self.workers.get(slot) {
            line.bar.set_message("idle");
            line.bar.set_position(0);
        }
    }

    fn end(&self) {
        for line in &self.workers {
            line.bar.finish_and_clear();
        }
        self.overall.finish();
    }
}
