//! The friction variants of one campaign, as the rules page and the verdict both read
//! them: each variant's aggregates (its ratchet rows with the default smooth and gear
//! rows), the contact statistics behind them, the four conventions the paper leaves open,
//! the chirality-even and -odd parts ½(I ± II) and where the odd part of λ/η changes sign.

use std::collections::BTreeMap;
use std::path::Path;

use oddflow_runner::{Flow, Model};

use crate::data::{Aggregates, Quantity};
use crate::{Database, ReportError};

/// What the rules page is made of.
#[derive(Clone, Debug)]
pub struct RulesData {
    /// Campaign name.
    pub campaign: String,
    /// Aggregates of each variant (ratchet rows of the variant, smooth and gear rows of
    /// the defaults), in the order of [`Database::variants`].
    pub variants: Vec<(String, Aggregates)>,
    /// Contact statistics per (variant, flow, model, φ) at +ṡ.
    pub contacts: BTreeMap<(String, Flow, Model, i64), ContactStats>,
}

/// Means over seeds of a state point's engagement statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Seeds.
    pub n: u32,
    /// Mean lifetime of an engagement, in strain.
    pub lifetime_strain: f64,
    /// Engagements ended per particle and unit strain.
    pub releases: f64,
    /// Contacts held on their switching surface per step.
    pub held_per_step: f64,
    /// Seeds whose result has the contact fabric (runs before it existed do not).
    pub n_fabric: u32,
    /// Fabric F:D̂/sgn(ṡ) (negative: contacts along the compression axis).
    pub fabric_d: f64,
    /// Fabric F:Ĝ/sgn(ṡ) (odd under a reflection).
    pub fabric_g: f64,
}

/// Display name of a variant label (`""` is the default rule).
pub fn variant_name(v: &str) -> String {
    if v.is_empty() {
        "centre".into()
    } else if v.starts_with("mu_") {
        format!("centre {v}")
    } else {
        v.to_owned()
    }
}

pub(crate) fn phi_key(phi: f64) -> i64 {
    (phi * 1e9).round() as i64
}

/// Reads every variant of `campaign` (read-only).
pub async fn load(db: &Path, campaign: &str) -> Result<RulesData, ReportError> {
    let mut database = Database::open(db).await?;
    let variants = database.variants(campaign).await?;
    database.select_variant("");
    let base = database.aggregates(campaign).await?;
    let mut out = Vec::new();
    for v in &variants {
        database.select_variant(v);
        let own = database.aggregates(campaign).await?;
        let rows = base
            .rows()
            .filter(|r| !r.model.ratchet())
            .chain(own.rows().filter(|r| r.model.ratchet()))
            .cloned()
            .collect::<Vec<_>>();
        if rows.iter().any(|r| r.model.ratchet()) {
            out.push((v.clone(), Aggregates::new(rows)));
        }
    }
    let contacts = database.engagement(campaign).await?;
    database.close().await;
    Ok(RulesData {
        campaign: campaign.to_owned(),
        variants: out,
        contacts,
    })
}

/// One of the four conventions: the sign given to λ (and so to λ/η and θ) by the
/// orientation of e_con, and whether "ratchet I" is our ratchet-cw or ratchet-ccw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Convention {
    /// λ → −λ: e_con of the opposite orientation.
    pub flip_lambda: bool,
    /// The paper's ratchet I is our ratchet-ccw.
    pub swap_ratchets: bool,
}

impl Convention {
    /// The four conventions, ours first.
    pub const ALL: [Convention; 4] = [
        Convention {
            flip_lambda: false,
            swap_ratchets: false,
        },
        Convention {
            flip_lambda: true,
            swap_ratchets: false,
        },
        Convention {
            flip_lambda: false,
            swap_ratchets: true,
        },
        Convention {
            flip_lambda: true,
            swap_ratchets: true,
        },
    ];

    /// Short label.
    pub fn label(self) -> &'static str {
        match (self.flip_lambda, self.swap_ratchets) {
            (false, false) => "λ as ours, I = cw",
            (true, false) => "λ reversed, I = cw",
            (false, true) => "λ as ours, I = ccw",
            (true, true) => "λ reversed, I = ccw",
        }
    }

    /// The aggregates as the convention reads them.
    pub fn apply(self, a: &Aggregates) -> Aggregates {
        let odd = |q: Quantity| {
            matches!(
                q,
                Quantity::Lambda | Quantity::LambdaOverEta | Quantity::Theta | Quantity::LambdaHalf
            )
        };
        Aggregates::new(a.rows().map(|r| {
            let mut r = r.clone();
            if self.flip_lambda && odd(r.quantity) {
                r.mean = -r.mean;
            }
            if self.swap_ratchets && r.model.ratchet() {
                r.model = r.model.mirror();
            }
            r
        }))
    }
}

/// ½(I ± II) of one quantity at +ṡ: (even, odd) with their common standard error.
pub(crate) fn parts(
    a: &Aggregates,
    flow: Flow,
    phi: f64,
    q: Quantity,
) -> Option<(f64, f64, Option<f64>)> {
    let i = a.get(flow, Model::RatchetCw, phi, 1, q)?;
    let ii = a.get(flow, Model::RatchetCcw, phi, 1, q)?;
    let se = i.se.zip(ii.se).map(|(x, y)| 0.5 * (x * x + y * y).sqrt());
    Some((0.5 * (i.mean + ii.mean), 0.5 * (i.mean - ii.mean), se))
}

/// Where the odd part of λ/η in shear changes sign: pairs of neighbouring φ (with two or
/// more seeds) whose odd parts have opposite signs, each shown at 5 % one-sided on
/// Student's t (`strict`), or merely opposite means (not strict).
pub fn sign_changes(a: &Aggregates) -> Vec<(f64, f64, bool)> {
    let mut l = crate::trends::checks::Ledger::new(a);
    let vals: Vec<(f64, crate::trends::checks::Val)> = a
        .phis(Flow::Shear)
        .into_iter()
        .filter_map(|phi| {
            l.chirality(Flow::Shear, phi, Quantity::LambdaOverEta)
                .map(|(_, odd)| (phi, odd))
        })
        .collect();
    let mut out = Vec::new();
    for w in vals.windows(2) {
        let ((p0, o0), (p1, o1)) = (w[0], w[1]);
        if o0.mean * o1.mean < 0.0 {
            out.push((p0, p1, o0.sign_shown() && o1.sign_shown()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{AggregateRow, Estimate, same_phi};

    fn row(model: Model, phi: f64, q: Quantity, mean: f64) -> AggregateRow {
        AggregateRow {
            model,
            flow: Flow::Shear,
            phi,
            sign: 1,
            quantity: q,
            n: 5,
            n_derived: 0,
            mean,
            se: Some(0.01),
        }
    }

    #[test]
    fn conventions_flip_odd_quantities_and_swap_the_ratchets() {
        let a = Aggregates::new([
            row(Model::RatchetCw, 0.7, Quantity::LambdaOverEta, 0.2),
            row(Model::RatchetCcw, 0.7, Quantity::LambdaOverEta, -0.1),
            row(Model::RatchetCw, 0.7, Quantity::Eta, 30.0),
        ]);
        let get = |a: &Aggregates, m, q| a.get(Flow::Shear, m, 0.7, 1, q).map(|e: Estimate| e.mean);
        let flipped = Convention::ALL[1].apply(&a);
        assert_eq!(
            get(&flipped, Model::RatchetCw, Quantity::LambdaOverEta),
            Some(-0.2)
        );
        assert_eq!(get(&flipped, Model::RatchetCw, Quantity::Eta), Some(30.0));
        let swapped = Convention::ALL[2].apply(&a);
        assert_eq!(
            get(&swapped, Model::RatchetCcw, Quantity::LambdaOverEta),
            Some(0.2)
        );
        assert_eq!(get(&swapped, Model::RatchetCcw, Quantity::Eta), Some(30.0));
        assert_eq!(get(&swapped, Model::RatchetCw, Quantity::Eta), None);
    }

    #[test]
    fn a_sign_change_of_the_odd_part_is_found_and_graded() {
        // odd = ½(I − II): +0.05, +0.005, −0.05 at φ = 0.6, 0.65, 0.7 (se 0.007)
        let mut rows = Vec::new();
        for (phi, i, ii) in [(0.6, 0.1, 0.0), (0.65, 0.01, 0.0), (0.7, 0.0, 0.1)] {
            rows.push(row(Model::RatchetCw, phi, Quantity::LambdaOverEta, i));
            rows.push(row(Model::RatchetCcw, phi, Quantity::LambdaOverEta, ii));
        }
        let a = Aggregates::new(rows);
        let ch = sign_changes(&a);
        assert_eq!(ch.len(), 1);
        let (p0, p1, strict) = ch[0];
        assert!(same_phi(p0, 0.65) && same_phi(p1, 0.7));
        // |0.005| is inside one standard error (0.5·√2·0.01 ≈ 0.007)
        assert!(!strict);
    }
}
