//! The eight trends of the paper (docs/physics.md §7, "Against the paper"), each encoded as an
//! explicit check on the positive-rate aggregates. A trend is a list of comparisons (see
//! [`checks`] and [`margin`]), each with a margin read on Student's t ([`stats`]):
//! - **FAIL** if Holm–Bonferroni over the comparisons, at family-wise [`stats::ALPHA`],
//!   finds any contradicted;
//! - otherwise **INCONCLUSIVE (missing data)** if a point it needs is missing (no result,
//!   or a single seed and so no standard error), or the grid has no φ in its range;
//! - otherwise **holds by symmetry** if every comparison is fixed by an exact symmetry of
//!   the data;
//! - otherwise **PASS** if every other comparison holds (each shown at [`stats::ALPHA`]
//!   one-sided: all of them together are then shown at that level, an intersection–union
//!   test), and **not decidable** if some is unresolved.
//!
//! Every comparison is written out with the numbers that decided it.

pub mod checks;
mod extension;
pub mod margin;
mod shear;
pub mod stats;
pub mod val;

use oddflow_runner::Flow;

use crate::data::Aggregates;
use checks::Ledger;
use margin::Outcome;

/// The outcome of one trend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Every comparison was made; each holds and at least one is evidence.
    Pass,
    /// Some comparison is contradicted at family-wise [`stats::ALPHA`].
    Fail,
    /// None contradicted, but some needed point is missing.
    Inconclusive,
    /// None contradicted, none missing, but some comparison is unresolved.
    Undecided,
    /// Every comparison is fixed by an exact symmetry of the data.
    BySymmetry,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Inconclusive => "INCONCLUSIVE (missing data)",
            Status::Undecided => "not decidable",
            Status::BySymmetry => "holds by symmetry",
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

impl TrendResult {
    /// The statement's global figure: how many comparisons are contradicted at 5 % each,
    /// against how many a true statement would show by chance, and what Holm's family-wise
    /// rule keeps.
    pub fn global_figure(&self) -> String {
        let count = |o: Outcome| self.comparisons.iter().filter(|c| c.outcome() == o).count();
        let evidence: Vec<_> = self.comparisons.iter().filter(|c| !c.identity).collect();
        let alpha = stats::ALPHA;
        let single = evidence.iter().filter(|c| c.p_against() <= alpha).count();
        let identities = self.comparisons.len() - evidence.len();
        format!(
            "{} of {} comparisons hold, {} unresolved{}; {single} contradicted at 5 % taken one by one, where a true statement would show at most {:.1} by chance; {} contradicted at 5 % family-wise (Holm)",
            count(Outcome::Holds),
            evidence.len(),
            count(Outcome::Unresolved),
            if identities > 0 {
                format!(", {identities} more by symmetry (not counted)")
            } else {
                String::new()
            },
            alpha * evidence.len() as f64,
            count(Outcome::Contradicted)
        )
    }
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

/// Decides a statement's comparisons together: Holm–Bonferroni at family-wise
/// [`stats::ALPHA`] over the p-values against them, comparisons fixed by symmetry left
/// out. Marks the contradicted ones.
pub fn decide(comparisons: &mut [margin::Comparison]) {
    let evidence: Vec<usize> = (0..comparisons.len())
        .filter(|&i| !comparisons[i].identity)
        .collect();
    let p: Vec<f64> = evidence
        .iter()
        .map(|&i| comparisons[i].p_against())
        .collect();
    for (&i, r) in evidence.iter().zip(stats::holm(&p, stats::ALPHA)) {
        comparisons[i].contradicted = r;
    }
}

/// The status of a decided statement (see the module documentation).
pub fn status_of(comparisons: &[margin::Comparison], missing: bool) -> Status {
    let outcomes: Vec<Outcome> = comparisons
        .iter()
        .map(margin::Comparison::outcome)
        .collect();
    if outcomes.contains(&Outcome::Contradicted) {
        Status::Fail
    } else if missing || outcomes.is_empty() {
        Status::Inconclusive
    } else if outcomes.iter().all(|&o| o == Outcome::BySymmetry) {
        Status::BySymmetry
    } else if outcomes.contains(&Outcome::Unresolved) {
        Status::Undecided
    } else {
        Status::Pass
    }
}

/// The prefix of a comparison's line.
fn verdict_word(c: &margin::Comparison) -> &'static str {
    match c.outcome() {
        Outcome::Holds => "holds",
        Outcome::Unresolved => "unresolved",
        Outcome::Contradicted => "CONTRADICTED",
        Outcome::BySymmetry => "by symmetry",
    }
}

/// Turns a filled ledger into a result.
pub(crate) fn finish(spec: Spec, mut ledger: Ledger<'_>, note: Option<String>) -> TrendResult {
    let mut seen = std::collections::HashSet::new();
    ledger.missing.retain(|m| seen.insert(m.clone()));
    decide(&mut ledger.comparisons);
    let status = status_of(&ledger.comparisons, !ledger.missing.is_empty());
    for (line, c) in ledger.lines.iter_mut().zip(&ledger.comparisons) {
        *line = format!("{} {line} [{}]", verdict_word(c), margin::describe(c));
    }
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
mod synthetic;
#[cfg(test)]
mod tests;
