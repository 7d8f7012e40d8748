//! Machine-readable tables next to the report: every aggregate row, the two parity views
//! and the mirror-consistency view, as CSV in a fixed order with ten significant digits,
//! so two databases holding the same results give the same bytes.

use crate::data::{Aggregates, ChiralityParityRow, MirrorRow, RateParityRow};
use crate::format::machine;

/// A CSV table: the header, then one line per row, `\n`-terminated; a field is quoted
/// only where it must be (a comma, a quote or a line break in it).
fn table(header: &[&str], rows: impl Iterator<Item = Vec<String>>) -> String {
    let mut w = ::csv::WriterBuilder::new()
        .terminator(::csv::Terminator::Any(b'\n'))
        .quote_style(::csv::QuoteStyle::Necessary)
        .from_writer(Vec::new());
    // writing to memory cannot fail
    let _ = w.write_record(header);
    for r in rows {
        let _ = w.write_record(&r);
    }
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// `aggregates.csv`: one row per (flow, model, φ, sign, quantity).
pub fn aggregates(campaign: &str, agg: &Aggregates) -> String {
    let header = [
        "campaign",
        "flow",
        "model",
        "phi",
        "sign",
        "quantity",
        "n",
        "n_derived",
        "mean",
        "se",
    ];
    let rows = agg.rows().map(|r| {
        vec![
            campaign.to_owned(),
            r.flow.to_string(),
            r.model.to_string(),
            r.phi.to_string(),
            r.sign.to_string(),
            r.quantity.name().to_owned(),
            r.n.to_string(),
            r.n_derived.to_string(),
            machine(Some(r.mean)),
            machine(r.se),
        ]
    });
    table(&header, rows)
}

/// `rate_parity.csv`.
pub fn rate_parity(campaign: &str, rows: &[RateParityRow]) -> String {
    let header = [
        "campaign",
        "flow",
        "model",
        "phi",
        "quantity",
        "n_derived",
        "even",
        "odd",
        "se",
    ];
    let rows = rows.iter().map(|r| {
        vec![
            campaign.to_owned(),
            r.flow.to_string(),
            r.model.to_string(),
            r.phi.to_string(),
            r.quantity.name().to_owned(),
            r.n_derived.to_string(),
            machine(Some(r.even)),
            machine(Some(r.odd)),
            machine(r.se),
        ]
    });
    table(&header, rows)
}

/// `chirality_parity.csv`.
pub fn chirality_parity(campaign: &str, rows: &[ChiralityParityRow]) -> String {
    let header = [
        "campaign",
        "flow",
        "phi",
        "sign",
        "quantity",
        "n_derived",
        "even",
        "odd",
        "se",
    ];
    let rows = rows.iter().map(|r| {
        vec![
            campaign.to_owned(),
            r.flow.to_string(),
            r.phi.to_string(),
            r.sign.to_string(),
            r.quantity.name().to_owned(),
            r.n_derived.to_string(),
            machine(Some(r.even)),
            machine(Some(r.odd)),
            machine(r.se),
        ]
    });
    table(&header, rows)
}

/// `mirror_consistency.csv`.
pub fn mirror(campaign: &str, rows: &[MirrorRow]) -> String {
    let header = [
        "campaign",
        "flow",
        "relation",
        "model_a",
        "sign_a",
        "model_b",
        "sign_b",
        "phi",
        "quantity",
        "discrepancy",
        "se",
        "z",
    ];
    let rows = rows.iter().map(|r| {
        vec![
            campaign.to_owned(),
            r.flow.to_string(),
            r.relation.to_string(),
            r.model_a.to_string(),
            r.sign_a.to_string(),
            r.model_b.to_string(),
            r.sign_b.to_string(),
            r.phi.to_string(),
            r.quantity.name().to_owned(),
            machine(Some(r.discrepancy)),
            machine(r.se),
            machine(r.z()),
        ]
    });
    table(&header, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{AggregateRow, Quantity};
    use oddflow_runner::{Flow, Model};

    #[test]
    fn aggregates_csv_is_sorted_and_fixed_format() {
        let row = |model, sign, mean, se| AggregateRow {
            model,
            flow: Flow::Shear,
            phi: 0.5,
            sign,
            quantity: Quantity::Eta,
            n: 2,
            n_derived: 0,
            mean,
            se,
        };
        let agg = Aggregates::new([
            row(Model::Gear, 1, 2.0, None),
            row(Model::Smooth, -1, 0.1, Some(0.01)),
            row(Model::Smooth, 1, 1.5, Some(0.25)),
        ]);
        assert_eq!(
            aggregates("c", &agg),
            "campaign,flow,model,phi,sign,quantity,n,n_derived,mean,se\n\
             c,shear,smooth,0.5,1,eta,2,0,1.500000000e0,2.500000000e-1\n\
             c,shear,smooth,0.5,-1,eta,2,0,1.000000000e-1,1.000000000e-2\n\
             c,shear,gear,0.5,1,eta,2,0,2.000000000e0,\n"
        );
    }
}
