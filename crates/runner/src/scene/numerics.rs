//! The numerical parameters of a scene: integrators, the engagement decision's timing
//! (events), and the numerics revision that labels every result.

use super::kinds::Model;
use serde::{Deserialize, Serialize};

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
    /// not (docs/physics.md §6.2).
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

/// When a ratchet contact's stick/slide decision is taken (docs/physics.md §3.2: "the engaged
/// set should be consistent with the velocities it produces within a step").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Events {
    /// Numerics revision 1: the decision uses the velocities of the previous step and a
    /// switch resets the stretch. An engaged contact whose own spring reverses the
    /// relative motion is released one step late and re-engaged one step late, so at the
    /// step sizes in use it chatters with lifetimes of one or two steps and carries a
    /// step-dependent fraction of its force (docs/physics.md §6.2).
    Lagged,
    /// Numerics revision 2: the decision is taken with the velocities the
    /// step itself produces. Free contacts whose motion engages the teeth engage at once;
    /// an engaged contact whose full spring would reverse its decision variable χ·w is
    /// held on the switching surface χ·w = 0 by the fraction α ∈ [0, 1] of its spring
    /// that keeps it there (a Filippov sliding mode; A. F. Filippov, *Differential
    /// Equations with Discontinuous Righthand Sides*, Kluwer 1988, §2.4), and lets go
    /// only when even α = 0 leaves χ·w ≤ 0. The factorisation is reused for the extra
    /// solves, one per contact held, at most 64 a step: a step with more candidates
    /// holds none (at N = 3000, 99.5 % of the steps).
    Consistent,
    /// Numerics revision 3 (the default): the decision of [`Events::Consistent`] without
    /// its cap. While a step's candidates fit in 64 columns the box problem is solved as
    /// revision 2 solves it; beyond, by refinement on the step's factorisation, reusing
    /// the responses of the held contacts from earlier steps of a block. The held
    /// fractions are those of the box problem to the decision tolerance either way
    /// (docs/physics.md §3.2).
    Refined,
}

impl Events {
    /// Every mode, oldest first.
    pub const ALL: [Events; 3] = [Events::Lagged, Events::Consistent, Events::Refined];

    /// Name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Events::Lagged => "lagged",
            Events::Consistent => "consistent",
            Events::Refined => "refined",
        }
    }

    /// What scenes stored before the field existed used.
    pub const LEGACY: Events = Events::Lagged;

    /// The numerics revision this mode belongs to: 1 lagged, 2 consistent, 3 refined.
    pub fn revision(self) -> u32 {
        match self {
            Events::Lagged => 1,
            Events::Consistent => 2,
            Events::Refined => 3,
        }
    }

    /// Whether the decision is taken with the velocities the step itself produces
    /// (revisions 2 and 3).
    pub fn consistent(self) -> bool {
        self != Events::Lagged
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
                "events: unknown value {s:?}; allowed: lagged, consistent, refined"
            )),
        }
    }
}

/// The local relaxation factor of the implicit-stretch advance ξ ← ξ + dt·slip·f(x),
/// x = dt k_t ā μ the stiffness of the contact's spring over the step against its pair's
/// surface-slip mobility μ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Relaxation {
    /// f = 1/(1 + x), the linearly implicit (backward Euler) factor (revisions 1 and 2).
    /// At d_max = 2e-3 it leaves ratchet II's λ/η 20 % low (0.0807 ± 0.0043 against
    /// 0.1005 ± 0.0081 converged, five seeds, docs/bench/ratchet.md).
    Linear,
    /// f = (1 − e⁻ˣ)/x, the exact solution of the local linear relaxation over the step
    /// (an exponential integrator; M. Hochbruck and A. Ostermann, "Exponential
    /// integrators", Acta Numerica 19, 2010): the same as dt → 0, and no error of its own
    /// where x is large (numerics revision 3, the default). At d_max = 2e-3 it brings
    /// ratchet II's λ/η onto the converged value (0.1014 ± 0.0033, and 0.1071 ± 0.0031
    /// at 1e-3; docs/bench/ratchet.md §3).
    Exponential,
}

impl Relaxation {
    /// Every factor, oldest first.
    pub const ALL: [Relaxation; 2] = [Relaxation::Linear, Relaxation::Exponential];

    /// What scenes stored before the field existed used.
    pub const LEGACY: Relaxation = Relaxation::Linear;

    /// Whether this is [`Relaxation::LEGACY`] (left out of the canonical JSON, so that
    /// the scenes of earlier revisions keep their hashes).
    pub fn is_legacy(&self) -> bool {
        *self == Relaxation::LEGACY
    }

    /// Name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Relaxation::Linear => "linear",
            Relaxation::Exponential => "exponential",
        }
    }

    /// The numerics revision this factor brings: 3 for the exponential one (the linear
    /// one is that of every earlier revision).
    pub fn revision(self) -> u32 {
        match self {
            Relaxation::Linear => 1,
            Relaxation::Exponential => 3,
        }
    }
}

impl std::fmt::Display for Relaxation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Relaxation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match Relaxation::ALL.into_iter().find(|r| r.name() == s) {
            Some(r) => Ok(r),
            None => Err(format!(
                "relaxation: unknown value {s:?}; allowed: linear, exponential"
            )),
        }
    }
}

/// What sets the length of a step (docs/bench/step_control.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepControl {
    /// Numerics revisions 1 to 4 (the default up to revision 4): dt = d_max / max(1,
    /// max_p |U'_p|, max |slip|), the fastest particle's non-affine speed and the fastest
    /// surface slip of an active contact. Its steps per strain grow with N (the extreme
    /// value of the rattlers' speeds) while the stress, an average over pairs, does not
    /// follow them.
    #[default]
    Fastest,
    /// Numerics revision 3: dt = d_max / max(1, s), s the root mean square over the
    /// interacting pairs (active contacts and lubricated gaps within the cut-off) of their
    /// relative normal velocity and the surface slip of contacts that carry a spring, the
    /// rates at which overlaps, gaps and stretches change; capped where safety needs it,
    /// pair by pair (no closing pair covers more than a quarter of its room to the overlap
    /// bound in one step) and particle by particle (no particle moves more than a quarter
    /// of the neighbour skin in one step). A particle without an interacting pair enters
    /// only the skin cap.
    PairRms,
    /// Numerics revision 4: dt from the step's own error, the embedded estimate of explicit
    /// Euler against Heun's method on the quantities the stress depends on (the gaps,
    /// overlaps and stretches of the interacting pairs), in a root-mean-square norm over
    /// the pairs, held at [`Numerics::tolerance`] by a PI controller; with the caps of
    /// `pair-rms` and one on the affine flow's stretch of the neighbour list
    /// (docs/bench/step_control.md).
    Error,
    /// Numerics revision 5 (the default): as `error`, but the norm is the stress's: each
    /// pair's local error in its gap, overlap and stretch is weighted by how much the
    /// pair's force changes with it, and the sum over pairs is taken relative to the sum
    /// of the pairs' force dipoles, so that [`Numerics::tolerance`] is a relative error of
    /// the stress per step and each pair counts by its share of the stress.
    Stress,
}

impl StepControl {
    /// Every control, oldest first.
    pub const ALL: [StepControl; 4] = [
        StepControl::Fastest,
        StepControl::PairRms,
        StepControl::Error,
        StepControl::Stress,
    ];

    /// What scenes stored before the field existed used.
    pub const LEGACY: StepControl = StepControl::Fastest;

    /// Name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            StepControl::Fastest => "fastest",
            StepControl::PairRms => "pair-rms",
            StepControl::Error => "error",
            StepControl::Stress => "stress",
        }
    }

    /// The numerics revision this control belongs to: 1 fastest (the control of
    /// revisions 1 and 2 alike, so that it leaves a scene's revision to its events), 3
    /// pair-rms, 4 error, 5 stress.
    pub fn revision(self) -> u32 {
        match self {
            StepControl::Fastest => 1,
            StepControl::PairRms => 3,
            StepControl::Error => 4,
            StepControl::Stress => 5,
        }
    }

    /// Whether the step is planned by a controller on the step's error estimate (and the
    /// control keeps a [`Numerics::tolerance`] and a memory from step to step).
    pub fn by_error(self) -> bool {
        matches!(self, StepControl::Error | StepControl::Stress)
    }

    /// The tolerance used when a scene names none, and the largest one allowed.
    pub fn tolerance_default_and_max(self) -> (f64, f64) {
        match self {
            StepControl::Stress => (STRESS_TOLERANCE, 0.1),
            _ => (ERROR_TOLERANCE, 0.01),
        }
    }

    /// Whether this is [`StepControl::LEGACY`] (left out of the canonical JSON, so that
    /// scenes that run with it keep their job hashes).
    pub fn is_legacy(&self) -> bool {
        *self == Self::LEGACY
    }
}

impl std::fmt::Display for StepControl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for StepControl {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match StepControl::ALL.into_iter().find(|c| c.name() == s) {
            Some(c) => Ok(c),
            None => Err(format!(
                "step_control: unknown value {s:?}; allowed: fastest, pair-rms, error, stress"
            )),
        }
    }
}

/// The numerics revision of the current defaults. Revision 1 took ratchet decisions with
/// the previous step's velocities; revision 2 takes them consistently within the step;
/// revision 3 holds without a cap ([`Events::Refined`]) and advances the stretches with
/// the exact local relaxation ([`Relaxation::Exponential`]); the step control by the
/// pairs' rates ([`StepControl::PairRms`]) is a revision-3 option, the control by the
/// step's error ([`StepControl::Error`]) a revision-4 one; revision 5 (the default) sets
/// the step by the stress's error ([`StepControl::Stress`]).
pub const NUMERICS_REVISION: u32 = 5;

/// The tolerance of [`StepControl::Error`] when a scene names none: the root mean square
/// over the interacting pairs of the local error one step makes in their gaps and
/// stretches, in a. At 1.5e-5 smooth disks at φ = 0.70, N = 500, take about as many steps
/// per strain (1047) as `pair-rms` at d_max = 1e-3 (docs/bench/step_control.md).
pub const ERROR_TOLERANCE: f64 = 1.5e-5;

/// The tolerance of [`StepControl::Stress`] when a scene names none: the local error one
/// step makes in the stress, relative to the sum of the pairs' force dipoles. At 2e-3 the
/// five-seed values of smooth and gear-like particles (both flows at φ = 0.70 and 0.75,
/// and below jamming) are as close to their fine-step references as those of revision 4's
/// default (χ² 20.3 against 18.4 over 24 values) with 0.62–0.87× its steps per strain;
/// at 3e-3 gear-like η at φ = 0.75 is 2.9σ low (docs/bench/step_control.md).
pub const STRESS_TOLERANCE: f64 = 2e-3;

/// Numerical parameters; `Default` gives the documented defaults (lengths in units of the
/// small radius a, times in 1/|ṡ|, stiffnesses in F0/a with F0 = 6πη0a²|ṡ|).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NumericsInput")]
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
    /// Step control: the largest displacement per step (relative to the flow), in a, under
    /// `fastest` and `pair-rms`; the first step under `error` and `stress`. Default 2e-3.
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
    /// When ratchet contacts decide to stick or slide. Default `refined` (numerics
    /// revision 3; `consistent` is revision 2). Scenes stored by a store before the field existed were run with
    /// `lagged` (revision 1): read them with [`Scene::from_stored_json`].
    pub events: Events,
    /// The local relaxation factor of [`Integrator::ImplicitStretch`]'s stretch advance.
    /// Default `exponential` (revision 3); `linear`, that of revisions 1 and 2, is left
    /// out of the canonical JSON, so that their scenes keep their job hashes.
    #[serde(skip_serializing_if = "Relaxation::is_legacy")]
    pub relaxation: Relaxation,
    /// What sets the length of a step. Default `stress` (revision 5); `fastest`, that of
    /// revisions 1 to 4, is left out of the canonical JSON, so that their scenes keep their
    /// job hashes. `pair-rms` belongs to revision 3, `error` to revision 4.
    #[serde(skip_serializing_if = "StepControl::is_legacy")]
    pub step_control: StepControl,
    /// The tolerance of [`StepControl::Error`] on the local error of a step (in a), or of
    /// [`StepControl::Stress`] on its relative error in the stress; `None` is
    /// [`ERROR_TOLERANCE`] or [`STRESS_TOLERANCE`], and is left out of the canonical JSON.
    /// Read by no other control.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

impl Numerics {
    /// The settings of published numerics revision `n` ([`PRESETS`]) over the documented
    /// defaults of every other field.
    pub fn at_revision(n: u32) -> Result<Numerics, String> {
        let p = Preset::of(n)?;
        Ok(Numerics {
            events: p.events,
            relaxation: p.relaxation,
            step_control: p.step_control,
            tolerance: None,
            ..Numerics::default()
        })
    }

    /// The published revision these settings are, `None` when they are custom: the latest
    /// revision of [`PRESETS`] whose decision, step control and (where they act) stretch
    /// relaxation and tolerance they carry. The relaxation acts only with
    /// [`Integrator::ImplicitStretch`], the tolerance only under a control by the error
    /// (a tolerance equal to the control's default is that default). The resolution
    /// (d_max, the integrator, the sampling) and the model's parameters (δ, k_n, k_t,
    /// τ_n) are not part of a revision.
    pub fn revision(&self) -> Option<u32> {
        let tolerance_is_default = self
            .tolerance
            .is_none_or(|t| t == self.step_control.tolerance_default_and_max().0);
        let relaxation_acts = self.integrator == Integrator::ImplicitStretch;
        PRESETS
            .iter()
            .rev()
            .find(|p| {
                p.events == self.events
                    && p.step_control == self.step_control
                    && (!relaxation_acts || p.relaxation == self.relaxation)
                    && (!self.step_control.by_error() || tolerance_is_default)
            })
            .map(|p| p.revision)
    }

    /// The latest revision any one of these settings comes from (1 lagged, 2 consistent, 3
    /// refined; 3 exponential relaxation; 3 pair-rms, 4 error, 5 stress): what the cost of
    /// a step follows, by which cost estimates group runs. Not a label: custom settings
    /// have one too ([`Numerics::revision`]).
    pub fn latest_part_revision(&self) -> u32 {
        self.events
            .revision()
            .max(self.relaxation.revision())
            .max(self.step_control.revision())
    }

    /// The revision as reports print it: its number, or `custom`.
    pub fn revision_label(&self) -> String {
        self.revision()
            .map_or_else(|| CUSTOM.to_owned(), |r| r.to_string())
    }

    /// Whether these settings are those of the current revision, [`NUMERICS_REVISION`].
    pub fn is_current(&self) -> bool {
        self.revision() == Some(NUMERICS_REVISION)
    }

    /// Fills in, in the JSON object of stored numerics, the value every field added since
    /// the first revision had before it existed, so that what was stored reads back as
    /// what it ran with ([`Events::LEGACY`], [`Relaxation::LEGACY`],
    /// [`StepControl::LEGACY`]).
    pub fn fill_legacy(numerics: &mut serde_json::Map<String, serde_json::Value>) {
        numerics
            .entry("events")
            .or_insert_with(|| Events::LEGACY.name().into());
        numerics
            .entry("relaxation")
            .or_insert_with(|| Relaxation::LEGACY.name().into());
        numerics
            .entry("step_control")
            .or_insert_with(|| StepControl::LEGACY.name().into());
    }

    /// The tolerance of the step control by error: the scene's, or the control's default.
    pub fn error_tolerance(&self) -> f64 {
        self.tolerance
            .unwrap_or(self.step_control.tolerance_default_and_max().0)
    }
}

/// How reports name settings that are no published revision ([`Numerics::revision`]).
pub const CUSTOM: &str = "custom";

/// The settings one published numerics revision fixes: the ratchet decision, the
/// stretch relaxation of implicit-stretch and the step control (with its default
/// tolerance).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Preset {
    pub revision: u32,
    pub events: Events,
    pub relaxation: Relaxation,
    pub step_control: StepControl,
}

/// The published numerics revisions, oldest first (docs/physics.md §6). Revision 3 and
/// 4 allowed the step control by the pair rates (`pair-rms`) as an option; it is no
/// revision's own, so a scene with it is custom.
pub const PRESETS: [Preset; 5] = [
    Preset {
        revision: 1,
        events: Events::Lagged,
        relaxation: Relaxation::Linear,
        step_control: StepControl::Fastest,
    },
    Preset {
        revision: 2,
        events: Events::Consistent,
        relaxation: Relaxation::Linear,
        step_control: StepControl::Fastest,
    },
    Preset {
        revision: 3,
        events: Events::Refined,
        relaxation: Relaxation::Exponential,
        step_control: StepControl::Fastest,
    },
    Preset {
        revision: 4,
        events: Events::Refined,
        relaxation: Relaxation::Exponential,
        step_control: StepControl::Error,
    },
    Preset {
        revision: NUMERICS_REVISION,
        events: Events::Refined,
        relaxation: Relaxation::Exponential,
        step_control: StepControl::Stress,
    },
];

impl Preset {
    /// Published revision `n`, or an error naming the range.
    pub fn of(n: u32) -> Result<Preset, String> {
        PRESETS
            .iter()
            .find(|p| p.revision == n)
            .copied()
            .ok_or_else(|| format!("numerics.revision = {n}: allowed: 1 to {NUMERICS_REVISION}"))
    }
}

/// The numerics as a scene file, a campaign file or a store writes them: every field
/// optional, and `revision` to start from a published revision's settings instead of
/// today's defaults ([`Numerics::at_revision`]); the fields given override it.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct NumericsInput {
    revision: Option<u32>,
    delta: Option<f64>,
    h_max: Option<f64>,
    kn: Option<f64>,
    kt: Option<f64>,
    tau_n: Option<f64>,
    d_max: Option<f64>,
    integrator: Option<Integrator>,
    sample_every: Option<f64>,
    skin: Option<f64>,
    events: Option<Events>,
    relaxation: Option<Relaxation>,
    step_control: Option<StepControl>,
    tolerance: Option<f64>,
}

impl TryFrom<NumericsInput> for Numerics {
    type Error = String;
    fn try_from(i: NumericsInput) -> Result<Self, String> {
        let base = match i.revision {
            Some(n) => Numerics::at_revision(n)?,
            None => Numerics::default(),
        };
        Ok(Numerics {
            delta: i.delta.unwrap_or(base.delta),
            h_max: i.h_max.unwrap_or(base.h_max),
            kn: i.kn.or(base.kn),
            kt: i.kt.or(base.kt),
            tau_n: i.tau_n.unwrap_or(base.tau_n),
            d_max: i.d_max.unwrap_or(base.d_max),
            integrator: i.integrator.unwrap_or(base.integrator),
            sample_every: i.sample_every.unwrap_or(base.sample_every),
            skin: i.skin.unwrap_or(base.skin),
            events: i.events.unwrap_or(base.events),
            relaxation: i.relaxation.unwrap_or(base.relaxation),
            step_control: i.step_control.unwrap_or(base.step_control),
            tolerance: i.tolerance.or(base.tolerance),
        })
    }
}

/// Which scheme settings an input named explicitly (a flag, or a key of a file's
/// numerics), for [`Numerics::check_given`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Given {
    pub events: bool,
    pub relaxation: bool,
    pub tolerance: bool,
}

impl Given {
    /// The keys named in a file's numerics table (JSON object).
    pub fn keys(numerics: Option<&serde_json::Value>) -> Given {
        let has = |k: &str| numerics.and_then(|n| n.get(k)).is_some();
        Given {
            events: has("events"),
            relaxation: has("relaxation"),
            tolerance: has("tolerance"),
        }
    }
}

impl Numerics {
    /// Refuses, by name, a setting given explicitly that acts on none of `models` under
    /// these numerics (`integrators` the integrator each model runs with): `events` where
    /// no model switches (only the ratchets do), `relaxation` where no model advances its
    /// stretches by implicit-stretch, `tolerance` under a step control that is not by the
    /// error. Such a setting would change nothing but the job hash.
    pub fn check_given(
        &self,
        given: Given,
        models: &[(super::kinds::Model, Integrator)],
    ) -> Result<(), String> {
        let names = |f: &dyn Fn(&(super::kinds::Model, Integrator)) -> String| {
            let mut v: Vec<String> = models.iter().map(f).collect();
            v.dedup();
            v.join(", ")
        };
        if given.events && !models.iter().any(|(m, _)| m.ratchet()) {
            return Err(format!(
                "numerics.events = {}: only for the ratchets, whose contacts switch (model = {})",
                self.events,
                names(&|(m, _)| m.to_string())
            ));
        }
        if given.relaxation
            && !models
                .iter()
                .any(|(_, i)| *i == Integrator::ImplicitStretch)
        {
            return Err(format!(
                "numerics.relaxation = {}: only with integrator = implicit-stretch (integrator = {})",
                self.relaxation,
                names(&|(_, i)| i.to_string())
            ));
        }
        if given.tolerance && !self.step_control.by_error() {
            return Err(format!(
                "numerics.tolerance: only with step_control = error or stress (step_control = {})",
                self.step_control
            ));
        }
        Ok(())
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
            events: Events::Refined,
            relaxation: Relaxation::Exponential,
            step_control: StepControl::Stress,
            tolerance: None,
        }
    }
}
