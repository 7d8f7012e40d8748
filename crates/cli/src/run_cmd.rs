//! `oddflow run`: one scene from flags or a scene file, with a progress bar on a terminal,
//! a printed summary and, with `--json`, one JSON object as the last line of stdout.

use crate::length::LengthArgs;
use crate::numerics_flags::NumericsArgs;
use crate::run_dir::{self, Folder};
use crate::{init, run_exec, snapshots};
use anyhow::{Context, bail};
use clap::Args;
use oddflow_runner::{Flow, Given, Initial, Model, Numerics, PARTICLES_MIN, Rule, Scene};
use std::path::{Path, PathBuf};

/// Flags of `oddflow run`.
#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    /// Friction model: smooth, gear, ratchet-cw (ratchet-i), ratchet-ccw (ratchet-ii),
    /// coulomb (finite symmetric friction, with --mu).
    #[arg(long)]
    model: Option<String>,
    /// Friction coefficient of the coulomb model.
    #[arg(long, allow_hyphen_values = true)]
    mu: Option<f64>,
    /// Ratchets: friction coefficient of engaged teeth (default inf).
    #[arg(long, allow_hyphen_values = true)]
    mu_lock: Option<f64>,
    /// Ratchets: friction coefficient of free teeth (default 0).
    #[arg(long, allow_hyphen_values = true)]
    mu_free: Option<f64>,
    /// Ratchets: when teeth engage and let go: centre (default), slip, one-way,
    /// centre-hold.
    #[arg(long)]
    rule: Option<String>,
    /// Flow: shear or extension.
    #[arg(long)]
    flow: Option<String>,
    /// Areal fraction φ.
    #[arg(long, allow_hyphen_values = true)]
    phi: Option<f64>,
    /// Sign of the rate: +1 or -1.
    #[arg(long, allow_hyphen_values = true)]
    rate: Option<String>,
    /// Seed of the initial configuration (0 … 2^64 − 1).
    #[arg(long, default_value_t = 1)]
    seed: i128,
    /// Number of particles N.
    #[arg(long)]
    particles: Option<i128>,
    #[command(flatten)]
    pub(crate) length: LengthArgs,
    /// Strain where averaging starts (default: detected from the run's series).
    #[arg(long, allow_hyphen_values = true)]
    average_from: Option<f64>,
    /// Start from the mirror image of the seed's configuration.
    #[arg(long)]
    init_mirror: bool,
    /// Start from a frame of an extended-XYZ file (oddflow's trajectory or snapshot, or
    /// a user's with Lattice=, pos and radius) instead of the seed's packing: N and φ
    /// come from the frame, the flow goes on from its cell's shift or phase. The contact
    /// history and the step control's memory are not in a frame: the run starts with the
    /// frame's stress to rounding, then parts from the original run's own continuation at
    /// the level of the integration error; to continue a run bit for bit, use --resume.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["phi", "particles", "init_mirror"])]
    init: Option<PathBuf>,
    /// The frame of --init: 0 the first, -1 the last (the default), as ASE counts.
    #[arg(long, allow_hyphen_values = true, requires = "init", value_name = "K")]
    frame: Option<i64>,
    /// N and φ of the --init frame.
    #[arg(skip)]
    from_init: Option<(usize, f64)>,
    /// Scene file (JSON or TOML, the `Scene` struct); flags given too override it.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output directory for the time series, snapshots and summary; it also gets run.json
    /// (the build, scene and state of the run) and checkpoint.json, to resume from.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Strain between two checkpoints written to --out (default 1). A run stopped by
    /// SIGTERM or Ctrl-C writes one too, with its partial series and summary, and exits
    /// 143 (SIGTERM) or 130 (SIGINT).
    #[arg(long, allow_hyphen_values = true)]
    checkpoint_every: Option<f64>,
    /// Continue the run in DIR (written by --out DIR) from its checkpoint, to its own end
    /// or to a new --strain beyond the checkpoint (the largest strain of an automatic
    /// run). The scene, snapshots and switches come from DIR/run.json; the result is the
    /// same bits as an uninterrupted run. A folder without a checkpoint yet runs from 0.
    #[arg(long, value_name = "DIR", conflicts_with_all = [
        "model", "mu", "mu_lock", "mu_free", "rule", "flow", "phi", "rate", "seed",
        "particles", "average_from", "init_mirror", "scene", "out", "snapshots",
        "trajectory_every", "init", "frame", "target_se", "max_strain", "bench_switch", "NumericsArgs",
    ])]
    resume: Option<PathBuf>,
    /// Strains at which to write snapshots, comma separated, each a strain or a range
    /// from:to:step (e.g. 0:10:0.5,15; default: start and end).
    #[arg(long, allow_hyphen_values = true)]
    snapshots: Option<String>,
    /// Strain between two frames of the trajectory: DIR/trajectory.xyz (multi-frame
    /// extended XYZ with each frame's cell as Lattice= and Origin=, which OVITO and ASE
    /// read as it is) and DIR/contacts.dump (each frame's contacts as bonds, LAMMPS dump
    /// local). Needs --out.
    #[arg(long, allow_hyphen_values = true, value_name = "STRAIN")]
    trajectory_every: Option<f64>,
    /// Print the summary as one JSON object on the last line of stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Add the per-phase time profile and the peak memory to the JSON summary.
    #[arg(long)]
    profile: bool,
    /// Open the profile's timed window at this strain (benchmarks; 0 times the whole run).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    time_from: f64,
    /// Benchmark switches, comma separated: phase-cpu (time phases in CPU seconds too), and
    /// in builds with the `experiments` feature refine-always (a check of the hold that
    /// changes results within its tolerance).
    #[arg(long, hide = true, default_value = "")]
    bench_switch: String,
    /// Threads of this run: the numeric factorisation runs over the elimination tree in
    /// parallel (1: all on one core). Results are the same bits for every count.
    #[arg(long, default_value_t = 1)]
    threads: i128,
}

/// The thread count of a run: at least 1, at most the cores (a larger count only adds
/// overhead and would make a timing meaningless).
fn threads(v: i128) -> anyhow::Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    Ok(whole("threads", v, 1, cores.max(1))? as usize)
}

/// Peak resident memory of this process in KiB (Linux; 0 elsewhere).
pub(crate) fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

fn parse_rate(s: &str) -> anyhow::Result<i32> {
    match s.trim() {
        "1" | "+1" => Ok(1),
        "-1" => Ok(-1),
        other => bail!("rate = {other:?}: allowed values are +1 and -1"),
    }
}

/// A whole number from the command line in [lo, hi], or an error that names the field
/// and the range (clap would only say "invalid digit" for a negative number).
fn whole(field: &str, v: i128, lo: u64, hi: u64) -> anyhow::Result<u64> {
    match u64::try_from(v) {
        Ok(x) if (lo..=hi).contains(&x) => Ok(x),
        _ => bail!("{field} = {v}: allowed range is [{lo}, {hi}]"),
    }
}

fn particles(v: i128) -> anyhow::Result<usize> {
    Ok(whole("particles", v, PARTICLES_MIN as u64, 200_000)? as usize)
}

fn scene_from(args: &RunArgs) -> anyhow::Result<Scene> {
    let (mut scene, in_file) = match &args.scene {
        Some(path) => {
            let (mut scene, given) = scene_file(path)?;
            key_overrides(args, &mut scene)?;
            (scene, given)
        }
        None => (scene_from_flags(args)?, FileKeys::default()),
    };
    if let Some(v) = args.average_from {
        scene.average_from = Some(v);
    }
    scene.init_mirror |= args.init_mirror;
    if args.mu.is_some() {
        scene.mu = args.mu;
    }
    // ∞ engaged and 0 free are the ratchets' defaults, written as absent
    if let Some(v) = args.mu_lock {
        scene.mu_lock = (v != f64::INFINITY).then_some(v);
    }
    if let Some(v) = args.mu_free {
        scene.mu_free = (v != 0.0).then_some(v);
    }
    if let Some(r) = &args.rule {
        scene.rule = r.parse::<Rule>().map_err(anyhow::Error::msg)?;
    }
    args.numerics.apply(&mut scene, in_file.integrator)?;
    args.numerics.check(&scene, in_file.given)?;
    Ok(scene)
}

/// What a scene file's numerics name explicitly: the integrator, and the settings that
/// act on some models only.
#[derive(Default)]
struct FileKeys {
    integrator: bool,
    given: Given,
}

/// A scene file (TOML or JSON), and what its numerics name.
fn scene_file(path: &Path) -> anyhow::Result<(Scene, FileKeys)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading scene file {}", path.display()))?;
    let value = if path.extension().is_some_and(|e| e == "toml") {
        toml_to_json(&text).with_context(|| format!("parsing {}", path.display()))?
    } else {
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
    };
    let mut value = value;
    crate::length::auto_strain_in_file(&mut value)
        .with_context(|| format!("in {}", path.display()))?;
    let keys = FileKeys {
        integrator: value
            .get("numerics")
            .and_then(|n| n.get("integrator"))
            .is_some(),
        given: Given::named(|k| value.get("numerics").and_then(|n| n.get(k)).is_some()),
    };
    let scene =
        serde_json::from_value(value).with_context(|| format!("parsing {}", path.display()))?;
    Ok((scene, keys))
}

/// The scene given by flags alone: the key fields are required.
fn scene_from_flags(args: &RunArgs) -> anyhow::Result<Scene> {
    let need = |name: &str| anyhow::anyhow!("--{name} is required (or give --scene FILE)");
    let scene = Scene {
        model: Model::Smooth,
        flow: Flow::Shear,
        phi: match args.from_init {
            Some((_, phi)) => phi,
            None => args.phi.ok_or_else(|| need("phi"))?,
        },
        rate: parse_rate(args.rate.as_deref().ok_or_else(|| need("rate"))?)?,
        seed: whole("seed", args.seed, 0, u64::MAX)?,
        particles: match args.from_init {
            Some((n, _)) => particles(n as i128)?,
            None => particles(args.particles.ok_or_else(|| need("particles"))?)?,
        },
        strain: 0.0,
        average_from: None,
        target_se: None,
        init_mirror: false,
        mu: None,
        mu_lock: None,
        mu_free: None,
        rule: Rule::Centre,
        numerics: Numerics::default(),
    }
    .with_model_flow(
        args.model.as_deref().ok_or_else(|| need("model"))?,
        args.flow.as_deref().ok_or_else(|| need("flow"))?,
    )?;
    let mut scene = scene;
    crate::length::length(&args.length, &mut scene, true)?;
    Ok(scene)
}

/// Key fields given by flags beside a scene file replace the file's.
fn key_overrides(args: &RunArgs, scene: &mut Scene) -> anyhow::Result<()> {
    if let Some(m) = &args.model {
        scene.model = m.parse().map_err(anyhow::Error::msg)?;
    }
    if let Some(f) = &args.flow {
        scene.flow = f.parse().map_err(anyhow::Error::msg)?;
    }
    if let Some(v) = args.phi {
        scene.phi = v;
    }
    if let Some(r) = &args.rate {
        scene.rate = parse_rate(r)?;
    }
    if let Some(v) = args.particles {
        scene.particles = particles(v)?;
    }
    if let Some((n, phi)) = args.from_init {
        scene.particles = particles(n as i128)?;
        scene.phi = phi;
    }
    crate::length::length(&args.length, scene, false)
}

fn toml_to_json(text: &str) -> anyhow::Result<serde_json::Value> {
    let v: toml::Value = toml::from_str(text)?;
    Ok(serde_json::to_value(v)?)
}

trait WithModelFlow: Sized {
    fn with_model_flow(self, model: &str, flow: &str) -> anyhow::Result<Self>;
}

impl WithModelFlow for Scene {
    fn with_model_flow(mut self, model: &str, flow: &str) -> anyhow::Result<Self> {
        self.model = model.parse().map_err(anyhow::Error::msg)?;
        self.flow = flow.parse().map_err(anyhow::Error::msg)?;
        Ok(self)
    }
}

/// The scene of a run and its folder: a new run from flags or a scene file (its folder,
/// with --out, checked to hold no run), or the run of `--resume DIR`.
fn plan(args: &mut RunArgs) -> anyhow::Result<(Scene, Option<Folder>, Option<Initial>)> {
    let every = args
        .checkpoint_every
        .map(run_dir::checkpoint_every)
        .transpose()?;
    if let Some(dir) = &args.resume {
        let folder = run_dir::resume(dir, args.length.strain.as_deref(), every)?;
        let initial = folder.initial()?;
        return Ok((folder.manifest.scene.clone(), Some(folder), initial));
    }
    let frame = match &args.init {
        Some(path) => {
            let frame = init::read_frame(path, args.frame.unwrap_or(-1))?;
            args.from_init = Some((frame.radii.len(), frame.phi()));
            Some(frame)
        }
        None => None,
    };
    let snapshots = args
        .snapshots
        .as_deref()
        .map(snapshots::parse)
        .transpose()?;
    let scene = scene_from(args)?;
    scene.validate().map_err(anyhow::Error::msg)?;
    if let Some(v) = args.trajectory_every {
        oddflow_runner::trajectory::check_every(v, scene.strain)
            .map_err(|e| anyhow::anyhow!("--{e}"))?;
    }
    let initial = match (&frame, &args.init) {
        (Some(f), Some(path)) => {
            let source = format!("{} frame {}", path.display(), args.frame.unwrap_or(-1));
            let init = f
                .initial(source)
                .with_context(|| format!("--init {}", path.display()))?;
            Some(init)
        }
        _ => None,
    };
    let folder = match &args.out {
        Some(dir) => {
            let mut folder = run_dir::fresh(dir, &scene, snapshots, every, &args.bench_switch)?;
            folder.manifest.trajectory_every = args.trajectory_every;
            if let (Some(f), Some(init)) = (&frame, &initial) {
                folder.keep_init(&f.text, &init.source)?;
            }
            Some(folder)
        }
        None => {
            anyhow::ensure!(
                every.is_none(),
                "--checkpoint-every needs --out DIR (the checkpoint is written there)"
            );
            anyhow::ensure!(
                args.trajectory_every.is_none(),
                "--trajectory-every needs --out DIR (the trajectory is written there)"
            );
            None
        }
    };
    Ok((scene, folder, initial))
}

/// Runs `oddflow run`.
pub(crate) fn main(mut args: RunArgs) -> anyhow::Result<()> {
    let (scene, mut folder, initial) = plan(&mut args)?;
    let threads = threads(args.threads)?;
    anyhow::ensure!(
        args.time_from.is_finite() && args.time_from >= 0.0 && args.time_from < scene.strain,
        "time-from: {} is out of range; allowed: 0 <= time-from < strain",
        args.time_from
    );
    let switches = folder.as_ref().map_or(args.bench_switch.as_str(), |f| {
        f.manifest.bench_switch.as_str()
    });
    let flags = oddflow_runner::BenchFlags {
        time_from: args.time_from,
        ..Default::default()
    }
    .with_switches(switches)
    .map_err(anyhow::Error::msg)?;
    let (result, profile) = run_exec::execute(
        &scene,
        folder.as_mut(),
        initial,
        threads,
        flags,
        args.profile,
    )?;
    crate::run_summary::print_summary(&scene, &result);
    if args.json {
        let mut v = serde_json::to_value(&result)?;
        v["units"] = serde_json::json!(
            "stress-like fields in eta0*|rate|; psi1 = N1/|rate| = 2 sgn(rate) lambda"
        );
        if args.profile {
            v["profile"] = serde_json::to_value(profile)?;
            v["peak_rss_kib"] = serde_json::json!(peak_rss_kib());
        }
        println!("{}", serde_json::to_string(&v)?);
    }
    Ok(())
}
