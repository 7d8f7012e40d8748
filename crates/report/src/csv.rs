//! Machine-readable tables next to the report: every aggregate row, the two parity views
//! and the mirror-consistency view, as CSV in a fixed order with ten significant digits,
//! so two databases holding the same results give the same bytes.

use crate::data::{Aggregates, ChiralityParityRow, MirrorRow, RateParityRow};
use crate::format::machine;

/// `aggregates.csv`: one row per (flow, model, φ, sign, quantity).
pub fn aggregates(campaign: &str, agg: &Aggregates) -> String {
    let mut out = String::from("campaign,flow,model,phi,sign,quantity,n,n_derived,mean,se\n");
    for r in agg.rows() {
        out.push_str(&format!(
            "{campaign},{},{},{},{},{},{},{},{},{}\n",
            r.flow,
            r.model,
            r.phi,
            r.sign,
            r.quantity.name(),
            r.n,
            r.n_derived,
            machine(Some(r.mean)),
            machine(r.se)
        ));
    }
    out
}

/// `rate_parity.csv`.
pub fn rate_parity(campaign: &str, rows: &[RateParityRow]) -> String {
    let mut out = String::from("campaign,flow,model,phi,quantity,n_derived,even,odd,se\n");
    for r in rows {
        out.push_str(&format!(
            "{campaign},{},{},{},{},{},{},{},{}\n",
            r.flow,
            r.model,
            r.phi,
            r.quantity.name(),
            r.n_derived,
            machine(Some(r.even)),
            machine(Some(r.odd)),
            machine(r.se)
        ));
    }
    out
}

/// `chirality_parity.csv`.
pub fn chirality_parity(campaign: &str, rows: &[ChiralityParityRow]) -> String {
    let mut out = String::from("campaign,flow,phi,sign,quantity,n_derived,even,odd,se\n");
    for r in rows {
        out.push_str(&format!(
            "{campaign},{},{},{},{},{},{},{},{}\n",
            r.flow,
            r.phi,
            r.sign,
            r.quantity.name(),
            r.n_derived,
            machine(Some(r.even)),
            machine(Some(r.odd)),
            machine(r.se)
        ));
    }
    out
}

/// `mirror_consistency.csv`.
pub fn mirror(campaign: &str, rows: &[MirrorRow]) -> String {
    let mut out = String::from(
        "campaign,flow,relation,model_a,sign_a,model_b,sign_b,phi,quantity,discrepancy,se,z\n",
    );
    for r in rows {
        out.push_str(&format!(
            "{campaign},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.flow,
            r.relation,
            r.model_a,
            r.sign_a,
            r.model_b,
            r.sign_b,
            r.phi,
            r.quantity.name(),
            machine(Some(r.discrepancy)),
            machine(r.se),
            machine(r.z())
        ));
    }
    out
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
