//! The scene: one serde struct that describes a run completely (model, flow, state point,
//! numerics). The orchestrator queues exactly this struct; [`Scene::validate`] is the one
//! checked conversion every entry point goes through.

use serde::{Deserialize, Serialize};

/// Friction model, one per run (PHYSICS.md §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// μ = 0: no tangential force, no stretch state.
    Smooth,
    /// μ = ∞: contacts never slide.
    Gear,
    /// Ratchet I, clockwise teeth, chirality χ = +1.
    #[serde(alias = "ratchet-i")]
    RatchetCw,
    /// Ratchet II, anticlockwise teeth, chirality χ = −1.
    #[serde(alias = "ratchet-ii")]
    RatchetCcw,
    /// Symmetric Coulomb friction with a finite coefficient μ (the scene's `mu`): the
    /// tangential spring is capped at μ|F_n| and the contact slides beyond it.
    Coulomb,
}

impl Model {
    /// The paper's four models, in the order tables list them.
    pub const ALL: [Model; 4] = [
        Model::Smooth,
        Model::Gear,
        Model::RatchetCw,
        Model::RatchetCcw,
    ];

    /// Every model: the paper's four and finite Coulomb friction.
    pub const EVERY: [Model; 5] = [
        Model::Smooth,
        Model::Gear,
        Model::RatchetCw,
        Model::RatchetCcw,
        Model::Coulomb,
    ];

    /// Name as written in campaign files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Model::Smooth => "smooth",
            Model::Gear => "gear",
            Model::RatchetCw => "ratchet-cw",
            Model::RatchetCcw => "ratchet-ccw",
            Model::Coulomb => "coulomb",
        }
    }

    /// Whether the model is a ratchet (its teeth engage and let go).
    pub fn ratchet(self) -> bool {
        matches!(self, Model::RatchetCw | Model::RatchetCcw)
    }

    /// The model a reflection maps this one onto (the two ratchets swap).
    pub fn mirror(self) -> Model {
        match self {
            Model::RatchetCw => Model::RatchetCcw,
            Model::RatchetCcw => Model::RatchetCw,
            m => m,
        }
    }

    /// Whether contacts carry tangential springs (false only for smooth particles).
    pub fn frictional(self) -> bool {
        self != Model::Smooth
    }
}

impl std::str::FromStr for Model {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "smooth" => Ok(Model::Smooth),
            "gear" => Ok(Model::Gear),
            "ratchet-cw" | "ratchet-i" => Ok(Model::RatchetCw),
            "ratchet-ccw" | "ratchet-ii" => Ok(Model::RatchetCcw),
            "coulomb" => Ok(Model::Coulomb),
            _ => Err(format!(
                "model: unknown value {s:?}; allowed: smooth, gear, ratchet-cw (ratchet-i), ratchet-ccw (ratchet-ii), coulomb"
            )),
        }
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Imposed flow (PHYSICS.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Flow {
    /// Simple shear in a Lees–Edwards cell, ṡ = γ̇.
    Shear,
    /// Planar extension in a Kraynik–Reinelt cell, ṡ = 2ε̇.
    Extension,
}

impl Flow {
    /// Name as written in campaign files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Flow::Shear => "shear",
            Flow::Extension => "extension",
        }
    }
}

impl std::str::FromStr for Flow {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "shear" => Ok(Flow::Shear),
            "extension" => Ok(Flow::Extension),
            _ => Err(format!(
                "flow: unknown value {s:?}; allowed: shear, extension"
            )),
        }
    }
}

impl std::fmt::Display for Flow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// When the teeth of a ratchet contact engage and when they let go (PHYSICS.md §3.2 and
/// docs/physics-notes.md, "Engagement rules"). A rule has two parts:
/// - **engage**, when a free contact's teeth catch: on the centres' relative tangential
///   velocity, χ·w > 0 with w = (U_j − U_i)·t (`centre`), or on the surface slip velocity,
///   χ·ẋ_s > 0 with ẋ_s = w − a_i Ω_i − a_j Ω_j, rotations included (`slip`);
/// - **release**, when engaged teeth let go: as soon as the engage condition fails
///   (`reverse`, held on its switching surface by the fraction of the spring that keeps it
///   there, see [`Events::Consistent`]), or only once the spring has unloaded, χ·ξ ≤ 0
///   (`unload`: loaded interlocking teeth hold whatever the motion; precisely, they let go
///   at the end of a step that leaves χ·ξ < 0 with the surfaces slipping with the teeth,
///   χ·ẋ_s ≤ 0, so that teeth still being loaded from a stretch their free friction
///   left, μ_free > 0, hold).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    /// Engage on the centres' motion, release on its reversal (numerics revisions 1 and 2).
    #[default]
    Centre,
    /// Engage on the surface slip, release on its reversal: the paper's wording, teeth
    /// frictional or not as the particle "slides parallel or anti-parallel to its tooth
    /// direction at the contact point".
    Slip,
    /// Engage on the surface slip, release once the spring has unloaded.
    OneWay,
    /// Engage on the centres' motion, release once the spring has unloaded.
    CentreHold,
}

impl Rule {
    /// Every rule, in the order tables list them.
    pub const ALL: [Rule; 4] = [Rule::Centre, Rule::Slip, Rule::OneWay, Rule::CentreHold];

    /// Name as used in scene files, campaign files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Rule::Centre => "centre",
            Rule::Slip => "slip",
            Rule::OneWay => "one-way",
            Rule::CentreHold => "centre-hold",
        }
    }

    /// Whether the teeth engage on the surface slip (rotations included) rather than on
    /// the centres' relative motion.
    pub fn engages_on_slip(self) -> bool {
        matches!(self, Rule::Slip | Rule::OneWay)
    }

    /// Whether engaged teeth hold until their spring unloads rather than letting go as
    /// soon as the motion reverses.
    pub fn releases_on_unload(self) -> bool {
        matches!(self, Rule::OneWay | Rule::CentreHold)
    }

    fn is_default(&self) -> bool {
        *self == Rule::Centre
    }
}

impl std::fmt::Display for Rule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Rule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match Rule::ALL.into_iter().find(|r| r.name() == s) {
            Some(r) => Ok(r),
            None => Err(format!(
                "rule: unknown value {s:?}; allowed: centre, slip, one-way, centre-hold"
            )),
        }
    }
}

/// Largest finite friction coefficient accepted (μ beyond it is written as absent, ∞).
pub const MU_MAX: f64 = 1e6;

/// Time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Explicit Euler (the reference code's fast setting).
    Euler,
    /// Midpoint predictor–corrector: two solves per step; second order for smooth motion,
    /// observed first order in dense scenes because contact events are resolved once per
    /// step (docs/bench).
    Midpoint,
    /// Explicit Euler with the normal contact springs linearised implicitly in the solve:
    /// the stiffness k_n ā n n · dt is added to the resistance matrix, so steps are no
    /// longer limited by the spring relaxation time.
    ImplicitSprings,
    /// Explicit Euler with the normal and the tangential contact springs linearised
    /// implicitly (backward Euler on the springs): the tangential spring of a stuck
    /// contact adds dt k_t ā s sᵀ to the resistance matrix, s the map from velocities to
    /// surface slip, so its force is that of the stretch at the end of the step. The
    /// explicit tangential spring oscillates with period two once dt k_t ā exceeds the
    /// pair's tangential resistance (which d_max = 2e-3 does at φ ≥ 0.6); this one does
    /// not (docs/physics-notes.md, "Engagement within the step").
    ImplicitContacts,
    /// Explicit Euler, with the stretch of each stuck contact advanced linearly
    /// implicitly in its own pair's resistance: ξ ← ξ + dt·slip/(1 + dt k_t ā μ), μ the
    /// surface-slip mobility of the pair block with the two particles' drag
    /// (sᵀ M⁻¹ s). Forces stay explicit, so the consistent decision stays exact; the
    /// local factor removes the period-two overshoot of the stretch (μ bounds the network's
    /// own slip mobility from above, so the update is monotone). First order, and the plain
    /// Euler update as dt → 0.
    ImplicitStretch,
}

impl Integrator {
    /// The default integrator of a model: explicit Euler for smooth particles, and
    /// [`Integrator::ImplicitStretch`] for every model with tangential springs. The
    /// explicit tangential spring oscillates with period two at d_max = 2e-3: for the
    /// ratchets that corrupts the stick/slide decision (docs/bench/events.md); with
    /// finite friction the oscillating spring keeps hitting its Coulomb cone and slides,
    /// and μ = 1 at φ = 0.75 gave η = 48 (Euler, 94 % of stuck steps reversing their slip)
    /// against 407 ± 26 (implicit-stretch, 2 % reversing) and 425 ± 31 (implicit-stretch
    /// at d_max = 5e-4), one seed, N = 500 (docs/results/rules.md). Gear-like particles
    /// were Euler until this change (five seeds at φ = 0.70: Euler −1.3σ₅,
    /// implicit-stretch +0.6σ₅ against the fine-step reference, at 0.81× the CPU).
    /// Scenes record their integrator, so stored runs keep what they ran with.
    pub fn default_for(model: Model) -> Integrator {
        match model {
            Model::Smooth => Integrator::Euler,
            Model::Gear | Model::Coulomb | Model::RatchetCw | Model::RatchetCcw => {
                Integrator::ImplicitStretch
            }
        }
    }

    /// Every integrator, in the order the benchmarks list them.
    pub const ALL: [Integrator; 5] = [
        Integrator::Euler,
        Integrator::Midpoint,
        Integrator::ImplicitSprings,
        Integrator::ImplicitContacts,
        Integrator::ImplicitStretch,
    ];

    /// Name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Midpoint => "midpoint",
            Integrator::ImplicitSprings => "implicit-springs",
            Integrator::ImplicitContacts => "implicit-contacts",
            Integrator::ImplicitStretch => "implicit-stretch",
        }
    }
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match Integrator::ALL.into_iter().find(|i| i.name() == s) {
            Some(i) => Ok(i),
            None => Err(format!(
                "integrator: unknown value {s:?}; allowed: euler, midpoint, implicit-springs, implicit-contacts, implicit-stretch"
            )),
        }
    }
}

/// When a ratchet contact's stick/slide decision is taken (PHYSICS.md §3.2: "the engaged
/// set should be consistent with the velocities it produces within a step").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Events {
    /// Numerics revision 1: the decision uses the velocities of the previous step and a
    /// switch resets the stretch. An engaged contact whose own spring reverses the
    /// relative motion is released one step late and re-engaged one step late, so at the
    /// step sizes in use it chatters with lifetimes of one or two steps and carries a
    /// step-dependent fraction of its force (docs/physics-notes.md, "Engagement within
    /// the step").
    Lagged,
    /// Numerics revision 2 (the default): the decision is taken with the velocities the
    /// step itself produces. Free contacts whose motion engages the teeth engage at once;
    /// an engaged contact whose full spring would reverse its decision variable χ·w is
    /// held on the switching surface χ·w = 0 by the fraction α ∈ [0, 1] of its spring
    /// that keeps it there (a Filippov sliding mode; A. F. Filippov, *Differential
    /// Equations with Discontinuous Righthand Sides*, Kluwer 1988, §2.4), and lets go
    /// only when even α = 0 leaves χ·w ≤ 0. The factorisation is reused for the extra
    /// solves.
    Consistent,
}

impl Events {
    /// Every mode, oldest first.
    pub const ALL: [Events; 2] = [Events::Lagged, Events::Consistent];

    /// Name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Events::Lagged => "lagged",
            Events::Consistent => "consistent",
        }
    }

    /// What scenes stored before the field existed used.
    pub const LEGACY: Events = Events::Lagged;

    /// The numerics revision this mode belongs to: 1 lagged, 2 consistent.
    pub fn revision(self) -> u32 {
        match self {
            Events::Lagged => 1,
            Events::Consistent => 2,
        }
    }
}

impl std::fmt::Display for Events {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Events {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match Events::ALL.into_iter().find(|e| e.name() == s) {
            Some(e) => Ok(e),
            None => Err(format!(
                "events: unknown value {s:?}; allowed: lagged, consistent"
            )),
        }
    }
}

/// The numerics revision of the current defaults. Revision 1 took ratchet decisions with
/// the previous step's velocities; revision 2 takes them consistently within the step.
pub const NUMERICS_REVISION: u32 = 2;

/// Numerical parameters; `Default` gives the documented defaults (lengths in units of the
/// small radius a, times in 1/|ṡ|, stiffnesses in F0/a with F0 = 6πη0a²|ṡ|).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Lubrication regularisation δ in c = 1/(ĥ + δ). Default 1e-3.
    pub delta: f64,
    /// Lubrication cut-off ĥ_max on the reduced gap. Default 0.5.
    pub h_max: f64,
    /// Normal spring constant k_n; `None` picks the table of [`default_stiffness`].
    pub kn: Option<f64>,
    /// Tangential spring constant k_t; `None` picks the table of [`default_stiffness`].
    pub kt: Option<f64>,
    /// Normal dashpot relaxation time τ_n; squeeze coefficient at contact is 4 k_n τ_n,
    /// or 1/δ when τ_n = 0. Default 1e-3 (the reference runs).
    pub tau_n: f64,
    /// Step control: the largest displacement per step (relative to the flow), in a.
    /// Default 2e-3.
    pub d_max: f64,
    /// Time integrator. `Numerics::default()` says explicit Euler; scenes built for a
    /// model ([`Scene::new`], campaigns and `oddflow run` that do not name one) take
    /// [`Integrator::default_for`] the model.
    pub integrator: Integrator,
    /// Strain between two stress samples. Default 0.01.
    pub sample_every: f64,
    /// Extra distance (in a) beyond the interaction range kept in the neighbour list and
    /// the matrix pattern, so the pattern (and its symbolic analysis) is reused until a
    /// particle has moved half of it. Default 0.1 (measured at N = 3000: a 0.4 skin saves
    /// symbolic analyses but costs more in fill than it saves, 25 % slower per step).
    pub skin: f64,
    /// When ratchet contacts decide to stick or slide. Default `consistent` (numerics
    /// revision 2). Scenes stored by a store before the field existed were run with
    /// `lagged` (revision 1): read them with [`Scene::from_stored_json`].
    pub events: Events,
}

impl Numerics {
    /// The numerics revision these settings belong to: 1 for the lagged ratchet decision,
    /// 2 for the decision consistent within the step.
    pub fn revision(&self) -> u32 {
        self.events.revision()
    }
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            delta: 1e-3,
            h_max: 0.5,
            kn: None,
            kt: None,
            tau_n: 1e-3,
            d_max: 2e-3,
            integrator: Integrator::Euler,
            sample_every: 0.01,
            skin: 0.1,
            events: Events::Consistent,
        }
    }
}

/// Default (k_n, k_t) for a model at φ: the reference runs' choice (PHYSICS.md §3.2),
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
    /// Total strain |ṡ| t of the run.
    pub strain: f64,
    /// Strain where averaging starts (default 3).
    #[serde(default = "default_average_from")]
    pub average_from: f64,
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

fn default_average_from() -> f64 {
    3.0
}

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
            average_from: 3.0,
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
        range("strain", self.strain, 0.0, 1e5, true)?;
        range("average_from", self.average_from, 0.0, 1e5, false)?;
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
            self.rule == Rule::Centre && free == 0.0 || self.numerics.events == Events::Consistent;
        if !default_rule_or_consistent {
            return Err(format!(
                "numerics.events = {}: rule = {}, mu_free = {free} need events = \"consistent\"",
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

    /// A scene from the canonical JSON a store kept: a scene stored before numerics
    /// revision 2 has no `numerics.events` and was run with [`Events::LEGACY`], while a
    /// scene file or campaign written by hand that leaves it out takes today's default.
    pub fn from_stored_json(text: &str) -> Result<Scene, serde_json::Error> {
        let mut v: serde_json::Value = serde_json::from_str(text)?;
        if let Some(n) = v.get_mut("numerics").and_then(|n| n.as_object_mut()) {
            n.entry("events")
                .or_insert_with(|| serde_json::Value::from(Events::LEGACY.name()));
        }
        serde_json::from_value(v)
    }

    /// The rate sign as a float, ṡ/|ṡ|.
    pub fn rate_sign(&self) -> f64 {
        f64::from(self.rate)
    }
}
