//! The folder of one run (`oddflow run --out DIR`): besides the outputs it holds
//! `run.json` (the build, the scene, the snapshot strains and how far the run came) and
//! `checkpoint.json` (the runner's checkpoint, written every `--checkpoint-every` strain
//! and when the run is stopped); `oddflow run --resume DIR` continues the run it holds.
//! While a process runs in the folder it holds an exclusive lock on `run.lock` (empty), so
//! that a second `oddflow run --out DIR` or `--resume DIR` is refused before it touches
//! anything; the system drops the lock when the process ends, killed or not.

use anyhow::{Context, bail};
use oddflow_orchestrator::BUILD;
use oddflow_runner::{Checkpointing, Scene};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The folder's record of its run.
pub(crate) const MANIFEST: &str = "run.json";
/// The folder's checkpoint.
pub(crate) const CHECKPOINT: &str = "checkpoint.json";
/// The folder's lock file.
pub(crate) const LOCK: &str = "run.lock";
/// The frame a run given `--init` started from.
pub(crate) const INIT: &str = "init.xyz";
/// Strain between two checkpoints unless `--checkpoint-every` says otherwise.
pub(crate) const CHECKPOINT_EVERY: f64 = 1.0;

/// How far the run of a folder came.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Status {
    /// Started (or killed before it could say more).
    Running,
    /// Stopped by a signal, its checkpoint written.
    Interrupted,
    /// Finished: its summary is complete.
    Finished,
    /// Failed (diverged, or its scene was refused by the runner).
    Failed,
}

/// `run.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Manifest {
    /// The build that last ran in the folder (`oddflow --version`).
    pub(crate) oddflow: String,
    /// Other builds that ran in the folder before it, first first (a run resumed by
    /// another build is not bit for bit an uninterrupted run of either).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) earlier_builds: Vec<String>,
    pub(crate) status: Status,
    /// Strain reached when the run was interrupted or finished.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) strain_reached: Option<f64>,
    /// Strain between two checkpoints.
    pub(crate) checkpoint_every: f64,
    /// The strains of the snapshots asked for (absent: the start and the end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) snapshots: Option<Vec<f64>>,
    /// Strain between two frames of the trajectory (`--trajectory-every`), which a resume
    /// keeps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) trajectory_every: Option<f64>,
    /// Where the run's first configuration came from (`--init FILE --frame K`); the frame
    /// itself is kept in the folder as init.xyz, for a run restarted before its first
    /// checkpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) init: Option<String>,
    /// Benchmark switches of the run (`--bench-switch`), which a resume keeps.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub(crate) bench_switch: String,
    /// The scene; its strain is the end the run goes to.
    pub(crate) scene: Scene,
}

/// Where a run writes: its folder and record, or nothing (no `--out`).
pub(crate) struct Folder {
    pub(crate) dir: PathBuf,
    pub(crate) manifest: Manifest,
    /// The lock on `run.lock`, held as long as the folder is.
    _lock: std::fs::File,
}

/// Takes the folder's lock (creating the folder if need be), or says which flag named a
/// folder another process is running in.
fn lock(dir: &Path, flag: &str) -> anyhow::Result<std::fs::File> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{flag} {}: creating it", dir.display()))?;
    let path = dir.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(false)
        .open(&path)
        .with_context(|| format!("{flag} {}: opening {LOCK}", dir.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => bail!(
            "{flag} {}: another oddflow process is running in this folder (it holds {}); wait for it to end or stop it, then `oddflow run --resume {}`",
            dir.display(),
            path.display(),
            dir.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            bail!("{flag} {}: locking {}: {e}", dir.display(), path.display())
        }
    }
}

impl Folder {
    /// The checkpoint the runner writes and resumes from.
    pub(crate) fn checkpointing(&self) -> Checkpointing {
        Checkpointing {
            path: self.dir.join(CHECKPOINT),
            every: self.manifest.checkpoint_every,
        }
    }

    /// The snapshot strains: those asked for, else the start and the end.
    pub(crate) fn snapshots(&self) -> Vec<f64> {
        (self.manifest.snapshots.clone()).unwrap_or_else(|| vec![0.0, self.manifest.scene.strain])
    }

    /// Keeps the frame a run starts from in the folder (init.xyz) and its source in
    /// run.json.
    pub(crate) fn keep_init(&mut self, frame: &str, source: &str) -> anyhow::Result<()> {
        let path = self.dir.join(INIT);
        oddflow_runner::write_atomic(&path, frame.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        self.manifest.init = Some(source.to_owned());
        Ok(())
    }

    /// The configuration the folder's run started from, when it was given one.
    pub(crate) fn initial(&self) -> anyhow::Result<Option<oddflow_runner::Initial>> {
        let Some(source) = &self.manifest.init else {
            return Ok(None);
        };
        let path = self.dir.join(INIT);
        let frame = crate::init::read_frame(&path, 0)
            .with_context(|| format!("--resume {}", self.dir.display()))?;
        frame.initial(source.clone()).map(Some)
    }

    /// Writes `run.json` with the run's status (atomically).
    pub(crate) fn record(&mut self, status: Status, reached: Option<f64>) -> anyhow::Result<()> {
        self.manifest.status = status;
        self.manifest.strain_reached = reached;
        if self.manifest.oddflow != BUILD {
            let earlier = std::mem::replace(&mut self.manifest.oddflow, BUILD.to_owned());
            if !self.manifest.earlier_builds.contains(&earlier) {
                self.manifest.earlier_builds.push(earlier);
            }
        }
        let path = self.dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(&self.manifest)?;
        oddflow_runner::write_atomic(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))
    }
}

/// The strain between checkpoints of `--checkpoint-every`: a finite number > 0.
pub(crate) fn checkpoint_every(v: f64) -> anyhow::Result<f64> {
    anyhow::ensure!(
        v.is_finite() && v > 0.0,
        "--checkpoint-every = {v}: allowed range is (0, inf) strain"
    );
    Ok(v)
}

/// The folder of a new run in `dir` (checkpoints `every` strain if given, checked by
/// [`checkpoint_every`]), which must not hold a run already (its checkpoint
/// and outputs would be overwritten): one that failed may be started again.
pub(crate) fn fresh(
    dir: &Path,
    scene: &Scene,
    snapshots: Option<Vec<f64>>,
    every: Option<f64>,
    bench_switch: &str,
) -> anyhow::Result<Folder> {
    let lock = lock(dir, "--out")?;
    let held = match read_manifest(dir) {
        Ok(m) => m.status != Status::Failed,
        Err(_) => dir.join(MANIFEST).exists(),
    };
    if held || dir.join(CHECKPOINT).exists() {
        bail!(
            "--out {}: the folder holds a run already ({MANIFEST}, {CHECKPOINT}); continue it with `oddflow run --resume {}`, or give another --out",
            dir.display(),
            dir.display()
        );
    }
    Ok(Folder {
        dir: dir.to_owned(),
        manifest: Manifest {
            oddflow: BUILD.to_owned(),
            earlier_builds: Vec::new(),
            status: Status::Running,
            strain_reached: None,
            checkpoint_every: every.unwrap_or(CHECKPOINT_EVERY),
            snapshots,
            trajectory_every: None,
            init: None,
            bench_switch: bench_switch.to_owned(),
            scene: scene.clone(),
        },
        _lock: lock,
    })
}

fn read_manifest(dir: &Path) -> anyhow::Result<Manifest> {
    let path = dir.join(MANIFEST);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "no run to resume: {} does not exist (`oddflow run --out DIR` writes it)",
            path.display()
        ),
        Err(e) => bail!("reading {}: {e}", path.display()),
    };
    serde_json::from_str(&text).with_context(|| format!("{} does not parse", path.display()))
}

/// The folder of `--resume dir`, to run to `strain` (a number; absent: the scene's own
/// end), with checkpoints `every` strain if given (checked by [`checkpoint_every`]). Refused, with nothing in the folder touched: a folder without `run.json`, a
/// record or checkpoint that does not parse or that belong to different scenes, a strain
/// not beyond the checkpoint's, and a finished run without a new strain. A folder whose
/// run had no checkpoint yet runs it again from strain 0 (the same bits).
pub(crate) fn resume(
    dir: &Path,
    strain: Option<&str>,
    every: Option<f64>,
) -> anyhow::Result<Folder> {
    let flag = |e: anyhow::Error| e.context(format!("--resume {}", dir.display()));
    read_manifest(dir).map_err(flag)?;
    // locked, the record is read again: a process that held the folder has ended
    let lock = lock(dir, "--resume")?;
    let mut manifest = read_manifest(dir).map_err(flag)?;
    if manifest.oddflow != BUILD {
        tracing::warn!(
            "{} was written by oddflow {}; this is oddflow {BUILD}: the continued run may differ from an uninterrupted one in the last bits",
            dir.display(),
            manifest.oddflow
        );
    }
    let reached = reached(dir, &manifest).map_err(flag)?;
    let end = match strain {
        Some(text) => new_end(text, reached)?,
        None if manifest.status == Status::Finished => bail!(
            "--resume {}: the run is finished at strain {}; give --strain S with S beyond its checkpoint's strain {} to continue it",
            dir.display(),
            manifest.strain_reached.unwrap_or(manifest.scene.strain),
            reached
        ),
        None => manifest.scene.strain,
    };
    manifest.scene.strain = end;
    manifest.scene.validate().map_err(anyhow::Error::msg)?;
    if let Some(v) = every {
        manifest.checkpoint_every = v;
    }
    if reached > 0.0 {
        tracing::info!("resuming {} from strain {reached} to {end}", dir.display());
    } else {
        tracing::warn!(
            "{} holds no checkpoint yet: the run starts again from strain 0",
            dir.display()
        );
    }
    Ok(Folder {
        dir: dir.to_owned(),
        manifest,
        _lock: lock,
    })
}

/// The strain the folder's checkpoint reached (0 without one), after reading it whole.
fn reached(dir: &Path, manifest: &Manifest) -> anyhow::Result<f64> {
    let path = dir.join(CHECKPOINT);
    if !path.exists() {
        return Ok(0.0);
    }
    let info = oddflow_runner::read_checkpoint(&path).map_err(|e| {
        anyhow::anyhow!(
            "checkpoint {} {e} (written by oddflow {}, read by {BUILD}); it is left as it is",
            path.display(),
            manifest.oddflow
        )
    })?;
    let mut stored = info.scene.clone();
    stored.strain = manifest.scene.strain;
    anyhow::ensure!(
        stored == manifest.scene,
        "checkpoint {} belongs to another scene than {MANIFEST}",
        path.display()
    );
    Ok(info.strain)
}

/// `--strain` of a resume: a number beyond the strain the checkpoint reached.
fn new_end(text: &str, reached: f64) -> anyhow::Result<f64> {
    let Ok(v) = text.trim().parse::<f64>() else {
        bail!(
            "--strain {text}: with --resume, a number (the new end; an automatic run keeps its target and takes it as its largest strain)"
        );
    };
    anyhow::ensure!(
        v.is_finite() && v > reached,
        "--strain = {v}: allowed range with --resume is ({reached}, 100000], beyond the strain its checkpoint reached"
    );
    Ok(v)
}
