//! The published numerics revisions as presets ([`PRESETS`]), what makes a scene one of
//! them or `custom`, and the numerics as files write them (a `revision` to start from,
//! the fields given overriding it), with the refusal of settings that act on nothing
//! (docs/physics.md §6.2).

use super::kinds::Model;
use super::numerics::{NUMERICS_REVISION, Numerics};
use super::scheme::{Events, Integrator, Relaxation, StepControl};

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

/// Which scheme settings an input named explicitly (a flag, or a key of a file's
/// numerics), for [`Numerics::check_given`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Given {
    pub events: bool,
    pub relaxation: bool,
    pub tolerance: bool,
}

impl Given {
    /// The settings a file's numerics table names, given whether it has a key.
    pub fn named(has: impl Fn(&str) -> bool) -> Given {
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
    pub fn check_given(&self, given: Given, models: &[(Model, Integrator)]) -> Result<(), String> {
        let names = |f: &dyn Fn(&(Model, Integrator)) -> String| {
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
