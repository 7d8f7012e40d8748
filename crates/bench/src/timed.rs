//! A run in this process with its profile and its η(γ) series, and the rates the tables
//! print (CPU seconds and steps per unit strain).

use anyhow::Context;
use oddflow_runner::{BenchFlags, Profile, RunOptions, RunResult, Scene, run_profiled};
use std::path::Path;

/// One profiled run.
pub(crate) struct Timed {
    pub(crate) result: RunResult,
    pub(crate) profile: Profile,
    /// (strain, η) of every sample.
    pub(crate) series: Vec<(f64, f64)>,
}

impl Timed {
    /// CPU seconds of the time loop (packing excluded) per unit strain; wall seconds where
    /// the platform reports no CPU time.
    pub(crate) fn seconds_per_strain(&self) -> f64 {
        self.profile.window_time() / self.result.strain
    }

    pub(crate) fn steps_per_strain(&self) -> f64 {
        self.result.steps as f64 / self.result.strain
    }
}

/// Runs `scene` with `flags`, its output in `dir` (emptied first).
pub(crate) fn timed(scene: &Scene, flags: BenchFlags, dir: &Path) -> anyhow::Result<Timed> {
    let _ = std::fs::remove_dir_all(dir);
    let opts = RunOptions {
        out_dir: Some(dir.to_path_buf()),
        ..Default::default()
    };
    let (result, profile) =
        run_profiled(scene, &opts, flags).with_context(|| format!("bench scene {scene:?}"))?;
    let csv = std::fs::read_to_string(dir.join("timeseries.csv"))?;
    Ok(Timed {
        result,
        profile,
        series: eta_series(&csv),
    })
}

/// (strain, η) from a timeseries.csv: its `strain` and `eta` columns (empty without them).
fn eta_series(csv: &str) -> Vec<(f64, f64)> {
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let Ok(header) = reader.headers().cloned() else {
        return Vec::new();
    };
    let col = |name: &str| header.iter().position(|h| h == name);
    let (Some(cs), Some(ce)) = (col("strain"), col("eta")) else {
        return Vec::new();
    };
    reader
        .records()
        .filter_map(|r| {
            let r = r.ok()?;
            Some((r.get(cs)?.parse().ok()?, r.get(ce)?.parse().ok()?))
        })
        .collect()
}
