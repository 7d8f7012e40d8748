//! The numerics flags of `oddflow run`: a published revision to start from, then each
//! setting over it, and the refusal of a setting that acts on nothing in the scene.

use clap::Args;
use oddflow_runner::{Events, Given, Integrator, Numerics, Relaxation, Scene, StepControl};

/// The numerics flags (flattened into `oddflow run`'s).
#[derive(Args, Debug)]
pub(crate) struct NumericsArgs {
    /// Normal stiffness k_n (default: the table of the reference runs).
    #[arg(long, allow_hyphen_values = true)]
    kn: Option<f64>,
    /// Tangential stiffness k_t.
    #[arg(long, allow_hyphen_values = true)]
    kt: Option<f64>,
    /// Step control d_max (largest displacement per step under fastest and pair-rms; the
    /// first step under error and stress).
    #[arg(long, allow_hyphen_values = true)]
    d_max: Option<f64>,
    /// Start from the settings of a published numerics revision (1 to 5; default: the
    /// current one, 5): its ratchet decision, stretch relaxation and step control. The
    /// flags below override it, and a scene whose settings are no revision's is reported
    /// as `custom`.
    #[arg(long, allow_hyphen_values = true)]
    numerics_revision: Option<i128>,
    /// Integrator: euler, midpoint, implicit-springs, implicit-contacts, implicit-stretch
    /// (default: euler for smooth particles, implicit-stretch for every frictional model).
    #[arg(long)]
    integrator: Option<String>,
    /// When ratchet contacts decide to stick or slide: refined (within the step, no cap
    /// on the contacts held; numerics revision 3, the default), consistent (within the
    /// step, at most 64 held a step; revision 2) or lagged (previous step's velocities,
    /// revision 1).
    #[arg(long)]
    events: Option<String>,
    /// Local relaxation factor of the implicit-stretch advance: exponential (numerics
    /// revision 3, the default) or linear (revisions 1 and 2).
    #[arg(long)]
    relaxation: Option<String>,
    /// What sets the step: stress (the step's error estimate in the stress's norm, held at
    /// --tolerance; numerics revision 5, the default), fastest (the fastest particle,
    /// revisions 1 to 4), pair-rms (the pair rates, revision 3) or error (the step's error
    /// estimate over the pairs, revision 4).
    #[arg(long)]
    step_control: Option<String>,
    /// Tolerance of the error step control on the local error of a step: for error, the
    /// root mean square over the interacting pairs, in a (default 1.5e-5, at most 0.01);
    /// for stress, the stress's error relative to its scale (default 2e-3, at most 0.1).
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
    /// Lubrication regularisation δ.
    #[arg(long, allow_hyphen_values = true)]
    delta: Option<f64>,
    /// Normal dashpot relaxation time τ_n (0: squeeze coefficient 1/δ at contact).
    #[arg(long, allow_hyphen_values = true)]
    tau_n: Option<f64>,
    /// Strain between stress samples.
    #[arg(long, allow_hyphen_values = true)]
    sample_every: Option<f64>,
}

impl NumericsArgs {
    /// The flags over the scene's numerics (a revision first, then each setting); without an integrator from a flag or the
    /// scene file, the model's default.
    pub(crate) fn apply(&self, scene: &mut Scene, integrator_given: bool) -> anyhow::Result<()> {
        let n = &mut scene.numerics;
        if let Some(r) = self.numerics_revision {
            let preset = u32::try_from(r)
                .ok()
                .and_then(|r| Numerics::at_revision(r).ok())
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "numerics-revision: {r} is not a published revision; allowed: 1 to {}",
                        oddflow_runner::NUMERICS_REVISION
                    )
                })?;
            n.events = preset.events;
            n.relaxation = preset.relaxation;
            n.step_control = preset.step_control;
            n.tolerance = None;
        }
        n.kn = self.kn.or(n.kn);
        n.kt = self.kt.or(n.kt);
        if let Some(v) = self.d_max {
            n.d_max = v;
        }
        if let Some(v) = self.delta {
            n.delta = v;
        }
        if let Some(v) = self.tolerance {
            n.tolerance = Some(v);
        }
        if let Some(v) = self.tau_n {
            n.tau_n = v;
        }
        if let Some(v) = self.sample_every {
            n.sample_every = v;
        }
        if let Some(i) = &self.integrator {
            n.integrator = i.parse::<Integrator>().map_err(anyhow::Error::msg)?;
        } else if !integrator_given {
            n.integrator = Integrator::default_for(scene.model);
        }
        if let Some(e) = &self.events {
            n.events = e.parse::<Events>().map_err(anyhow::Error::msg)?;
        }
        if let Some(r) = &self.relaxation {
            n.relaxation = r.parse::<Relaxation>().map_err(anyhow::Error::msg)?;
        }
        if let Some(c) = &self.step_control {
            n.step_control = c.parse::<StepControl>().map_err(anyhow::Error::msg)?;
        }
        Ok(())
    }

    /// Refuses a setting named by a flag or the scene file (`in_file`) that acts on
    /// nothing in `scene` ([`Numerics::check_given`]).
    pub(crate) fn check(&self, scene: &Scene, in_file: Given) -> anyhow::Result<()> {
        let given = Given {
            events: in_file.events || self.events.is_some(),
            relaxation: in_file.relaxation || self.relaxation.is_some(),
            tolerance: in_file.tolerance || self.tolerance.is_some(),
        };
        scene
            .numerics
            .check_given(given, &[(scene.model, scene.numerics.integrator)])
            .map_err(anyhow::Error::msg)
    }
}
