//! The time loop of one scene: set-up (a checkpoint to resume from, or a new packing), the
//! steps with their checkpoints, snapshots and divergence checks, and the summary.

use crate::cell::{Cell, check_cell_size, given_state, initial_state};
use crate::checkpoint::{load_checkpoint, save_checkpoint, save_if_due};
use crate::describe::{series_columns_csv, summary_json};
use crate::engine::{Engine, OVERLAP_BOUND};
use crate::timing::Timing;
use crate::{BenchFlags, Profile, Progress, RunError, RunOptions, RunResult, Scene};
use crate::{output, packing, write_atomic};
use oddflow_boundary::wrap;
use oddflow_contact::FrictionLaw;
use oddflow_geometry::Mat2Ext;
use oddflow_rheology::FlowBasis;
use std::sync::atomic::Ordering;
use std::time::Instant;

pub(crate) fn simulate<B: Cell, F: FrictionLaw>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
    timed: bool,
) -> Result<(RunResult, Profile), RunError> {
    let (mut engine, mut timing) = start::<B, F>(scene, opts, flags, timed)?;
    let diverged = |strain: f64, reason: String| RunError::Diverged { strain, reason };
    let total = scene.strain;
    let basis = flow_basis::<B>();
    let mut target_met = false;
    while engine.st.strain < total - 1e-12 {
        timing.open_if_due(engine.st.strain, engine.st.steps, || engine.profile());
        // before any checkpoint at this strain, so that a resumed run never writes them
        // again (the velocities of the last solve are not in the state)
        write_due_snapshots(&mut engine, opts)?;
        crate::trajectory::write_due(&mut engine, opts)?;
        // a checkpoint is written only where the state alone determines what follows
        let resumable = engine.resumable_here();
        if resumable && opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            save_checkpoint(scene, &engine.st, opts)?;
            write_partial(scene, opts, &engine, &timing)?;
            return Err(RunError::Interrupted {
                strain: engine.st.strain,
            });
        }
        if resumable {
            save_if_due(scene, &mut engine.st, opts)?;
        }
        let strain = engine.st.strain;
        let dt = engine
            .step(total - strain)
            .map_err(|r| diverged(strain, r))?;
        engine.st.sampler.set_last_dt(dt);
        // a run of automatic length stops at the first check its own series passes: a
        // function of the samples alone, so the same on any thread count and after a resume
        if let Some(target) = scene.target_se {
            if crate::series::crosses_check(strain, engine.st.strain)
                && engine
                    .st
                    .sampler
                    .time_series()
                    .target_met(&basis, scene.rate_sign(), target)
            {
                target_met = true;
                break;
            }
        }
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
                    eta: engine.st.sampler.recent_eta(&basis, scene.rate_sign(), 1.0),
                });
            }
        }
    }
    write_due_snapshots(&mut engine, opts)?;
    crate::trajectory::write_due(&mut engine, opts)?;
    summarise(scene, opts, &engine, &timing, target_met)
}

/// The sidecar naming the columns and units of the snapshots' contact lists.
pub const CONTACT_COLUMNS: &str = "snapshot_contacts.columns.csv";

/// Largest overlap −h (in a) an initial configuration may have.
pub const INIT_OVERLAP_MAX: f64 = 0.1;

fn init_source<'a>(opts: &'a RunOptions<'_>) -> Option<&'a str> {
    opts.initial.as_ref().map(|i| i.source.as_str())
}

/// The engine at the run's start (a checkpoint to resume from, a given configuration, or
/// the seed's packing) and the timing that starts after the packing; a given
/// configuration whose particles overlap by more than [`INIT_OVERLAP_MAX`] is refused.
fn start<B: Cell, F: FrictionLaw>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    flags: BenchFlags,
    timed: bool,
) -> Result<(Engine<B, F>, Timing), RunError> {
    let start = Instant::now();
    let radii = packing::radii(scene.particles);
    let area = packing::cell_area(&radii, scene.phi);
    let side = area.sqrt();
    check_cell_size::<B>(scene, side)?;
    let (state, given) = match (load_checkpoint::<B>(scene, opts), &opts.initial) {
        (Some(s), _) => (s, false),
        (None, Some(init)) => (given_state::<B>(scene, &radii, init)?, true),
        (None, None) => (initial_state::<B>(scene, &radii, side)?, false),
    };
    let timing = Timing::after_packing(start, flags);
    if let (Some(dir), Some(_)) = (&opts.out_dir, opts.trajectory_every) {
        crate::trajectory::prepare(dir, state.next_frame)?;
    }
    let mut engine = Engine::<B, F>::with_threads(scene, radii, area, state, opts.threads)
        .map_err(|reason| RunError::Diverged {
            strain: 0.0,
            reason,
        })?;
    if given {
        let overlap = engine.max_overlap();
        if !(overlap <= INIT_OVERLAP_MAX) {
            return Err(RunError::InvalidScene(format!(
                "the initial configuration has particles overlapping by {overlap:.3} a; allowed: at most {INIT_OVERLAP_MAX} a (contacts of a sheared suspension overlap by about 1e-3 a)"
            )));
        }
    }
    engine.flags = flags;
    engine.counters.time(timed, flags.phase_cpu);
    Ok((engine, timing))
}

fn flow_basis<B: Cell>() -> FlowBasis {
    if B::SHEAR {
        FlowBasis::shear()
    } else {
        FlowBasis::extension()
    }
}

/// The result of the run in `engine` over strain 0 … `total` (its steady-state analysis,
/// engagement statistics and counts; no wall time), and whether it was shorter than the
/// averaging start.
fn result_of<B: Cell, F: FrictionLaw>(
    scene: &Scene,
    engine: &Engine<B, F>,
    total: f64,
    target_met: bool,
) -> (RunResult, bool) {
    let basis = flow_basis::<B>();
    let (mut result, short) = engine.st.sampler.summarise(
        &basis,
        scene.rate_sign(),
        B::SHEAR,
        total,
        scene.model.ratchet(),
    );
    if let Some(st) = result.steady_state.as_mut() {
        st.target_se = scene.target_se;
        st.ended_by = match (scene.target_se, target_met) {
            (None, _) => "strain",
            (Some(_), true) => "target",
            (Some(_), false) => "max_strain",
        }
        .into();
    }
    if F::TANGENTIAL {
        result.engagement = Some(
            engine
                .st
                .engagement
                .summary(scene.particles, total - scene.engagement_from().min(total)),
        );
    }
    result.contacts_by_angle = engine
        .st
        .sampler
        .angles
        .summary(result.average_from, scene.particles);
    let (kn, kt) = scene.stiffness();
    result.kn = kn;
    result.kt = kt;
    result.steps = engine.st.steps;
    (result, short)
}

/// The result of a finished run, its timed profile, and its time series and summary
/// files.
fn summarise<B: Cell, F: FrictionLaw>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    engine: &Engine<B, F>,
    timing: &Timing,
    target_met: bool,
) -> Result<(RunResult, Profile), RunError> {
    let total = engine.st.strain.min(scene.strain);
    let (mut result, short) = result_of(scene, engine, total, target_met);
    if short {
        tracing::warn!(
            strain = total,
            average_from = scene.average_from,
            "run shorter than the averaging start: averaging from strain 0"
        );
    }
    if let Some(st) = result.steady_state.as_ref().filter(|st| !st.steady) {
        tracing::warn!(from = st.from_strain, reason = %st.reason, "the run has not reached a steady state");
    }
    result.wall_seconds = timing.wall_seconds();
    let profile = timing.window(engine.profile(), engine.st.steps, result.wall_seconds);
    tracing::debug!(?profile, "phase profile");
    if !result.eta.is_finite() {
        return Err(RunError::Diverged {
            strain: total,
            reason: "no finite stress sample".into(),
        });
    }
    let series = engine.st.sampler.time_series();
    if let Some(dir) = &opts.out_dir {
        let summary =
            summary_json(&result, scene, opts.build, init_source(opts), false).map_err(io_error)?;
        write_series_and_summary::<B>(scene, dir, &series, &summary)?;
    }
    result.series = Some(series);
    Ok((result, profile))
}

/// The time series and summary so far of a run stopped before its end, the summary
/// marked `"partial": true` (its steady state, if any, `ended_by` "interrupted"), so that
/// what the run has computed can be read before it is resumed.
fn write_partial<B: Cell, F: FrictionLaw>(
    scene: &Scene,
    opts: &RunOptions<'_>,
    engine: &Engine<B, F>,
    timing: &Timing,
) -> Result<(), RunError> {
    let Some(dir) = &opts.out_dir else {
        return Ok(());
    };
    let (mut result, _) = result_of(scene, engine, engine.st.strain, false);
    if let Some(st) = result.steady_state.as_mut() {
        st.ended_by = "interrupted".into();
    }
    result.wall_seconds = timing.wall_seconds();
    let summary =
        summary_json(&result, scene, opts.build, init_source(opts), true).map_err(io_error)?;
    let series = engine.st.sampler.time_series();
    write_series_and_summary::<B>(scene, dir, &series, &summary)
}

fn write_series_and_summary<B: Cell>(
    scene: &Scene,
    dir: &std::path::Path,
    series: &crate::TimeSeries,
    summary: &str,
) -> Result<(), RunError> {
    let csv = series.csv(&flow_basis::<B>(), scene.rate_sign(), B::SHEAR);
    write_atomic(&dir.join("timeseries.csv"), csv.as_bytes())?;
    let columns = series_columns_csv();
    write_atomic(&dir.join("timeseries.columns.csv"), columns.as_bytes())?;
    write_atomic(&dir.join("summary.json"), summary.as_bytes())?;
    Ok(())
}

fn io_error(e: serde_json::Error) -> RunError {
    RunError::Io(std::io::Error::other(e))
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
        write_atomic(
            &dir.join(CONTACT_COLUMNS),
            crate::describe::contact_columns_csv().as_bytes(),
        )?;
        engine.st.next_snapshot += 1;
    }
    Ok(())
}
