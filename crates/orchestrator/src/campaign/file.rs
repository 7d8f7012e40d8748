//! The serde mirror of a campaign file: exactly what the TOML says, unknown fields refused.
//! Nothing here is checked beyond types; [`super::Campaign::from_file`] does that.

use oddflow_runner::Numerics;
use serde::{Deserialize, Serialize};

/// A campaign file as written (`campaigns/*.toml`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// Campaign name; jobs and results are filed under it.
    pub name: String,
    /// The grid of state points.
    pub grid: GridFile,
    /// Number of particles N of every run.
    pub particles: usize,
    /// Total strain |ṡ|t of every run, or `"auto"`: each run goes on until it is steady
    /// with the relative error `target_se` on η, or until `max_strain`.
    pub strain: StrainFile,
    /// With `strain = "auto"`: the relative standard error of η a run stops at, in (0, 1).
    pub target_se: Option<f64>,
    /// With `strain = "auto"`: the longest run.
    pub max_strain: Option<f64>,
    /// Strain where averaging starts; absent: each run's steady state is detected from its
    /// own time series.
    pub average_from: Option<f64>,
    /// `"simulate"` (default) or `"derive"`.
    pub symmetry: Option<String>,
    /// Strain between two checkpoints; default 1.
    pub checkpoint_every: Option<f64>,
    /// Numerical parameters, the runner's `Numerics` field by field.
    pub numerics: Option<Numerics>,
    /// Whether `[numerics]` names an integrator; when it does not, each model gets
    /// `Integrator::default_for` (set by `Campaign::from_toml`).
    #[serde(skip)]
    pub integrator_given: bool,
    /// Per-φ spring constants, `[[stiffness]]` tables.
    #[serde(default)]
    pub stiffness: Vec<StiffnessFile>,
    /// Friction variants of the ratchets, `[[friction]]` tables: every ratchet job of the
    /// grid runs once per entry. Absent: the default (rule centre, μ_lock = ∞, μ_free = 0).
    #[serde(default)]
    pub friction: Vec<FrictionFile>,
}

/// `strain`: a number, or the word `"auto"`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum StrainFile {
    /// A fixed total strain.
    Fixed(f64),
    /// A word; only `"auto"` is accepted.
    Word(String),
}

/// One `[[friction]]` entry: the scene keys of a ratchet friction variant.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionFile {
    /// Engagement rule: centre (default), slip, one-way, centre-hold.
    pub rule: Option<String>,
    /// Friction coefficient of engaged teeth; absent or `inf` is μ = ∞.
    pub mu_lock: Option<f64>,
    /// Friction coefficient of free teeth; absent is 0.
    pub mu_free: Option<f64>,
}

/// `[grid]`: every combination of these is one job.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridFile {
    /// Friction models: smooth, gear, ratchet-cw (ratchet-i), ratchet-ccw (ratchet-ii).
    pub models: Vec<String>,
    /// Flows: shear, extension.
    pub flows: Vec<String>,
    /// Areal fractions φ.
    pub phi: Vec<f64>,
    /// Signs of the rate: 1 and/or -1.
    pub rates: Vec<i64>,
    /// Seeds of the initial configurations.
    pub seeds: Vec<i64>,
    /// Friction coefficients μ of the `coulomb` model (required when it is in `models`).
    #[serde(default)]
    pub mu: Vec<f64>,
    /// How the sweep axes combine: `product` (default) or `one-at-a-time`.
    pub design: Option<String>,
    /// Sweep axis: normal spring constants k_n (campaign/sweep.rs).
    #[serde(default)]
    pub kn: Vec<f64>,
    /// Sweep axis: multiples of the stiffness table's k_n.
    #[serde(default)]
    pub kn_scale: Vec<f64>,
    /// Sweep axis: tangential spring constants k_t (frictional models).
    #[serde(default)]
    pub kt: Vec<f64>,
    /// Sweep axis: k_t/k_n (frictional models).
    #[serde(default)]
    pub kt_over_kn: Vec<f64>,
    /// Sweep axis: lubrication regularisations δ.
    #[serde(default)]
    pub delta: Vec<f64>,
    /// Sweep axis: μ of engaged ratchet teeth (`inf` allowed).
    #[serde(default)]
    pub mu_lock: Vec<f64>,
    /// Sweep axis: μ of free ratchet teeth.
    #[serde(default)]
    pub mu_free: Vec<f64>,
}

/// One `[[stiffness]]` entry: the spring constants at one φ, optionally for some models only.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StiffnessFile {
    /// The φ it applies to (one of `grid.phi`).
    pub phi: f64,
    /// Models it applies to; all models of the grid when absent.
    pub models: Option<Vec<String>>,
    /// Normal spring constant k_n.
    pub kn: f64,
    /// Tangential spring constant k_t (frictional models only).
    pub kt: Option<f64>,
}
