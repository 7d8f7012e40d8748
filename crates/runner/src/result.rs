//! What a run returns: steady-state means in the units and conventions of docs/physics.md, and
//! the run's errors.

use serde::{Deserialize, Serialize};

/// Steady-state summary of one run. Stress-like fields are in units of η0|ṡ|, so `eta` is
/// the relative viscosity η/η0. Means are over strain `average_from` … `strain`, the
/// production window ([`SteadyState`] says how it was chosen and whether it is steady);
/// standard errors are √(s² g/n) with g each observable's statistical inefficiency there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// η/η0 = σ:D̂/(2ṡ).
    pub eta: f64,
    /// Standard error of `eta`.
    pub eta_se: f64,
    /// λ/η0 = σ:Ĝ/(2ṡ).
    pub lambda: f64,
    /// Standard error of `lambda`.
    pub lambda_se: f64,
    /// Mean of λ/η over samples.
    pub lambda_over_eta: f64,
    /// Standard error of `lambda_over_eta`.
    pub lambda_over_eta_se: f64,
    /// Reorientation angle θ = ½ atan2(λ, η) of the means, in radians.
    pub theta: f64,
    /// N1 = σ_xx − σ_yy (shear only).
    pub n1: Option<f64>,
    /// Ψ1 = N1/|ṡ| = 2 sgn(ṡ) λ (shear only).
    pub psi1: Option<f64>,
    /// Particle pressure p = −(σ_xx + σ_yy)/2.
    pub p: f64,
    /// Mean σ_xx.
    pub sxx: f64,
    /// Mean σ_xy.
    pub sxy: f64,
    /// Mean σ_yy.
    pub syy: f64,
    /// Coordination number Z = 2 (contacts)/N.
    pub z: f64,
    /// Fraction of contacts that stick (frictional); 0 for smooth, 1 for gear.
    pub stuck_fraction: f64,
    /// Largest overlap −h over the averaging window, in a.
    pub max_overlap: f64,
    /// Largest tangential stretch |ξ| over the averaging window, in a.
    pub max_stretch: f64,
    /// Normal spring constant used.
    pub kn: f64,
    /// Tangential spring constant used.
    pub kt: f64,
    /// Time steps taken.
    pub steps: u64,
    /// Strain reached.
    pub strain: f64,
    /// Strain where averaging started.
    pub average_from: f64,
    /// Number of stress samples in the average.
    pub samples: u64,
    /// Wall-clock seconds of this process's part of the run.
    pub wall_seconds: f64,
    /// Engagement statistics of frictional contacts over the averaging window (gear and
    /// ratchets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engagement: Option<EngagementSummary>,
    /// Contact fabric F = ⟨n n⟩ projected on the flow: F:D̂/sgn(ṡ), negative when
    /// contacts gather along the compression axis (mean over the window; 0 without
    /// contacts).
    #[serde(default)]
    pub fabric_d: f64,
    /// F:Ĝ/sgn(ṡ): the fabric's rotation off the compression axis, odd under a
    /// reflection like λ.
    #[serde(default)]
    pub fabric_g: f64,
    /// Where the production window starts, how it was chosen, how many independent samples
    /// it holds and whether it is steady. Absent in results stored before it existed
    /// (steady: unknown).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_state: Option<SteadyState>,
    /// The time-averaged stress split by source over the production window; the parts
    /// sum to the total (docs/physics.md §4.1). Absent in results stored before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stress_by_source: Option<crate::StressBySource>,
    /// ⟨Ω − Ω∞⟩ by size over the window, in units of |ṡ|.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_spin: Option<crate::MeanSpin>,
    /// The antisymmetric part of the contact virial over the window (mean and standard
    /// error, units η0|ṡ|), which the symmetrised stress drops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_antisymmetric: Option<oddflow_rheology::Estimate>,
    /// Contacts by the angle of their normal over the production window (from its first
    /// whole strain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts_by_angle: Option<crate::ContactsByAngle>,
    /// The run's time series (not part of the JSON summary; a campaign stores it as a blob).
    #[serde(skip)]
    pub series: Option<crate::TimeSeries>,
}

/// The production window of a run and its checks (docs/physics.md §5.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyState {
    /// Strain of the window's first sample.
    pub from_strain: f64,
    /// How it was chosen: `detected` (from η, λ and Z) or `average_from` (explicit).
    pub window: String,
    /// Largest statistical inefficiency g of η, λ and Z on the window, in samples.
    pub statistical_inefficiency: f64,
    /// Samples in the window over that g.
    pub effective_samples: f64,
    /// Whether the window passed the stationarity checks.
    pub steady: bool,
    /// Why it did not (empty when steady).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub reason: String,
    /// What ended the run: `strain` (a fixed strain), `target` (automatic length, steady
    /// with the target error met) or `max_strain` (automatic length, limit reached first).
    pub ended_by: String,
    /// The target relative standard error of η of a run of automatic length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_se: Option<f64>,
    /// Relative standard error of η over the window.
    pub eta_relative_se: f64,
    /// Each deciding observable's start, inefficiency and halves test.
    pub observables: Vec<ObservableSteady>,
}

/// One observable's part in the steady-state decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservableSteady {
    /// `eta`, `lambda` or `z`.
    pub name: String,
    /// The start this observable alone would have chosen.
    pub from_strain: f64,
    /// Its statistical inefficiency on the common window, in samples.
    pub statistical_inefficiency: f64,
    /// Difference of the window's halves' means, in standard errors.
    pub halves_z: f64,
}

/// How long ratchet teeth stay engaged, over the averaging window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngagementSummary {
    /// Engagement episodes that ended in the window.
    pub episodes: u64,
    /// Mean lifetime of an episode, in steps.
    pub lifetime_steps: f64,
    /// Mean lifetime of an episode, in strain.
    pub lifetime_strain: f64,
    /// Episodes ended per particle per unit strain (the release rate).
    pub releases_per_particle_strain: f64,
    /// Fraction of episodes that lasted at most two steps.
    pub short_fraction: f64,
    /// Mean number of contacts held on the switching surface per step (0 with lagged
    /// decisions).
    pub held_per_step: f64,
    /// Extra triangular solves per step spent on consistency (0 with lagged decisions).
    pub extra_solves_per_step: f64,
    /// Fraction of steps whose consistency iteration hit its cap.
    pub unconverged_fraction: f64,
    /// Fraction of steps of stuck contacts (stuck the step before too) whose surface slip
    /// reversed sign from the step before: near 0 for a resolved trajectory, near 1 for a
    /// tangential spring oscillating at the stability edge of the explicit step.
    #[serde(default)]
    pub slip_reversal_fraction: f64,
    /// Work of the consistency pass's box problems per step, in passes over their matrix
    /// (pivoting iterations and Gauss–Seidel sweeps; over the whole run per step of the
    /// window: a cost indicator).
    #[serde(default)]
    pub pgs_sweeps_per_step: f64,
    /// Episodes by lifetime in steps: entry b counts lifetimes in [2^b, 2^(b+1)).
    pub histogram: Vec<u64>,
}

/// Why a run stopped without a result.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The scene is invalid; the message names the field and the allowed range.
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// The initial configuration could not be generated.
    #[error("initial configuration: {0}")]
    Packing(String),
    /// Numerical failure: NaN, overlap beyond the bound, or solver failure.
    #[error("numerical failure at strain {strain:.6}: {reason}")]
    Diverged {
        /// Strain where it happened.
        strain: f64,
        /// What went wrong.
        reason: String,
    },
    /// Stopped on request (Ctrl-C); a checkpoint was written if one was asked for.
    #[error("interrupted at strain {strain:.6}")]
    Interrupted {
        /// Strain reached.
        strain: f64,
    },
    /// Writing output or checkpoints failed; may pass on retry.
    #[error("I/O: {0}")]
    Io(#[from] std::io::Error),
}

impl RunError {
    /// Whether running the same scene again would fail the same way.
    pub fn is_permanent(&self) -> bool {
        matches!(
            self,
            RunError::InvalidScene(_) | RunError::Packing(_) | RunError::Diverged { .. }
        )
    }
}

/// Progress report passed to the observer every few steps.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Strain reached.
    pub strain: f64,
    /// Total strain of the run.
    pub total: f64,
    /// Steps so far.
    pub steps: u64,
    /// η over the last strain unit of samples (`None` before the first sample).
    pub eta: Option<f64>,
}
