//! The optional per-φ stiffness table of a campaign (`[[stiffness]]`): spring constants
//! for one φ and some or all models. Grid points it does not cover use `numerics.kn/kt`
//! or, when those are absent, the runner's default table.

use oddflow_runner::{Model, Numerics};
use serde::{Deserialize, Serialize};

use super::file::StiffnessFile;

/// A checked `[[stiffness]]` entry.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Stiffness {
    /// The φ it applies to.
    pub phi: f64,
    /// The models it applies to.
    pub models: Vec<Model>,
    /// Normal spring constant k_n.
    pub kn: f64,
    /// Tangential spring constant k_t (`None` when only smooth particles are covered).
    pub kt: Option<f64>,
}

impl Stiffness {
    /// Whether this entry sets the springs of (φ, model).
    pub fn applies(&self, phi: f64, model: Model) -> bool {
        self.phi == phi && self.models.contains(&model)
    }
}

/// Checks the table against the grid: φ from `grid.phi`, known models, positive springs,
/// k_t exactly when a frictional model is covered, no (φ, model) twice, and no
/// `numerics.kn/kt` at the same time.
pub(super) fn check(
    entries: &[StiffnessFile],
    grid_phi: &[f64],
    grid_models: &[Model],
    numerics: &Numerics,
) -> Result<Vec<Stiffness>, String> {
    if !entries.is_empty() && (numerics.kn.is_some() || numerics.kt.is_some()) {
        return Err(
            "numerics.kn/kt and [[stiffness]] both set the spring constants: use one of them"
                .into(),
        );
    }
    let mut out: Vec<Stiffness> = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let entry = check_entry(i, e, grid_phi, grid_models)?;
        for m in &entry.models {
            if let Some(j) = out.iter().position(|o| o.applies(entry.phi, *m)) {
                return Err(format!(
                    "stiffness[{i}]: (phi = {}, model = {m}) is already set by stiffness[{j}]",
                    entry.phi
                ));
            }
        }
        out.push(entry);
    }
    Ok(out)
}

fn check_entry(
    i: usize,
    e: &StiffnessFile,
    grid_phi: &[f64],
    grid_models: &[Model],
) -> Result<Stiffness, String> {
    if !grid_phi.contains(&e.phi) {
        return Err(format!(
            "stiffness[{i}].phi = {}: not one of grid.phi = {grid_phi:?}",
            e.phi
        ));
    }
    let models = match &e.models {
        None => grid_models.to_vec(),
        Some(names) => names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                n.parse::<Model>()
                    .map_err(|err| format!("stiffness[{i}].models[{k}]: {err}"))
            })
            .collect::<Result<Vec<_>, _>>()?,
    };
    if models.is_empty() {
        return Err(format!(
            "stiffness[{i}].models = []: allowed: a non-empty list of models, or no key for all"
        ));
    }
    positive(&format!("stiffness[{i}].kn"), e.kn)?;
    let frictional = models.iter().any(|m| m.frictional());
    match (frictional, e.kt) {
        (true, None) => Err(format!(
            "stiffness[{i}].kt: missing; required because the entry covers frictional models ({})",
            names(&models)
        )),
        (false, Some(kt)) => Err(format!(
            "stiffness[{i}].kt = {kt}: not allowed for smooth particles only (they have no tangential spring)"
        )),
        (_, kt) => {
            if let Some(kt) = kt {
                positive(&format!("stiffness[{i}].kt"), kt)?;
            }
            Ok(Stiffness {
                phi: e.phi,
                models,
                kn: e.kn,
                kt,
            })
        }
    }
}

fn positive(field: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 && v <= 1e9 {
        Ok(())
    } else {
        Err(format!("{field} = {v}: allowed range is (0, 1e9]"))
    }
}

fn names(models: &[Model]) -> String {
    models
        .iter()
        .filter(|m| m.frictional())
        .map(|m| m.name())
        .collect::<Vec<_>>()
        .join(", ")
}
