//! Rows of the aggregate views as plain tables, independent of the database: which view,
//! which rows (filter), and typed cells that the report formats.

use oddflow_runner::Flow;

/// Quantities of the aggregate views, in display order (the `quantities` table).
pub const QUANTITIES: [&str; 10] = [
    "eta",
    "lambda",
    "lambda_over_eta",
    "theta",
    "n1",
    "psi1_half",
    "lambda_half",
    "p",
    "z",
    "stuck_fraction",
];

/// Quantities read from each result's JSON (the stress by source, the spins and the
/// antisymmetric contact stress; docs/physics.md §4.1), after [`QUANTITIES`] in display
/// order: `part.eta`, `part.lambda` and `part.lambda_over_eta` per part.
pub const SOURCE_QUANTITIES: [&str; 21] = [
    "imposed.eta",
    "imposed.lambda",
    "imposed.lambda_over_eta",
    "lubrication.eta",
    "lubrication.lambda",
    "lubrication.lambda_over_eta",
    "contact_normal.eta",
    "contact_normal.lambda",
    "contact_normal.lambda_over_eta",
    "contact_tangential.eta",
    "contact_tangential.lambda",
    "contact_tangential.lambda_over_eta",
    "contact_tangential_engaged.eta",
    "contact_tangential_engaged.lambda",
    "contact_tangential_engaged.lambda_over_eta",
    "contact_tangential_free.eta",
    "contact_tangential_free.lambda",
    "contact_tangential_free.lambda_over_eta",
    "spin_small",
    "spin_large",
    "contact_antisymmetric",
];

/// One of the result views.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// `aggregates`: mean and standard error over seeds per state point.
    Aggregates,
    /// `rate_parity`: even and odd parts in the rate sign, per model.
    RateParity,
    /// `chirality_parity`: even and odd parts between the two ratchets, per sign.
    ChiralityParity,
    /// `mirror_consistency`: mirror-image state points compared in standard errors.
    Mirror,
    /// `job_quantities`: the per-seed values behind the aggregates.
    Runs,
    /// `steady_state`: each finished run's production window and whether it is steady.
    Steady,
}

impl View {
    /// All views, in the order `--view` lists them.
    pub const ALL: [View; 6] = [
        View::Aggregates,
        View::RateParity,
        View::ChiralityParity,
        View::Mirror,
        View::Runs,
        View::Steady,
    ];

    /// Name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            View::Aggregates => "aggregates",
            View::RateParity => "rate-parity",
            View::ChiralityParity => "chirality-parity",
            View::Mirror => "mirror",
            View::Runs => "runs",
            View::Steady => "steady-state",
        }
    }
}

impl std::str::FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        View::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = View::ALL.iter().map(|v| v.name()).collect();
                format!("view = {s:?}: allowed: {}", names.join(", "))
            })
    }
}

/// Which rows of a view to return.
#[derive(Clone, Debug, Default)]
pub struct Filter {
    /// Only this campaign.
    pub campaign: Option<String>,
    /// Only this flow.
    pub flow: Option<Flow>,
    /// Only this quantity (one of [`QUANTITIES`] or [`SOURCE_QUANTITIES`]).
    pub quantity: Option<String>,
}

impl Filter {
    /// Checks the quantity name.
    pub fn check(&self) -> Result<(), String> {
        match &self.quantity {
            Some(q) if !QUANTITIES.iter().chain(&SOURCE_QUANTITIES).any(|k| k == q) => {
                Err(format!(
                    "quantity = {q:?}: allowed: {}, and from the stress by source: {}",
                    QUANTITIES.join(", "),
                    SOURCE_QUANTITIES.join(", ")
                ))
            }
            _ => Ok(()),
        }
    }
}

/// One cell of a result table.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// A name.
    Text(String),
    /// A count or seed.
    Int(i64),
    /// A rate sign, shown as `+1` or `-1`.
    Sign(i64),
    /// A grid coordinate (φ), shown in its shortest exact form.
    Coord(f64),
    /// A measured number (`None` when undefined, e.g. the standard error of one seed).
    Value(Option<f64>),
}

/// A result table: column names and rows of cells, already sorted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<&'static str>,
    /// Rows, each with one cell per column.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| *c == name)
    }
}
