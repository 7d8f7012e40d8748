//! Outputs that say what they are: summary.json carries the scene in full, its numerics
//! revision, the build that wrote it and the units of every number; timeseries.csv has a
//! sidecar, `timeseries.columns.csv`, naming each column's unit and meaning. Both read
//! with pandas unchanged: `pandas.read_csv("timeseries.csv")` and
//! `pandas.read_csv("timeseries.columns.csv", index_col="column")`.
//!
//! Units (docs/physics.md §2, §4): lengths in the small radius a, stresses in η0|ṡ|,
//! viscosities in η0, time as strain |ṡ|t, angular velocities in |ṡ|, forces in
//! 6πη0a²|ṡ| (the resistance is in units of 6πη0).

use crate::{RunResult, Scene};
use serde::Serialize;

/// Unit of each number of the summary, by key (nested objects by their own key: the
/// stress parts give stresses in η0|ṡ|, their `eta`/`lambda` in η0 and `lambda_over_eta`
/// dimensionless).
pub const SUMMARY_UNITS: [(&str, &str); 31] = [
    ("eta", "eta0"),
    ("eta_se", "eta0"),
    ("lambda", "eta0"),
    ("lambda_se", "eta0"),
    ("lambda_over_eta", "1"),
    ("lambda_over_eta_se", "1"),
    ("theta", "rad"),
    ("n1", "eta0 |rate|"),
    ("psi1", "eta0"),
    ("p", "eta0 |rate|"),
    ("sxx", "eta0 |rate|"),
    ("sxy", "eta0 |rate|"),
    ("syy", "eta0 |rate|"),
    ("z", "1"),
    ("stuck_fraction", "1"),
    ("max_overlap", "a"),
    ("max_stretch", "a"),
    ("kn", "6 pi eta0 |rate| (force per a^2: F = kn a h)"),
    ("kt", "6 pi eta0 |rate| (force per a^2: F = kt a xi)"),
    ("steps", "1"),
    ("strain", "1 (|rate| t)"),
    ("average_from", "1 (|rate| t)"),
    ("samples", "1"),
    ("wall_seconds", "s"),
    ("fabric_d", "1"),
    ("fabric_g", "1"),
    (
        "engagement",
        "lifetimes in steps and strain, rates per particle and strain",
    ),
    ("steady_state", "strains; inefficiencies in samples"),
    (
        "stress_by_source",
        "sxx, sxy, syy: eta0 |rate|; eta, lambda: eta0; lambda_over_eta: 1",
    ),
    ("mean_spin", "|rate|"),
    ("contact_antisymmetric", "eta0 |rate|"),
];

/// Unit of `contacts_by_angle`: density per particle per radian, forces in 6πη0a²|ṡ|.
pub const ANGLE_UNITS: &str = "density: per particle per radian; forces: 6 pi eta0 a^2 |rate|";

/// Columns of timeseries.csv with their units and meaning, in order.
pub const SERIES_UNITS: [(&str, &str, &str); 14] = [
    ("strain", "1 (|rate| t)", "strain at the sample"),
    ("sxx", "eta0 |rate|", "stress sigma_xx"),
    ("sxy", "eta0 |rate|", "stress sigma_xy"),
    ("syy", "eta0 |rate|", "stress sigma_yy"),
    ("p", "eta0 |rate|", "particle pressure -(sxx + syy)/2"),
    ("eta", "eta0", "viscosity sigma:D/(2 rate)"),
    ("lambda", "eta0", "odd viscosity sigma:G/(2 rate)"),
    ("theta", "rad", "reorientation angle atan2(lambda, eta)/2"),
    (
        "n1",
        "eta0 |rate|",
        "first normal stress difference sxx - syy (shear only)",
    ),
    ("z", "1", "coordination number 2 contacts/N"),
    ("stuck_fraction", "1", "fraction of contacts that stick"),
    ("max_overlap", "a", "largest overlap -h"),
    ("max_stretch", "a", "largest tangential stretch |xi|"),
    ("dt", "1 (|rate| t)", "step length at the sample"),
];

/// The columns of a snapshot's contact list (`snapshot_*_contacts.csv`): column, unit,
/// description.
pub const CONTACT_UNITS: [(&str, &str, &str); 7] = [
    (
        "i",
        "",
        "index of the first particle (0-based, the order of the snapshot)",
    ),
    ("j", "", "index of the second particle (0-based)"),
    ("rx", "a", "x of the separation r_j - r_i (minimum image)"),
    ("ry", "a", "y of the separation r_j - r_i (minimum image)"),
    (
        "normal_force",
        "6 pi eta0 a^2 |rate|",
        "spring force along the normal, > 0 repulsive",
    ),
    (
        "tangential_force",
        "6 pi eta0 a^2 |rate|",
        "spring force along the tangent",
    ),
    (
        "stuck",
        "",
        "1: an engaged ratchet tooth or a sticking Coulomb contact; 0: sliding or free",
    ),
];

/// The sidecar of the snapshots' contact lists.
pub(crate) fn contact_columns_csv() -> String {
    columns_csv(&CONTACT_UNITS)
}

/// The columns sidecar of timeseries.csv (`column,unit,description`).
pub(crate) fn series_columns_csv() -> String {
    columns_csv(&SERIES_UNITS)
}

/// `column,unit,description`, one row per column.
fn columns_csv(rows: &[(&str, &str, &str)]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["column", "unit", "description"])
        .expect("a CSV record written to memory");
    for row in rows {
        w.write_record([row.0, row.1, row.2])
            .expect("a CSV record written to memory");
    }
    let bytes = w.into_inner().expect("a CSV flushed to memory");
    String::from_utf8(bytes).expect("the sidecar is UTF-8")
}

/// summary.json: the result, then what produced it.
#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    result: &'a RunResult,
    /// Whether the run stopped before its end (absent when it did not).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    partial: bool,
    scene: &'a Scene,
    numerics_revision: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    build: Option<&'a str>,
    /// The configuration the run started from, when not the seed's packing.
    #[serde(skip_serializing_if = "Option::is_none")]
    init: Option<&'a str>,
    units: Units,
}

/// The units of the summary's numbers.
#[derive(Serialize)]
struct Units {
    #[serde(flatten)]
    fields: std::collections::BTreeMap<&'static str, &'static str>,
    contacts_by_angle: &'static str,
}

/// The text of summary.json for `result` of `scene`, written by `build`.
pub(crate) fn summary_json(
    result: &RunResult,
    scene: &Scene,
    build: Option<&str>,
    init: Option<&str>,
    partial: bool,
) -> Result<String, serde_json::Error> {
    serde_json::to_string_pretty(&Summary {
        result,
        partial,
        scene,
        numerics_revision: scene.numerics.revision_label(),
        build,
        init,
        units: Units {
            fields: SUMMARY_UNITS.into_iter().collect(),
            contacts_by_angle: ANGLE_UNITS,
        },
    })
}
