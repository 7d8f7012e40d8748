//! The scene: one serde struct that describes a run completely (model, flow, state point,
//! numerics). The orchestrator queues exactly this struct; [`Scene::validate`] is the one
//! checked conversion every entry point goes through.

mod kinds;
mod numerics;
mod revision;
mod scheme;

pub use kinds::{Flow, Model, Rule};
pub use numerics::{
    ERROR_TOLERANCE, Events, Integrator, MU_MAX, NUMERICS_REVISION, Numerics, Relaxation,
    STRESS_TOLERANCE, StepControl,
};
pub use revision::{CUSTOM, Given, PRESETS, Preset};

use serde::{Deserialize, Serialize};

/// Default (k_n, k_t) for a model at φ: the reference runs' choice (docs/physics.md §3.2),
/// k_n = 1e4 for smooth particles; for frictional models (1e4, 5e3) up to φ = 0.5,
/// (3e4, 1.5e4) up to φ = 0.7 and (1e5, 5e4) above — except gear particles above
/// φ = 0.725, at frictional jamming, which need (3e5, 1.5e5) to keep the largest overlap
/// and stretch near 5 % of a (measured: 7 % and 6 % at 1e5, N = 200). Finite Coulomb
/// friction takes the gear-like table, as the reference runs do.
pub fn default_stiffness(model: Model, phi: f64) -> (f64, f64) {
    if !model.frictional() {
        return (1e4, 0.0);
    }
    if phi <= 0.55 {
        (1e4, 5e3)
    } else if phi <= 0.725 {
        (3e4, 1.5e4)
    } else if matches!(model, Model::Gear | Model::Coulomb) {
        (3e5, 1.5e5)
    } else {
        (1e5, 5e4)
    }
}

/// Everything one run needs. Serialises to the canonical JSON the orchestrator hashes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Friction model.
    pub model: Model,
    /// Imposed flow.
    pub flow: Flow,
    /// Areal fraction φ, in (0, 0.80].
    pub phi: f64,
    /// Sign of the rate ṡ: +1 or −1.
    pub rate: i32,
    /// Seed of the initial configuration.
    pub seed: u64,
    /// Number of particles N.
    pub particles: usize,
    /// Total strain |ṡ| t of the run; with `target_se`, the largest (`max_strain`).
    pub strain: f64,
    /// Strain where averaging starts. Absent: the start of the steady state is detected
    /// from the run's own time series (crate::series).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub average_from: Option<f64>,
    /// Automatic length (`strain = "auto"` in files and on the command line): the run goes
    /// on until its detected window is steady with a relative standard error of η at most
    /// this, checked at strain 5 and every strain after, or until `strain`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_se: Option<f64>,
    /// Start from the mirror image of the seed's configuration (x → −x in shear,
    /// y → −y in extension, cell included).
    #[serde(default)]
    pub init_mirror: bool,
    /// Friction coefficient μ of the `coulomb` model (required there, refused elsewhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Ratchets: friction coefficient while the teeth are engaged; absent is μ = ∞.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_lock: Option<f64>,
    /// Ratchets: friction coefficient while the teeth are free; absent is μ = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_free: Option<f64>,
    /// Ratchets: when the teeth engage and let go. Absent is `centre`, so scenes written
    /// before the field existed keep their canonical JSON and their job hashes.
    #[serde(default, skip_serializing_if = "Rule::is_default")]
    pub rule: Rule,
    /// Numerical parameters.
    #[serde(default)]
    pub numerics: Numerics,
}

/// Start of the engagement statistics of a run whose averaging window is detected (they
/// are counted during the run, before the window is known).
pub const ENGAGEMENT_FROM: f64 = 3.0;

/// Largest φ the initial-configuration generator is asked to pack.
pub const PHI_MAX: f64 = 0.80;
/// Smallest N accepted: the cell must hold a neighbour grid of at least one interaction
/// range in each direction, and the bidisperse split needs both species.
pub const PARTICLES_MIN: usize = 4;

impl Scene {
    /// A scene with default numerics (and μ = 1 for the `coulomb` model).
    pub fn new(
        model: Model,
        flow: Flow,
        phi: f64,
        rate: i32,
        seed: u64,
        particles: usize,
        strain: f64,
    ) -> Self {
        Scene {
            model,
            flow,
            phi,
            rate,
            seed,
            particles,
            strain,
            average_from: None,
            target_se: None,
            init_mirror: false,
            // the reference code's usual coefficient; the command line and campaigns ask
            // for it explicitly
            mu: (model == Model::Coulomb).then_some(1.0),
            mu_lock: None,
            mu_free: None,
            rule: Rule::Centre,
            numerics: Numerics {
                integrator: Integrator::default_for(model),
                ..Numerics::default()
            },
        }
    }

    /// (k_n, k_t) in force: the explicit values or the default table.
    pub fn stiffness(&self) -> (f64, f64) {
        let (kn, kt) = default_stiffness(self.model, self.phi);
        (
            self.numerics.kn.unwrap_or(kn),
            if self.model.frictional() {
                self.numerics.kt.unwrap_or(kt)
            } else {
                0.0
            },
        )
    }

    /// Checks every field; the error names the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        fn range(field: &str, v: f64, lo: f64, hi: f64, open_lo: bool) -> Result<(), String> {
            let ok = v.is_finite() && if open_lo { v > lo } else { v >= lo } && v <= hi;
            if ok {
                Ok(())
            } else {
                let l = if open_lo { "(" } else { "[" };
                Err(format!("{field} = {v}: allowed range is {l}{lo}, {hi}]"))
            }
        }
        range("phi", self.phi, 0.0, PHI_MAX, true)?;
        if self.rate != 1 && self.rate != -1 {
            return Err(format!(
                "rate = {}: allowed values are +1 and -1",
                self.rate
            ));
        }
        if self.particles < PARTICLES_MIN || self.particles > 200_000 {
            return Err(format!(
                "particles = {}: allowed range is [{PARTICLES_MIN}, 200000]",
                self.particles
            ));
        }
        match self.target_se {
            None => range("strain", self.strain, 0.0, 1e5, true)?,
            Some(t) => {
                if !(t.is_finite() && t > 0.0 && t < 1.0) {
                    return Err(format!(
                        "target_se = {t}: allowed range is (0, 1) (the relative standard error of eta a run of automatic length stops at)"
                    ));
                }
                if !(self.strain.is_finite()
                    && self.strain >= crate::series::AUTO_FIRST_CHECK
                    && self.strain <= 1e5)
                {
                    return Err(format!(
                        "max_strain = {}: allowed range is [{}, 100000] (a run of automatic length is first checked at strain {})",
                        self.strain,
                        crate::series::AUTO_FIRST_CHECK,
                        crate::series::AUTO_FIRST_CHECK
                    ));
                }
            }
        }
        if let Some(from) = self.average_from {
            range("average_from", from, 0.0, 1e5, false)?;
        }
        let n = &self.numerics;
        range("numerics.delta", n.delta, 0.0, 0.1, true)?;
        range("numerics.h_max", n.h_max, 0.0, 2.0, true)?;
        if let Some(kn) = n.kn {
            range("numerics.kn", kn, 0.0, 1e9, true)?;
        }
        if let Some(kt) = n.kt {
            range("numerics.kt", kt, 0.0, 1e9, false)?;
        }
        range("numerics.tau_n", n.tau_n, 0.0, 1.0, false)?;
        range("numerics.d_max", n.d_max, 0.0, 0.1, true)?;
        range("numerics.sample_every", n.sample_every, 0.0, 10.0, true)?;
        range("numerics.skin", n.skin, 0.0, 5.0, false)?;
        if let Some(tol) = n.tolerance {
            let (_, max) = n.step_control.tolerance_default_and_max();
            range("numerics.tolerance", tol, 0.0, max, true)?;
        }
        self.validate_friction()
    }

    fn validate_friction(&self) -> Result<(), String> {
        let coefficient = |field: &str, v: Option<f64>| match v {
            Some(mu) if !(mu.is_finite() && (0.0..=MU_MAX).contains(&mu)) => Err(format!(
                "{field} = {mu}: allowed range is [0, {MU_MAX}] (leave it out for the default)"
            )),
            _ => Ok(()),
        };
        coefficient("mu", self.mu)?;
        coefficient("mu_lock", self.mu_lock)?;
        coefficient("mu_free", self.mu_free)?;
        let model = self.model;
        match (model, self.mu) {
            (Model::Coulomb, None) => {
                return Err(
                    "mu: required for model coulomb, a friction coefficient in [0, 1000000]".into(),
                );
            }
            (Model::Coulomb, Some(_)) | (_, None) => {}
            (m, Some(_)) => {
                return Err(format!(
                    "mu: only for model coulomb (model = {m}); ratchets take mu_lock and mu_free"
                ));
            }
        }
        if !model.ratchet() {
            if self.mu_lock.is_some() || self.mu_free.is_some() {
                return Err(format!(
                    "mu_lock, mu_free: only for the ratchets (model = {model})"
                ));
            }
            if self.rule != Rule::Centre {
                return Err(format!(
                    "rule = {}: only for the ratchets (model = {model})",
                    self.rule
                ));
            }
            return Ok(());
        }
        let (lock, free) = self.friction_coefficients();
        if free > lock {
            return Err(format!(
                "mu_free = {free}: allowed range is [0, mu_lock = {lock}] (free teeth cannot hold more than engaged ones)"
            ));
        }
        let default_rule_or_consistent =
            self.rule == Rule::Centre && free == 0.0 || self.numerics.events.consistent();
        if !default_rule_or_consistent {
            return Err(format!(
                "numerics.events = {}: rule = {}, mu_free = {free} need events = \"consistent\" or \"refined\"",
                self.numerics.events, self.rule
            ));
        }
        Ok(())
    }

    /// (μ engaged, μ free) of the scene's contacts: (0, 0) smooth, (∞, ∞) gear, (μ, μ)
    /// Coulomb, (`mu_lock` or ∞, `mu_free` or 0) for the ratchets.
    pub fn friction_coefficients(&self) -> (f64, f64) {
        match self.model {
            Model::Smooth => (0.0, 0.0),
            Model::Gear => (f64::INFINITY, f64::INFINITY),
            Model::Coulomb => {
                let mu = self.mu.unwrap_or(0.0);
                (mu, mu)
            }
            Model::RatchetCw | Model::RatchetCcw => (
                self.mu_lock.unwrap_or(f64::INFINITY),
                self.mu_free.unwrap_or(0.0),
            ),
        }
    }

    /// The friction variant beyond the model, as a short label: empty for the defaults,
    /// else e.g. `"slip"`, `"one-way mu_lock=1"`, `"mu=1"`. Campaigns file results by it.
    pub fn variant(&self) -> String {
        let mut parts = Vec::new();
        if self.rule != Rule::Centre {
            parts.push(self.rule.name().to_owned());
        }
        for (key, v) in [
            ("mu", self.mu),
            ("mu_lock", self.mu_lock),
            ("mu_free", self.mu_free),
        ] {
            if let Some(v) = v {
                parts.push(format!("{key}={v}"));
            }
        }
        parts.join(" ")
    }

    /// A scene from the canonical JSON a store kept: a scene stored before a numerics
    /// field existed reads back with the value it ran with ([`Numerics::fill_legacy`]: no
    /// `numerics.events` is [`Events::LEGACY`], no `numerics.relaxation` is
    /// [`Relaxation::LEGACY`]), while a scene file or campaign written by hand that leaves
    /// them out takes today's defaults.
    pub fn from_stored_json(text: &str) -> Result<Scene, serde_json::Error> {
        let mut v: serde_json::Value = serde_json::from_str(text)?;
        if let Some(n) = v.get_mut("numerics").and_then(|n| n.as_object_mut()) {
            Numerics::fill_legacy(n);
        }
        serde_json::from_value(v)
    }

    /// Strain from which ratchet engagement statistics are counted: the explicit
    /// `average_from`, else [`ENGAGEMENT_FROM`].
    pub fn engagement_from(&self) -> f64 {
        self.average_from.unwrap_or(ENGAGEMENT_FROM)
    }

    /// The rate sign as a float, ṡ/|ṡ|.
    pub fn rate_sign(&self) -> f64 {
        f64::from(self.rate)
    }
}
