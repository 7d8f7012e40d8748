//! Which engine runs a scene: the real one (`oddflow_runner::run`) or, for the
//! orchestrator's own tests, a fake that sleeps, checkpoints, honours the stop flag and
//! returns a deterministic result made from the scene's hash. The fake is selected only by
//! the hidden environment variable `ODDFLOW_FAKE_ENGINE=1` (per-job time in milliseconds
//! from `ODDFLOW_FAKE_ENGINE_MS`, default 200); its scenes with seed
//! [`FAKE_FAILING_SEED`] fail on purpose, and those with seed [`FAKE_UNSTEADY_SEED`] end
//! without a steady state.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Duration;

use oddflow_runner::series::SERIES_COLUMNS;
use oddflow_runner::{
    MeanSpin, Progress, RunError, RunOptions, RunResult, Scene, SourcePart, SteadyState,
    StressBySource, TimeSeries,
};

use crate::hash::{canonical_json, fnv1a64};

/// Seed whose scenes the fake engine fails with `RunError::Diverged`.
pub const FAKE_FAILING_SEED: u64 = 666;

/// Seed whose scenes the fake engine returns as not steady.
pub const FAKE_UNSTEADY_SEED: u64 = 667;

/// The engine used for every job of a campaign run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// `oddflow_runner::run`.
    Real,
    /// Test stand-in; `job_millis` per job.
    Fake {
        /// Wall time of one uninterrupted fake job, in milliseconds.
        job_millis: u64,
    },
}

impl Engine {
    /// The real engine, unless `ODDFLOW_FAKE_ENGINE=1` asks for the fake.
    pub fn from_env() -> Engine {
        if std::env::var("ODDFLOW_FAKE_ENGINE").is_ok_and(|v| v == "1") {
            let job_millis = std::env::var("ODDFLOW_FAKE_ENGINE_MS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(200);
            Engine::Fake { job_millis }
        } else {
            Engine::Real
        }
    }

    /// Runs one scene.
    pub fn run(self, scene: &Scene, opts: &RunOptions<'_>) -> Result<RunResult, RunError> {
        match self {
            Engine::Real => oddflow_runner::run(scene, opts),
            Engine::Fake { job_millis } => fake_run(scene, opts, job_millis),
        }
    }
}

/// Number of slices a fake job is cut into (progress, checkpoint and stop granularity).
const FAKE_SLICES: u32 = 20;

fn fake_run(scene: &Scene, opts: &RunOptions<'_>, job_millis: u64) -> Result<RunResult, RunError> {
    scene.validate().map_err(RunError::InvalidScene)?;
    let slice = Duration::from_millis(job_millis) / FAKE_SLICES;
    let dstrain = scene.strain / f64::from(FAKE_SLICES);
    let checkpoint = opts.checkpoint.as_ref();
    let mut done = match checkpoint {
        Some(c) => read_fake_checkpoint(&c.path)?,
        None => 0,
    };
    let mut last_checkpoint = f64::from(done) * dstrain;
    while done < FAKE_SLICES {
        let strain = f64::from(done) * dstrain;
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            if let Some(c) = checkpoint {
                write_fake_checkpoint(&c.path, done)?;
            }
            return Err(RunError::Interrupted { strain });
        }
        if scene.seed == FAKE_FAILING_SEED && done == FAKE_SLICES / 2 {
            return Err(RunError::Diverged {
                strain,
                reason: "fake engine: failing seed".into(),
            });
        }
        std::thread::sleep(slice);
        done += 1;
        let strain = f64::from(done) * dstrain;
        if let Some(c) =
            checkpoint.filter(|c| strain - last_checkpoint >= c.every && done < FAKE_SLICES)
        {
            write_fake_checkpoint(&c.path, done)?;
            last_checkpoint = strain;
        }
        if let Some(p) = opts.progress {
            p(Progress {
                strain,
                total: scene.strain,
                steps: u64::from(done),
                eta: None,
            });
        }
    }
    Ok(fake_result(scene))
}

fn read_fake_checkpoint(path: &Path) -> Result<u32, RunError> {
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(text.trim().parse().unwrap_or(0).min(FAKE_SLICES)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(0),
        Err(e) => Err(RunError::Io(e)),
    }
}

fn write_fake_checkpoint(path: &Path, slices: u32) -> Result<(), RunError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, slices.to_string())?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// A deterministic result from the scene's hash: numbers in plausible ranges, different
/// for every scene, identical for the same scene.
pub fn fake_result(scene: &Scene) -> RunResult {
    let h = fnv1a64(canonical_json(scene).unwrap_or_default().as_bytes());
    let u = |k: u32| ((h.rotate_left(8 * k) & 0xffff) as f64) / 65536.0;
    let sign = scene.rate_sign();
    let eta = 1.0 + 20.0 * scene.phi + u(0);
    let lambda = 0.5 * (u(1) - 0.5) * sign;
    let shear = scene.flow == oddflow_runner::Flow::Shear;
    RunResult {
        eta,
        eta_se: 0.01 * u(2),
        lambda,
        lambda_se: 0.01 * u(3),
        lambda_over_eta: lambda / eta,
        lambda_over_eta_se: 0.001 * u(4),
        theta: 0.5 * lambda.atan2(eta),
        n1: shear.then_some(2.0 * sign * lambda),
        psi1: shear.then_some(2.0 * sign * lambda),
        p: 5.0 * scene.phi + u(5),
        sxx: -u(6),
        sxy: eta * sign,
        syy: -u(7),
        z: 4.0 * scene.phi + u(0) * 0.1,
        stuck_fraction: if scene.model.frictional() { u(1) } else { 0.0 },
        max_overlap: 0.01,
        max_stretch: 0.01,
        kn: scene.stiffness().0,
        kt: scene.stiffness().1,
        steps: 1000,
        strain: scene.strain,
        average_from: scene.average_from.unwrap_or(0.0),
        samples: 100,
        wall_seconds: 0.0,
        engagement: None,
        fabric_d: 0.0,
        fabric_g: 0.0,
        steady_state: Some(fake_steady(scene)),
        stress_by_source: Some(fake_sources(scene, eta, lambda, u(3))),
        mean_spin: Some(MeanSpin {
            small: 0.1 * lambda,
            large: 0.2 * lambda,
            ..MeanSpin::default()
        }),
        contact_antisymmetric: serde_json::from_value(
            serde_json::json!({"mean": 0.3 * lambda, "se": 0.0}),
        )
        .ok(),
        contacts_by_angle: None,
        series: Some(fake_series(scene, eta, u(2))),
    }
}

/// A split of η and λ by source that sums to them: the imposed term 1, a share `f` of the
/// rest to lubrication, the remainder to contacts (half normal, half tangential for
/// frictional models, which the ratchets split again into engaged and free).
fn fake_sources(scene: &Scene, eta: f64, lambda: f64, f: f64) -> StressBySource {
    let part = |e: f64, l: f64| SourcePart {
        eta: e,
        lambda: l,
        lambda_over_eta: l / eta,
        ..SourcePart::default()
    };
    let (e, l) = (eta - 1.0, lambda);
    let t = if scene.model.frictional() { 0.5 } else { 0.0 };
    let tangential = part(t * (1.0 - f) * e, t * (1.0 - f) * l);
    let half = part(0.5 * tangential.eta, 0.5 * tangential.lambda);
    StressBySource {
        imposed: part(1.0, 0.0),
        lubrication: part(f * e, f * l),
        contact_normal: part((1.0 - t) * (1.0 - f) * e, (1.0 - t) * (1.0 - f) * l),
        contact_tangential: tangential,
        contact_tangential_engaged: scene.model.ratchet().then_some(half),
        contact_tangential_free: scene.model.ratchet().then_some(half),
    }
}

fn fake_steady(scene: &Scene) -> SteadyState {
    let steady = scene.seed != FAKE_UNSTEADY_SEED;
    SteadyState {
        from_strain: scene.average_from.unwrap_or(0.25 * scene.strain),
        window: if scene.average_from.is_some() {
            "average_from"
        } else {
            "detected"
        }
        .into(),
        statistical_inefficiency: 2.0,
        effective_samples: 50.0,
        steady,
        reason: if steady {
            String::new()
        } else {
            "the fake engine's unsteady seed".into()
        },
        ended_by: "strain".into(),
        target_se: scene.target_se,
        eta_relative_se: 0.01,
        observables: Vec::new(),
    }
}

/// One sample per slice: the columns of a real series, values from the scene's hash.
fn fake_series(scene: &Scene, eta: f64, wobble: f64) -> TimeSeries {
    let rows = FAKE_SLICES as usize + 1;
    let columns = SERIES_COLUMNS
        .iter()
        .enumerate()
        .map(|(c, name)| {
            (0..rows)
                .map(|i| {
                    let x = i as f64 / FAKE_SLICES as f64;
                    match *name {
                        "strain" => scene.strain * x,
                        "sxy" => eta * scene.rate_sign() * (1.0 + 0.01 * wobble * x),
                        _ => c as f64 * 0.1 + wobble * x,
                    }
                })
                .collect()
        })
        .collect();
    TimeSeries {
        names: SERIES_COLUMNS.iter().map(|s| (*s).to_owned()).collect(),
        columns,
    }
}
