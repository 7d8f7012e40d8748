//! The numbers a report is made of, independent of the database: aggregate points (mean
//! and standard error over seeds per state point and quantity), the parity views and the
//! mirror-consistency view, keyed by the runner's own `Model` and `Flow` enums.

use std::collections::BTreeMap;

use oddflow_runner::{Flow, Model};

/// A quantity of the aggregate views (the `quantities` table of the migrations).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Quantity {
    /// η/η0.
    Eta,
    /// λ/η0.
    Lambda,
    /// λ/η.
    LambdaOverEta,
    /// Reorientation angle θ = ½ atan2(λ, η), radians.
    Theta,
    /// N1/(η0 |ṡ|), shear only.
    N1,
    /// Ψ1/(2η0), shear only.
    Psi1Half,
    /// λ/(2η0).
    LambdaHalf,
    /// Particle pressure p/(η0 |ṡ|).
    P,
    /// Coordination number Z.
    Z,
    /// Fraction of contacts that stick.
    StuckFraction,
}

impl Quantity {
    /// All quantities, in the display order of the views.
    pub const ALL: [Quantity; 10] = [
        Quantity::Eta,
        Quantity::Lambda,
        Quantity::LambdaOverEta,
        Quantity::Theta,
        Quantity::N1,
        Quantity::Psi1Half,
        Quantity::LambdaHalf,
        Quantity::P,
        Quantity::Z,
        Quantity::StuckFraction,
    ];

    /// Name in the database.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Eta => "eta",
            Quantity::Lambda => "lambda",
            Quantity::LambdaOverEta => "lambda_over_eta",
            Quantity::Theta => "theta",
            Quantity::N1 => "n1",
            Quantity::Psi1Half => "psi1_half",
            Quantity::LambdaHalf => "lambda_half",
            Quantity::P => "p",
            Quantity::Z => "z",
            Quantity::StuckFraction => "stuck_fraction",
        }
    }

    /// Symbol for tables and axis labels.
    pub fn symbol(self) -> &'static str {
        match self {
            Quantity::Eta => "η/η0",
            Quantity::Lambda => "λ/η0",
            Quantity::LambdaOverEta => "λ/η",
            Quantity::Theta => "θ",
            Quantity::N1 => "N1/(η0|ṡ|)",
            Quantity::Psi1Half => "Ψ1/(2η0)",
            Quantity::LambdaHalf => "λ/(2η0)",
            Quantity::P => "p/(η0|ṡ|)",
            Quantity::Z => "Z",
            Quantity::StuckFraction => "stuck fraction",
        }
    }

    /// The quantity of a database name, if known.
    pub fn from_name(name: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.name() == name)
    }
}

/// Display name of a model in figures and tables (the paper's names for the ratchets).
pub fn model_label(model: Model) -> &'static str {
    match model {
        Model::Smooth => "smooth",
        Model::Gear => "gear",
        Model::RatchetCw => "ratchet I",
        Model::RatchetCcw => "ratchet II",
        Model::Coulomb => "Coulomb",
    }
}

/// Grid coordinates are compared to 1e-9: φ values come from the same campaign file, but
/// hand-written tables and sums of grid steps need not be bit-identical.
pub(crate) fn same_phi(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9
}

/// Key of a φ value in ordered maps (φ to 1e-9).
fn phi_key(phi: f64) -> i64 {
    (phi * 1e9).round() as i64
}

/// A mean over seeds, its standard error (`None` for a single seed) and the seed count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Mean over seeds.
    pub mean: f64,
    /// Standard error of the mean; `None` when fewer than two seeds.
    pub se: Option<f64>,
    /// Number of seeds.
    pub n: i64,
}

/// One row of the `aggregates` view.
#[derive(Clone, Debug, PartialEq)]
pub struct AggregateRow {
    /// Friction model.
    pub model: Model,
    /// Flow.
    pub flow: Flow,
    /// Areal fraction φ.
    pub phi: f64,
    /// Rate sign (±1).
    pub sign: i32,
    /// Quantity.
    pub quantity: Quantity,
    /// Seeds averaged.
    pub n: i64,
    /// Seeds filled from a mirror image.
    pub n_derived: i64,
    /// Mean over seeds.
    pub mean: f64,
    /// Standard error of the mean (`None` for one seed).
    pub se: Option<f64>,
}

impl AggregateRow {
    /// The estimate of this row.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            mean: self.mean,
            se: self.se,
            n: self.n,
        }
    }
}

type RowKey = (Flow, Model, i64, std::cmp::Reverse<i32>, Quantity);

fn row_key(flow: Flow, model: Model, phi: f64, sign: i32, quantity: Quantity) -> RowKey {
    (flow, model, phi_key(phi), std::cmp::Reverse(sign), quantity)
}

/// All aggregate rows of one campaign, sorted (flow, model, φ, sign descending,
/// quantity) and indexed by state point.
#[derive(Clone, Debug, Default)]
pub struct Aggregates {
    rows: BTreeMap<RowKey, AggregateRow>,
}

impl Aggregates {
    /// Collects rows; a later row for the same key replaces an earlier one.
    pub fn new(rows: impl IntoIterator<Item = AggregateRow>) -> Aggregates {
        let rows = rows
            .into_iter()
            .map(|r| (row_key(r.flow, r.model, r.phi, r.sign, r.quantity), r))
            .collect();
        Aggregates { rows }
    }

    /// Rows in display order.
    pub fn rows(&self) -> impl Iterator<Item = &AggregateRow> {
        self.rows.values()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The estimate at one state point.
    pub fn get(
        &self,
        flow: Flow,
        model: Model,
        phi: f64,
        sign: i32,
        quantity: Quantity,
    ) -> Option<Estimate> {
        self.rows
            .get(&row_key(flow, model, phi, sign, quantity))
            .map(AggregateRow::estimate)
    }

    /// The distinct φ values of a flow, ascending.
    pub fn phis(&self, flow: Flow) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        for r in self.rows.values().filter(|r| r.flow == flow) {
            if !out.iter().any(|&p| same_phi(p, r.phi)) {
                out.push(r.phi);
            }
        }
        out.sort_by(f64::total_cmp);
        out
    }
}

/// One row of the `rate_parity` view: even and odd parts in the rate sign, per model.
#[derive(Clone, Debug, PartialEq)]
pub struct RateParityRow {
    /// Flow.
    pub flow: Flow,
    /// Friction model.
    pub model: Model,
    /// Areal fraction φ.
    pub phi: f64,
    /// Quantity.
    pub quantity: Quantity,
    /// ½[Λ(+ṡ) + Λ(−ṡ)].
    pub even: f64,
    /// ½[Λ(+ṡ) − Λ(−ṡ)].
    pub odd: f64,
    /// Standard error of either part.
    pub se: Option<f64>,
    /// Seeds filled from a mirror image, both signs together.
    pub n_derived: i64,
}

/// One row of the `chirality_parity` view: even and odd parts between the two ratchets.
#[derive(Clone, Debug, PartialEq)]
pub struct ChiralityParityRow {
    /// Flow.
    pub flow: Flow,
    /// Areal fraction φ.
    pub phi: f64,
    /// Rate sign.
    pub sign: i32,
    /// Quantity.
    pub quantity: Quantity,
    /// ½[Λ_I + Λ_II].
    pub even: f64,
    /// ½[Λ_I − Λ_II].
    pub odd: f64,
    /// Standard error of either part.
    pub se: Option<f64>,
    /// Seeds filled from a mirror image, both ratchets together.
    pub n_derived: i64,
}

/// One row of the `mirror_consistency` view.
#[derive(Clone, Debug, PartialEq)]
pub struct MirrorRow {
    /// Flow.
    pub flow: Flow,
    /// `reflect` or `rotate`.
    pub relation: String,
    /// First state point's model and sign.
    pub model_a: Model,
    /// Sign of the first state point.
    pub sign_a: i32,
    /// Second state point's model.
    pub model_b: Model,
    /// Sign of the second state point.
    pub sign_b: i32,
    /// Areal fraction φ.
    pub phi: f64,
    /// Quantity.
    pub quantity: Quantity,
    /// A_a − parity · A_b.
    pub discrepancy: f64,
    /// Standard error of the discrepancy.
    pub se: Option<f64>,
}

impl MirrorRow {
    /// The discrepancy in standard errors (`None` when the error is unknown or zero).
    pub fn z(&self) -> Option<f64> {
        self.se.filter(|s| *s > 0.0).map(|s| self.discrepancy / s)
    }
}

/// The four parity and consistency tables of a campaign.
#[derive(Clone, Debug, Default)]
pub struct Tables {
    /// `aggregates`.
    pub aggregates: Aggregates,
    /// `rate_parity`.
    pub rate_parity: Vec<RateParityRow>,
    /// `chirality_parity`.
    pub chirality_parity: Vec<ChiralityParityRow>,
    /// `mirror_consistency`.
    pub mirror: Vec<MirrorRow>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(model: Model, phi: f64, sign: i32, mean: f64) -> AggregateRow {
        AggregateRow {
            model,
            flow: Flow::Shear,
            phi,
            sign,
            quantity: Quantity::Z,
            n: 2,
            n_derived: 0,
            mean,
            se: Some(0.1),
        }
    }

    #[test]
    fn rows_are_sorted_and_found_by_key() {
        let agg = Aggregates::new([
            row(Model::Gear, 0.5, -1, 3.0),
            row(Model::Smooth, 0.6, 1, 2.0),
            row(Model::Gear, 0.5, 1, 4.0),
            row(Model::Smooth, 0.4, 1, 1.0),
        ]);
        let order: Vec<(Model, f64, i32)> = agg.rows().map(|r| (r.model, r.phi, r.sign)).collect();
        assert_eq!(
            order,
            [
                (Model::Smooth, 0.4, 1),
                (Model::Smooth, 0.6, 1),
                (Model::Gear, 0.5, 1),
                (Model::Gear, 0.5, -1)
            ]
        );
        assert_eq!(
            agg.get(Flow::Shear, Model::Gear, 0.5 + 1e-12, -1, Quantity::Z)
                .map(|e| e.mean),
            Some(3.0)
        );
        assert_eq!(
            agg.get(Flow::Extension, Model::Gear, 0.5, -1, Quantity::Z),
            None
        );
        assert_eq!(agg.phis(Flow::Shear), vec![0.4, 0.5, 0.6]);
    }

    #[test]
    fn quantity_names_round_trip() {
        for q in Quantity::ALL {
            assert_eq!(Quantity::from_name(q.name()), Some(q));
        }
        assert_eq!(Quantity::from_name("viscosity"), None);
    }
}
