//! The choices of the numerical scheme: the integrator, when ratchet contacts decide
//! (events), the stretch relaxation of implicit-stretch and the step control.

use super::kinds::Model;
use serde::{Deserialize, Serialize};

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
