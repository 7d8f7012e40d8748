//! A run in its own process (`oddflow run --json --profile`), so that its peak memory
//! and its threads are its own: the profile of its timed window and its peak resident
//! memory.

use oddflow_runner::{Model, Profile};

/// One child run of the shear scene at φ = 0.7, seed 1.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChildRun {
    pub(crate) model: Model,
    pub(crate) n: usize,
    /// Start of the timed window (strain).
    pub(crate) from: f64,
    /// End of the run (strain).
    pub(crate) strain: f64,
    pub(crate) threads: usize,
}

impl ChildRun {
    /// Runs it with the current executable: its profile and its peak memory in MiB.
    pub(crate) fn run(&self) -> anyhow::Result<(Profile, f64)> {
        let exe = std::env::current_exe()?;
        let output = std::process::Command::new(exe)
            .args([
                "run",
                "--model",
                self.model.name(),
                "--flow",
                "shear",
                "--phi",
                "0.7",
                "--rate",
                "+1",
                "--seed",
                "1",
            ])
            .args([
                "--particles",
                &self.n.to_string(),
                "--strain",
                &self.strain.to_string(),
                "--time-from",
                &self.from.to_string(),
                "--threads",
                &self.threads.to_string(),
                "--json",
                "--profile",
            ])
            .env("ODDFLOW_LOG", "warn")
            .output()?;
        anyhow::ensure!(
            output.status.success(),
            "scaling run N = {} failed: {}",
            self.n,
            String::from_utf8_lossy(&output.stderr)
        );
        let stdout = String::from_utf8(output.stdout)?;
        let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap_or("{}"))?;
        let profile: Profile = serde_json::from_value(v["profile"].clone())?;
        Ok((profile, v["peak_rss_kib"].as_f64().unwrap_or(0.0) / 1024.0))
    }
}
