//! The numerical parameters of a scene: integrators, the engagement decision's timing
//! (events), and the numerics revision that labels every result.

pub use super::scheme::{
    ERROR_TOLERANCE, Events, Integrator, Relaxation, STRESS_TOLERANCE, StepControl,
};
use serde::{Deserialize, Serialize};

/// Largest finite friction coefficient accepted (μ beyond it is written as absent, ∞).
pub const MU_MAX: f64 = 1e6;

/// The numerics revision of the current defaults. Revision 1 took ratchet decisions with
/// the previous step's velocities; revision 2 takes them consistently within the step;
/// revision 3 holds without a cap ([`Events::Refined`]) and advances the stretches with
/// the exact local relaxation ([`Relaxation::Exponential`]); the step control by the
/// pairs' rates ([`StepControl::PairRms`]) is a revision-3 option, the control by the
/// step's error ([`StepControl::Error`]) a revision-4 one; revision 5 (the default) sets
/// the step by the stress's error ([`StepControl::Stress`]).
pub const NUMERICS_REVISION: u32 = 5;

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
