//! What a scene is of: the friction model, the flow, and the ratchets' engagement rule.

use serde::{Deserialize, Serialize};

/// Friction model, one per run (docs/physics.md §3.2).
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

/// Imposed flow (docs/physics.md §2).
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

/// When the teeth of a ratchet contact engage and when they let go (docs/physics.md §3.2 and
/// docs/physics.md §3.2.3). A rule has two parts:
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

    pub(crate) fn is_default(&self) -> bool {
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
