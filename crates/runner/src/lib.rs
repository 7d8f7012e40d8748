//! The runner: turns a [`Scene`] into a simulation (initial configuration, assembly and
//! sparse solve, time integration, sampling, checkpoints) and returns its [`RunResult`].
//! [`run`] is the one entry point; it knows nothing of tokio, SQL or campaigns.

mod engine;
mod output;
mod packing;
mod result;
#[cfg(test)]
mod rule_tests;
mod sampling;
mod scene;
#[cfg(test)]
mod tests;

pub use output::write_atomic;
pub use packing::{LARGE_RADIUS, PACKING_TOLERANCE, cell_area, radii, species};
pub use result::{EngagementSummary, Progress, RunError, RunResult};
pub use scene::{
    Events, Flow, Integrator, MU_MAX, Model, NUMERICS_REVISION, Numerics, PARTICLES_MIN, PHI_MAX,
    Rule, Scene, default_stiffness,
};

pub use engine::{BenchFlags, Profile};
use engine::{Engine, OVERLAP_BOUND, State};
use oddflow_boundary::{Boundary, KR_HENCKY_PERIOD, KraynikReinelt, LeesEdwards, wrap};
use oddflow_contact::{Coulomb, FrictionLaw, Frictionless, InfinitelyFrictional, Ratchet};
use oddflow_geometry::Mat2Ext;
use oddflow_geometry::{Mat2, Vec2};
use oddflow_rheology::FlowBasis;
use sampling::Sampler;
use serde::{Serialize, de::DeserializeOwned};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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
    /// Threads of one run (0 or 1: sequential). With more, the numeric factorisation runs
    /// over the elimination tree on a rayon pool of that size.
    /// Results are bit-identical for every thread count: each sum keeps its order (test
    /// `results_are_bit_identical_for_a_thread_count`).
    pub threads: usize,
}

/// Runs one scene to its total strain.
pub fn run(scene: &Scene, opts: &RunOptions<'_>) -> Result<RunResult, RunError> {
    run_profiled(scene, opts, BenchFlags::default()).map(|(r, _)| r)
}

/// Runs one scene and also returns the time spent in each phase; `flags` can undo the
/// savings a scene makes, for benchmarks.
pub fn run_profiled(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
) -> Result<(RunResult, Profile), RunError> {
    scene.validate().map_err(RunError::InvalidScene)?;
    let go = || match scene.flow {
        Flow::Shear => with_friction::<LeesEdwards>(scene, opts, flags),
        Flow::Extension => with_friction::<KraynikReinelt>(scene, opts, flags),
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
    fn sticks(_: f64, _: bool) -> bool {
        false
    }
}

fn with_friction<B: Cell>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
) -> Result<(RunResult, Profile), RunError> {
    match scene.model {
        Model::Smooth if flags.tangential_for_smooth => {
            simulate::<B, FrictionlessTracked>(scene, opts, flags)
        }
        Model::Smooth => simulate::<B, Frictionless>(scene, opts, flags),
        Model::Gear => simulate::<B, InfinitelyFrictional>(scene, opts, flags),
        Model::RatchetCw => simulate::<B, Ratchet<true>>(scene, opts, flags),
        Model::RatchetCcw => simulate::<B, Ratchet<false>>(scene, opts, flags),
        Model::Coulomb => simulate::<B, Coulomb>(scene, opts, flags),
    }
}

/// A boundary the runner can build, mirror and checkpoint.
trait Cell: Boundary + Serialize + DeserializeOwned {
    fn build(side: f64, rate: f64, mirrored: bool) -> Self;
    /// Mirror of a position for `init_mirror` (x → −x in shear, y → −y in extension).
    fn mirror(x: Vec2) -> Vec2;
    /// Smallest height of the cell over its deformation cycle, relative to its side.
    fn min_height_ratio() -> f64;
    fn basis_of(&self) -> Mat2 {
        self.basis()
    }
}

impl Cell for LeesEdwards {
    fn build(side: f64, rate: f64, _: bool) -> Self {
        LeesEdwards::new(side, side, rate)
    }
    fn mirror(x: Vec2) -> Vec2 {
        Vec2::new(-x.x, x.y)
    }
    fn min_height_ratio() -> f64 {
        1.0 / (1.0f64 + 0.25).sqrt()
    }
}

impl Cell for KraynikReinelt {
    fn build(side: f64, rate: f64, mirrored: bool) -> Self {
        KraynikReinelt::new(side, rate, mirrored)
    }
    fn mirror(x: Vec2) -> Vec2 {
        Vec2::new(x.x, -x.y)
    }
    fn min_height_ratio() -> f64 {
        let cell = KraynikReinelt::new(1.0, 1.0, false);
        (0..=200)
            .map(|k| {
                let h = cell
                    .stretch(KR_HENCKY_PERIOD * k as f64 / 200.0)
                    .compose(cell.reference);
                let area = h.det().abs();
                (area / h.col0().norm()).min(area / h.col1().norm())
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[derive(Serialize, serde::Deserialize)]
struct Checkpoint<B> {
    scene: Scene,
    state: State<B>,
}

fn initial_state<B: Cell>(scene: &Scene, radii: &[f64], side: f64) -> Result<State<B>, RunError> {
    let cell0 = B::build(side, scene.rate_sign(), false);
    let h = cell0.basis();
    let mut x = packing::pack(h, radii, scene.phi, scene.seed).map_err(RunError::Packing)?;
    let cell = if scene.init_mirror {
        // exact negation of one coordinate; the engine wraps both runs the same way
        for p in x.iter_mut() {
            *p = B::mirror(*p);
        }
        B::build(side, scene.rate_sign(), true)
    } else {
        cell0
    };
    let every = scene.numerics.sample_every;
    Ok(State {
        cell,
        positions: x,
        pairs: Vec::new(),
        contacts: Vec::new(),
        strain: 0.0,
        steps: 0,
        drift: Vec::new(),
        affine_since: 0.0,
        last_speed: 1.0,
        sampler: Sampler::new(every, scene.average_from),
        next_checkpoint: 0.0,
        next_snapshot: 0,
        engagement: engine::Engagement::default(),
    })
}

fn load_checkpoint<B: Cell>(scene: &Scene, opts: &RunOptions<'_>) -> Option<State<B>> {
    let ck = opts.checkpoint.as_ref()?;
    let bytes = std::fs::read(&ck.path).ok()?;
    let parsed: Checkpoint<B> = match serde_json::from_slice(&bytes) {
        Ok(p) => p,
        Err(e) => {
            // e.g. written by an oddflow whose vectors were stored as {x, y}, not [x, y]
            tracing::warn!(path = %ck.path.display(), "checkpoint does not parse ({e}); starting afresh");
            return None;
        }
    };
    if parsed.scene != *scene {
        tracing::warn!(path = %ck.path.display(), "checkpoint belongs to another scene; starting afresh");
        return None;
    }
    tracing::info!(strain = parsed.state.strain, "resuming from checkpoint");
    Some(parsed.state)
}

fn save_checkpoint<B: Cell>(
    scene: &Scene,
    state: &State<B>,
    opts: &RunOptions<'_>,
) -> Result<(), RunError> {
    if let Some(ck) = &opts.checkpoint {
        let bytes = serde_json::to_vec(&Checkpoint {
            scene: scene.clone(),
            state: state.clone(),
        })
        .map_err(|e| RunError::Io(std::io::Error::other(e)))?;
        write_atomic(&ck.path, &bytes)?;
    }
    Ok(())
}

fn simulate<B: Cell, F: FrictionLaw>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
) -> Result<(RunResult, Profile), RunError> {
    let start = Instant::now();
    let radii = packing::radii(scene.particles);
    let area = packing::cell_area(&radii, scene.phi);
    let side = area.sqrt();
    check_cell_size::<B>(scene, side)?;
    let state = match load_checkpoint::<B>(scene, opts) {
        Some(s) => s,
        None => initial_state::<B>(scene, &radii, side)?,
    };
    let packing_seconds = start.elapsed().as_secs_f64();
    let cpu_after_packing = engine::thread_cpu_seconds();
    let diverged = |strain: f64, reason: String| RunError::Diverged { strain, reason };
    let mut engine = Engine::<B, F>::with_threads(scene, radii, area, state, opts.threads)
        .map_err(|r| diverged(0.0, r))?;
    engine.flags = flags;
    let every = opts.checkpoint.as_ref().map(|c| c.every);
    let total = scene.strain;
    // (strain, wall seconds, CPU seconds, steps, phase profile) when the timed window opened
    let mut mark: Option<(f64, f64, Option<f64>, u64, Profile)> = None;
    while engine.st.strain < total - 1e-12 {
        if mark.is_none() && flags.time_from > 0.0 && engine.st.strain >= flags.time_from - 1e-12 {
            mark = Some((
                engine.st.strain,
                start.elapsed().as_secs_f64(),
                engine::thread_cpu_seconds(),
                engine.st.steps,
                engine.profile(),
            ));
        }
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            save_checkpoint(scene, &engine.st, opts)?;
            return Err(RunError::Interrupted {
                strain: engine.st.strain,
            });
        }
        if let Some(every) = every {
            if engine.st.strain >= engine.st.next_checkpoint - 1e-12 {
                while engine.st.next_checkpoint <= engine.st.strain + 1e-12 {
                    engine.st.next_checkpoint += every;
                }
                if engine.st.steps > 0 {
                    save_checkpoint(scene, &engine.st, opts)?;
                }
            }
        }
        write_due_snapshots(&mut engine, opts)?;
        let strain = engine.st.strain;
        let dt = engine
            .step(total - strain)
            .map_err(|r| diverged(strain, r))?;
        engine.st.sampler.set_last_dt(dt);
        if engine.st.steps % 32 == 0 {
            let overlap = engine.max_overlap();
            if overlap > OVERLAP_BOUND {
                return Err(diverged(
                    engine.st.strain,
                    format!("overlap {overlap:.3} beyond the bound {OVERLAP_BOUND}"),
                ));
            }
            if let Some(p) = opts.progress {
                p(Progress {
                    strain: engine.st.strain,
                    total,
                    steps: engine.st.steps,
                });
            }
        }
    }
    write_due_snapshots(&mut engine, opts)?;
    let basis = if B::SHEAR {
        FlowBasis::shear()
    } else {
        FlowBasis::extension()
    };
    let (mut result, short) =
        engine
            .st
            .sampler
            .summarise(&basis, scene.rate_sign(), B::SHEAR, total);
    if short {
        tracing::warn!(
            strain = total,
            average_from = scene.average_from,
            "run shorter than the averaging start: averaging from strain 0"
        );
    }
    if F::TANGENTIAL {
        result.engagement = Some(
            engine
                .st
                .engagement
                .summary(scene.particles, total - scene.average_from.min(total)),
        );
    }
    let (kn, kt) = scene.stiffness();
    result.kn = kn;
    result.kt = kt;
    result.steps = engine.st.steps;
    result.wall_seconds = start.elapsed().as_secs_f64();
    let cpu_now = engine::thread_cpu_seconds();
    let cpu_since = |then: Option<f64>| match (cpu_now, then) {
        (Some(a), Some(b)) => a - b,
        _ => f64::NAN,
    };
    let profile = match mark {
        Some((strain, wall, cpu, steps, at)) => Profile {
            window_cpu_seconds: cpu_since(cpu),
            packing: packing_seconds,
            window_from: strain,
            window_seconds: result.wall_seconds - wall,
            window_steps: engine.st.steps - steps,
            ..engine.profile().since(&at)
        },
        None => Profile {
            window_cpu_seconds: cpu_since(cpu_after_packing),
            packing: packing_seconds,
            window_seconds: result.wall_seconds - packing_seconds,
            window_steps: engine.st.steps,
            ..engine.profile()
        },
    };
    tracing::debug!(?profile, "phase profile");
    if !result.eta.is_finite() {
        return Err(diverged(total, "no finite stress sample".into()));
    }
    if let Some(dir) = &opts.out_dir {
        let csv = engine.st.sampler.csv(&basis, scene.rate_sign(), B::SHEAR);
        write_atomic(&dir.join("timeseries.csv"), csv.as_bytes())?;
        let json = serde_json::to_string_pretty(&result)
            .map_err(|e| RunError::Io(std::io::Error::other(e)))?;
        write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    }
    Ok((result, profile))
}

fn check_cell_size<B: Cell>(scene: &Scene, side: f64) -> Result<(), RunError> {
    let reach = 2.0 * LARGE_RADIUS * (1.0 + 0.5 * scene.numerics.h_max) + scene.numerics.skin;
    let min_height = side * B::min_height_ratio();
    if min_height < 2.0 * reach {
        let radii = packing::radii(scene.particles);
        let per_particle = packing::cell_area(&radii, scene.phi) / scene.particles as f64;
        let need = ((2.0 * reach / B::min_height_ratio()).powi(2) / per_particle).ceil() as usize;
        return Err(RunError::InvalidScene(format!(
            "particles = {}: too few for the {} cell at phi = {} (its smallest height {:.2} must exceed twice the interaction reach {:.2}); need at least {need}",
            scene.particles, scene.flow, scene.phi, min_height, reach
        )));
    }
    Ok(())
}

fn write_due_snapshots<B: Cell, F: FrictionLaw>(
    engine: &mut Engine<B, F>,
    opts: &RunOptions<'_>,
) -> Result<(), RunError> {
    let Some(dir) = &opts.out_dir else {
        return Ok(());
    };
    while let Some(&at) = opts.snapshot_strains.get(engine.st.next_snapshot) {
        if engine.st.strain < at - 1e-12 && engine.st.strain < engine.scene.strain - 1e-12 {
            break;
        }
        let h = engine.st.cell.basis_of();
        let hinv = h.inv();
        let particles: Vec<output::SnapshotParticle> = (0..engine.radii.len())
            .map(|p| {
                let x = wrap(h, hinv, engine.st.positions[p]);
                let (u, w) = engine.velocity(p);
                output::SnapshotParticle {
                    x: x.x,
                    y: x.y,
                    radius: engine.radii[p],
                    vx: u.x,
                    vy: u.y,
                    spin: w,
                }
            })
            .collect();
        let lattice = [[h.m11, h.m21], [h.m12, h.m22]];
        let name = format!("snapshot_{at:09.4}");
        write_atomic(
            &dir.join(format!("{name}.xyz")),
            output::xyz(&particles, lattice, engine.st.strain).as_bytes(),
        )?;
        write_atomic(
            &dir.join(format!("{name}_contacts.csv")),
            output::contacts_csv(&engine.contact_list()).as_bytes(),
        )?;
        engine.st.next_snapshot += 1;
    }
    Ok(())
}
