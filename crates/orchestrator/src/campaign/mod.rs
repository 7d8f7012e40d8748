//! Campaigns: a TOML grid of state points read in two steps, the serde mirror
//! [`CampaignFile`] (unknown fields refused) and one checked conversion into [`Campaign`],
//! which holds every job with its resolved stiffness and its run-or-derive plan.
//! Per-scene fields are checked by `Scene::validate`, so the messages are the runner's.

mod checks;
mod file;
mod length;
mod lists;
mod numerics;

pub(crate) use numerics::stored_numerics;
mod friction;
mod stiffness;
mod sweep;

pub use file::{CampaignFile, GridFile, StiffnessFile, StrainFile};
pub use friction::Friction;
pub use stiffness::Stiffness;
use sweep::Point;
pub use sweep::Sweep;

use std::path::Path;

use oddflow_runner::{Flow, Integrator, Model, Numerics, Scene};
use serde::{Deserialize, Serialize};

use crate::error::CampaignError;
use crate::job::JobSpec;
use crate::symmetry::plan_derived;

/// What to do with state points that are mirror images of others.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Symmetry {
    /// Run everything and report how well mirror images agree.
    Simulate,
    /// Run one of each mirror set and fill the others from it.
    Derive,
}

impl Symmetry {
    /// Name as written in campaign files and stored in the database.
    pub fn name(self) -> &'static str {
        match self {
            Symmetry::Simulate => "simulate",
            Symmetry::Derive => "derive",
        }
    }
}

/// Default strain between two checkpoints.
pub const DEFAULT_CHECKPOINT_EVERY: f64 = 1.0;

/// A checked campaign and its jobs.
///
/// It serialises to its stored definition ([`Campaign::definition_json`]), and
/// `Deserialize` reads such a definition back, also one stored by an older oddflow: fields
/// added since take the value the campaign ran with (no `numerics.events`: the lagged
/// decision of numerics revision 1; no `integrator_given`: the integrator was the one of
/// `numerics` for every model; no `friction` or `mu`: the default variant and none). The
/// jobs are not part of the definition: a campaign read back has none (`jobs()` is
/// empty); its jobs are in the store.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Campaign {
    /// Campaign name.
    pub name: String,
    /// Friction models of the grid.
    pub models: Vec<Model>,
    /// Flows of the grid.
    pub flows: Vec<Flow>,
    /// Areal fractions of the grid.
    pub phi: Vec<f64>,
    /// Rate signs of the grid (±1).
    pub rates: Vec<i32>,
    /// Seeds of the grid.
    pub seeds: Vec<u64>,
    /// Number of particles N.
    pub particles: usize,
    /// Total strain of each run (with `target_se`: the largest, `max_strain`).
    pub strain: f64,
    /// Automatic length: the relative standard error of η each run stops at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_se: Option<f64>,
    /// Strain where averaging starts; `None`: detected per run.
    pub average_from: Option<f64>,
    /// Numerical parameters shared by all runs (before the stiffness table).
    #[serde(deserialize_with = "numerics::stored_numerics")]
    pub numerics: Numerics,
    /// Whether `numerics.integrator` was set by the file; otherwise each model runs with
    /// `Integrator::default_for(model)`.
    #[serde(default = "numerics::given_before_the_field")]
    pub integrator_given: bool,
    /// Per-φ stiffness entries.
    pub stiffness: Vec<Stiffness>,
    /// Simulate or derive mirror images.
    pub symmetry: Symmetry,
    /// Strain between two checkpoints.
    pub checkpoint_every: f64,
    /// Friction variants of the ratchets (one default entry when the file has none; left
    /// out of the definition then, so campaigns written before the field keep their
    /// revision).
    #[serde(
        skip_serializing_if = "Friction::only_default",
        default = "Friction::default_list"
    )]
    pub friction: Vec<Friction>,
    /// Friction coefficients of the `coulomb` model.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub mu: Vec<f64>,
    /// Sweep axes of the grid (left out of the definition when there are none).
    #[serde(skip_serializing_if = "Sweep::is_empty", default)]
    pub sweep: Sweep,
    #[serde(skip)]
    jobs: Vec<JobSpec>,
}

impl Campaign {
    /// Reads and checks a campaign file.
    pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
        let text = std::fs::read_to_string(path).map_err(|e| CampaignError {
            file: path.to_owned(),
            message: format!("cannot read: {e}"),
        })?;
        Campaign::from_toml(&text, path)
    }

    /// Parses and checks campaign TOML; `file` names it in error messages.
    pub fn from_toml(text: &str, file: &Path) -> Result<Campaign, CampaignError> {
        let err = |message: String| CampaignError {
            file: file.to_owned(),
            message,
        };
        let table: toml::Table = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        // a negative N would otherwise fail as "expected usize", without the range
        if let Some(n) = table.get("particles").and_then(toml::Value::as_integer)
            && n < 0
        {
            return Err(err(format!(
                "particles = {n}: allowed range is [{}, 200000]",
                oddflow_runner::PARTICLES_MIN
            )));
        }
        let mut raw: CampaignFile = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        raw.integrator_given = table
            .get("numerics")
            .and_then(|n| n.get("integrator"))
            .is_some();
        let campaign = Campaign::from_file(raw).map_err(err)?;
        numerics::check_given(&table, &campaign).map_err(err)?;
        Ok(campaign)
    }

    /// The checked conversion; the error names the field, the value and what is allowed.
    /// Every field is checked before any error is returned, so a file with several
    /// mistakes gets them all at once, one per line (a check that needs another field,
    /// such as the stiffness table's φ, runs only once that field passed).
    pub fn from_file(raw: CampaignFile) -> Result<Campaign, String> {
        let numerics = raw.numerics.clone().unwrap_or_default();
        let f = checks::fields(&raw, &numerics)?;
        let mut campaign = Campaign {
            name: f.name,
            flows: f.flows,
            rates: f.rates,
            seeds: f.seeds,
            stiffness: f.stiffness,
            models: f.models,
            phi: f.phi,
            particles: raw.particles,
            strain: f.strain,
            target_se: f.target_se,
            average_from: raw.average_from,
            numerics,
            integrator_given: raw.integrator_given,
            symmetry: f.symmetry,
            checkpoint_every: f.checkpoint_every,
            friction: f.friction,
            mu: raw.grid.mu.clone(),
            sweep: f.sweep,
            jobs: Vec::new(),
        };
        campaign.jobs = campaign.expand()?;
        if campaign.symmetry == Symmetry::Derive {
            plan_derived(&mut campaign.jobs)?;
        }
        Ok(campaign)
    }

    /// Every job of the grid, in the order flows × models × friction variants (μ for
    /// `coulomb`) × φ × rates × seeds.
    pub fn jobs(&self) -> &[JobSpec] {
        &self.jobs
    }

    /// Canonical JSON of the checked definition (without the expanded jobs).
    pub fn definition_json(&self) -> Result<String, serde_json::Error> {
        crate::hash::canonical_json(self)
    }

    fn expand(&self) -> Result<Vec<JobSpec>, String> {
        let mut jobs = Vec::new();
        // One at a time, a value may give the baseline scene again: that is the baseline job.
        let mut ids = std::collections::HashSet::new();
        for &flow in &self.flows {
            for &model in &self.models {
                for (variant, point) in self.variants_and_points(model) {
                    for &phi in &self.phi {
                        for &rate in &self.rates {
                            for &seed in &self.seeds {
                                let at = (phi, rate, seed);
                                let mut scene = self.scene(model, flow, at, &variant, &point)?;
                                scene.init_mirror = self.symmetry == Symmetry::Simulate
                                    && crate::symmetry::starts_mirrored(
                                        flow,
                                        model,
                                        rate,
                                        &self.models,
                                        &self.rates,
                                    );
                                if jobs.is_empty() {
                                    self.check_window()?;
                                }
                                let job =
                                    JobSpec::new(&self.name, scene).map_err(|e| e.to_string())?;
                                if ids.insert(job.id.clone()) {
                                    jobs.push(job.with_sweep(&point.label()));
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(jobs)
    }

    /// The friction variants of a model, each with every sweep point of the model.
    fn variants_and_points(&self, model: Model) -> Vec<(Variant, Point)> {
        let points = self.sweep.points(model);
        self.variants(model)
            .into_iter()
            .flat_map(|v| points.iter().map(move |p| (v, *p)))
            .collect()
    }

    /// The friction variants a model runs with: the `[[friction]]` entries for the
    /// ratchets, one per μ for `coulomb`, and none beyond the model for the others.
    fn variants(&self, model: Model) -> Vec<Variant> {
        match model {
            m if m.ratchet() => self.friction.iter().map(|&f| Variant::Ratchet(f)).collect(),
            Model::Coulomb => self.mu.iter().map(|&mu| Variant::Coulomb(mu)).collect(),
            _ => vec![Variant::None],
        }
    }

    fn check_window(&self) -> Result<(), String> {
        match self.average_from {
            Some(from) if from >= self.strain => Err(format!(
                "average_from = {from}: must be below strain = {} (the averaging window would be empty)",
                self.strain
            )),
            _ => Ok(()),
        }
    }

    /// The scene of one grid point, stiffness resolved to explicit values so the job hash
    /// records the springs actually used.
    fn scene(
        &self,
        model: Model,
        flow: Flow,
        (phi, rate, seed): (f64, i32, u64),
        variant: &Variant,
        point: &Point,
    ) -> Result<Scene, String> {
        let mut scene = Scene::new(model, flow, phi, rate, seed, self.particles, self.strain);
        match *variant {
            Variant::Ratchet(f) => {
                scene.rule = f.rule;
                scene.mu_lock = f.mu_lock;
                scene.mu_free = f.mu_free;
            }
            Variant::Coulomb(mu) => scene.mu = Some(mu),
            Variant::None => {}
        }
        scene.average_from = self.average_from;
        scene.target_se = self.target_se;
        scene.numerics = self.numerics.clone();
        if !self.integrator_given {
            scene.numerics.integrator = Integrator::default_for(model);
        }
        if let Some(entry) = self.stiffness.iter().find(|s| s.applies(phi, model)) {
            scene.numerics.kn = Some(entry.kn);
            scene.numerics.kt = entry.kt;
        }
        let (kn, kt) = scene.stiffness();
        scene.numerics.kn = Some(kn);
        // k_t has no effect on smooth particles; leaving it out keeps their hash canonical.
        scene.numerics.kt = model.frictional().then_some(kt);
        point.apply(&mut scene);
        scene.validate().map_err(|e| match point.label() {
            l if l.is_empty() => e,
            l => format!("grid point {l}: {e}"),
        })?;
        Ok(scene)
    }
}

/// The friction beyond the model of one job.
#[derive(Clone, Copy)]
enum Variant {
    None,
    Ratchet(Friction),
    Coulomb(f64),
}

#[cfg(test)]
mod sweep_tests;
#[cfg(test)]
mod tests;
