//! The eight trends of the paper (docs/physics.md §7, "Against the paper"), each encoded as an
//! explicit check on the positive-rate aggregates. A trend is a list of comparisons
//! (see [`checks`] for how each is decided beyond one standard error):
//! - **FAIL** if any comparison that could be made failed;
//! - otherwise **INCONCLUSIVE (missing data)** if a point it needs is missing (no result,
//!   or a single seed and so no standard error), or the grid has no φ in its range;
//! - otherwise **PASS**.
//!
//! Every comparison is written out with the numbers that decided it.

pub mod checks;
mod extension;
pub mod margin;
mod shear;
pub mod val;

use oddflow_runner::Flow;

use crate::data::Aggregates;
use checks::Ledger;

/// The outcome of one trend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Every comparison was made and each was shown beyond one standard error.
    Pass,
    /// At least one comparison failed.
    Fail,
    /// None failed, but some needed point is missing.
    Inconclusive,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Inconclusive => "INCONCLUSIVE (missing data)",
        })
    }
}

/// One evaluated trend.
#[derive(Clone, Debug)]
pub struct TrendResult {
    /// Number in docs/physics.md §7 (1–8).
    pub number: u8,
    /// Short title.
    pub title: &'static str,
    /// The paper's statement, as docs/physics.md §7 gives it.
    pub claim: &'static str,
    /// How the statement is decided here.
    pub criterion: &'static str,
    /// The outcome.
    pub status: Status,
    /// One line per comparison: `pass`/`FAIL`, the comparison and its numbers.
    pub lines: Vec<String>,
    /// The same comparisons with their margins in standard errors, in the same order.
    pub comparisons: Vec<margin::Comparison>,
    /// The points that were needed but missing.
    pub missing: Vec<String>,
    /// A remark on conventions the outcome depends on (the sign of θ in extension).
    pub note: Option<String>,
}

/// What the trends are evaluated on: the aggregates and the φ grid of each flow.
#[derive(Clone, Debug)]
pub struct TrendInput<'a> {
    /// Aggregates of one campaign.
    pub aggregates: &'a Aggregates,
    /// φ grid of the shear runs, ascending (empty when the campaign has none).
    pub shear_phi: Vec<f64>,
    /// φ grid of the extension runs, ascending.
    pub extension_phi: Vec<f64>,
}

impl<'a> TrendInput<'a> {
    /// The grid as the aggregates show it (for tables without a campaign definition).
    pub fn from_aggregates(aggregates: &'a Aggregates) -> TrendInput<'a> {
        TrendInput {
            aggregates,
            shear_phi: aggregates.phis(Flow::Shear),
            extension_phi: aggregates.phis(Flow::Extension),
        }
    }

    /// The campaign's grid: `phi` for each flow it runs, so that grid points without
    /// results count as missing.
    pub fn with_grid(aggregates: &'a Aggregates, flows: &[Flow], phi: &[f64]) -> TrendInput<'a> {
        let grid = |f: Flow| {
            if flows.contains(&f) {
                phi.to_vec()
            } else {
                Vec::new()
            }
        };
        TrendInput {
            aggregates,
            shear_phi: grid(Flow::Shear),
            extension_phi: grid(Flow::Extension),
        }
    }
}

/// Evaluates all eight trends, in order.
pub fn evaluate(input: &TrendInput<'_>) -> Vec<TrendResult> {
    vec![
        shear::contact_number(input),
        shear::viscosity(input),
        shear::normal_stress_ratio(input),
        shear::ratio_parity(input),
        shear::psi1_even(input),
        extension::contact_number_and_viscosity(input),
        extension::angle(input),
        extension::lambda_parity(input),
    ]
}

/// Static text of a trend.
pub(crate) struct Spec {
    pub(crate) number: u8,
    pub(crate) title: &'static str,
    pub(crate) claim: &'static str,
    pub(crate) criterion: &'static str,
}

/// Turns a filled ledger into a result.
pub(crate) fn finish(spec: Spec, mut ledger: Ledger<'_>, note: Option<String>) -> TrendResult {
    let mut seen = std::collections::HashSet::new();
    ledger.missing.retain(|m| seen.insert(m.clone()));
    let status = if ledger.failed > 0 {
        Status::Fail
    } else if !ledger.missing.is_empty() || ledger.lines.is_empty() {
        Status::Inconclusive
    } else {
        Status::Pass
    };
    TrendResult {
        number: spec.number,
        title: spec.title,
        claim: spec.claim,
        criterion: spec.criterion,
        status,
        lines: ledger.lines,
        comparisons: ledger.comparisons,
        missing: ledger.missing,
        note,
    }
}

#[cfg(test)]
mod tests;
