//! The friction of a campaign's jobs beyond their model: the ratchets' `[[friction]]`
//! variants and the Coulomb model's `grid.mu`.

use oddflow_runner::{Model, Rule};
use serde::{Deserialize, Serialize};

use super::file::FrictionFile;

/// A checked ratchet friction variant: the scene's `rule`, `mu_lock` and `mu_free`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Friction {
    /// Engagement rule.
    pub rule: Rule,
    /// μ of engaged teeth; `None` is ∞.
    pub mu_lock: Option<f64>,
    /// μ of free teeth; `None` is 0.
    pub mu_free: Option<f64>,
}

impl Friction {
    pub(super) fn only_default(v: &[Friction]) -> bool {
        v == [Friction::DEFAULT]
    }

    pub(super) fn default_list() -> Vec<Friction> {
        vec![Friction::DEFAULT]
    }

    /// The default variant.
    pub const DEFAULT: Friction = Friction {
        rule: Rule::Centre,
        mu_lock: None,
        mu_free: None,
    };
}

pub(super) fn check_friction(entries: &[FrictionFile]) -> Result<Vec<Friction>, String> {
    if entries.is_empty() {
        return Ok(vec![Friction::DEFAULT]);
    }
    let mut out = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        let rule = match &e.rule {
            Some(r) => r
                .parse::<Rule>()
                .map_err(|m| format!("friction[{i}].{m}"))?,
            None => Rule::Centre,
        };
        let coefficient = |key: &str, v: Option<f64>, default: f64| match v {
            None => Ok(None),
            Some(x) if x == default => Ok(None),
            Some(x) if x.is_finite() && (0.0..=oddflow_runner::MU_MAX).contains(&x) => Ok(Some(x)),
            Some(x) => Err(format!(
                "friction[{i}].{key} = {x}: allowed range is [0, {}] or inf",
                oddflow_runner::MU_MAX
            )),
        };
        let f = Friction {
            rule,
            mu_lock: coefficient("mu_lock", e.mu_lock, f64::INFINITY)?,
            mu_free: coefficient("mu_free", e.mu_free, 0.0)?,
        };
        if out.contains(&f) {
            return Err(format!("friction[{i}]: the same variant appears twice"));
        }
        out.push(f);
    }
    Ok(out)
}

pub(super) fn check_mu(models: &[Model], mu: &[f64]) -> Result<(), String> {
    let coulomb = models.contains(&Model::Coulomb);
    if coulomb && mu.is_empty() {
        return Err("grid.mu = []: model coulomb needs a non-empty list of friction coefficients in [0, 1000000]".into());
    }
    if !coulomb && !mu.is_empty() {
        return Err("grid.mu: only for model coulomb (ratchets take [[friction]] entries)".into());
    }
    for (i, &m) in mu.iter().enumerate() {
        if !(m.is_finite() && (0.0..=oddflow_runner::MU_MAX).contains(&m)) {
            return Err(format!(
                "grid.mu[{i}] = {m}: allowed range is [0, {}]",
                oddflow_runner::MU_MAX
            ));
        }
    }
    super::lists::distinct("grid.mu", mu)
}
