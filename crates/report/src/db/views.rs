//! The result views of one campaign (aggregates, rate and chirality parity, mirror
//! consistency), each row read by column name and filtered to the selected friction
//! variant.

use std::path::PathBuf;
use std::str::FromStr;

use oddflow_orchestrator::{Cell, Filter, Store, Table, View};

use super::Database;
use crate::data::{
    AggregateRow, Aggregates, ChiralityParityRow, MirrorRow, Quantity, RateParityRow, Tables,
};
use crate::error::ReportError;

impl Database {
    /// The friction variants of a campaign that have results, defaults (empty) first.
    pub async fn variants(&self, campaign: &str) -> Result<Vec<String>, ReportError> {
        let t = self.view(View::Aggregates, campaign).await?;
        let mut out: Vec<String> = Vec::new();
        let col = self.col(&t, "variant")?;
        for row in &t.rows {
            let v = self.text(&row[col], "variant")?;
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out.sort();
        Ok(out)
    }

    /// Every table the report shows, for one campaign.
    pub async fn tables(&self, campaign: &str) -> Result<Tables, ReportError> {
        Ok(Tables {
            aggregates: self.aggregates(campaign).await?,
            rate_parity: self.rate_parity(campaign).await?,
            chirality_parity: self.chirality_parity(campaign).await?,
            mirror: self.mirror(campaign).await?,
        })
    }

    /// A view of one campaign.
    async fn view(&self, view: View, campaign: &str) -> Result<Table, ReportError> {
        let filter = Filter {
            campaign: Some(campaign.to_owned()),
            ..Filter::default()
        };
        self.store
            .table(view, &filter)
            .await
            .map_err(|e| self.store_err(e))
    }

    /// The rows of a view of one campaign and the selected variant, as column lookups.
    async fn rows(&self, view: View, campaign: &str) -> Result<Rows, ReportError> {
        let table = self.view(view, campaign).await?;
        let variant = self.col(&table, "variant")?;
        let rows = table
            .rows
            .iter()
            .filter(|r| matches!(&r[variant], Cell::Text(v) if *v == self.variant))
            .cloned()
            .collect();
        Ok(Rows {
            columns: table.columns,
            rows,
        })
    }

    /// The rows of a view of one campaign (selected variant) whose quantity this version
    /// knows, each read by `read`.
    async fn read_rows<T>(
        &self,
        view: View,
        campaign: &str,
        read: impl Fn(&RowRef<'_>, Quantity) -> Result<T, ReportError>,
    ) -> Result<Vec<T>, ReportError> {
        let t = self.rows(view, campaign).await?;
        let mut out = Vec::new();
        for r in t.iter() {
            if let Some(quantity) = r.quantity()? {
                out.push(read(&r, quantity)?);
            }
        }
        Ok(out)
    }

    fn col(&self, t: &Table, name: &str) -> Result<usize, ReportError> {
        t.column(name)
            .ok_or_else(|| self.corrupt(format!("view without column {name}")))
    }

    fn text(&self, c: &Cell, name: &str) -> Result<String, ReportError> {
        match c {
            Cell::Text(s) => Ok(s.clone()),
            other => Err(self.corrupt(format!("column {name}: {other:?} is not text"))),
        }
    }

    /// The `aggregates` view of a campaign.
    pub async fn aggregates(&self, campaign: &str) -> Result<Aggregates, ReportError> {
        let out = self
            .read_rows(View::Aggregates, campaign, |r, quantity| {
                Ok(AggregateRow {
                    model: r.parse("model")?,
                    flow: r.parse("flow")?,
                    phi: r.coord("phi")?,
                    sign: r.sign("sign")?,
                    quantity,
                    n: r.int("n")?,
                    n_derived: r.int("n_derived")?,
                    mean: r.value("mean")?.unwrap_or(f64::NAN),
                    se: r.value("se")?,
                })
            })
            .await?;
        Ok(Aggregates::new(out))
    }

    /// The `rate_parity` view of a campaign, sorted (flow, model, φ, quantity).
    pub async fn rate_parity(&self, campaign: &str) -> Result<Vec<RateParityRow>, ReportError> {
        let mut out = self
            .read_rows(View::RateParity, campaign, |r, quantity| {
                Ok(RateParityRow {
                    flow: r.parse("flow")?,
                    model: r.parse("model")?,
                    phi: r.coord("phi")?,
                    quantity,
                    even: r.value("even")?.unwrap_or(f64::NAN),
                    odd: r.value("odd")?.unwrap_or(f64::NAN),
                    se: r.value("se")?,
                    n_derived: r.int("n_derived")?,
                })
            })
            .await?;
        out.sort_by(|a, b| {
            (a.flow, a.model)
                .cmp(&(b.flow, b.model))
                .then(a.phi.total_cmp(&b.phi))
                .then(a.quantity.cmp(&b.quantity))
        });
        Ok(out)
    }

    /// The `chirality_parity` view of a campaign, sorted (flow, φ, sign descending, quantity).
    pub async fn chirality_parity(
        &self,
        campaign: &str,
    ) -> Result<Vec<ChiralityParityRow>, ReportError> {
        let mut out = self
            .read_rows(View::ChiralityParity, campaign, |r, quantity| {
                Ok(ChiralityParityRow {
                    flow: r.parse("flow")?,
                    phi: r.coord("phi")?,
                    sign: r.sign("sign")?,
                    quantity,
                    even: r.value("even")?.unwrap_or(f64::NAN),
                    odd: r.value("odd")?.unwrap_or(f64::NAN),
                    se: r.value("se")?,
                    n_derived: r.int("n_derived")?,
                })
            })
            .await?;
        out.sort_by(|a, b| {
            a.flow
                .cmp(&b.flow)
                .then(a.phi.total_cmp(&b.phi))
                .then(b.sign.cmp(&a.sign))
                .then(a.quantity.cmp(&b.quantity))
        });
        Ok(out)
    }

    /// The `chirality_parity` rows of a campaign whose quantity is λ/η or a part's
    /// contribution to it (`<part>.lambda_over_eta`), with the quantity's name: the
    /// quantities the report's [`Quantity`] does not list are read here by name.
    pub async fn chirality_parts(
        &self,
        campaign: &str,
    ) -> Result<Vec<ChiralityPartRow>, ReportError> {
        let t = self.rows(View::ChiralityParity, campaign).await?;
        let mut out = Vec::new();
        for r in t.iter() {
            let quantity = r.text("quantity")?;
            if quantity != "lambda_over_eta" && !quantity.ends_with(".lambda_over_eta") {
                continue;
            }
            out.push(ChiralityPartRow {
                flow: r.parse("flow")?,
                phi: r.coord("phi")?,
                sign: r.sign("sign")?,
                part: quantity
                    .strip_suffix(".lambda_over_eta")
                    .unwrap_or("total")
                    .to_owned(),
                even: r.value("even")?,
                odd: r.value("odd")?,
                se: r.value("se")?,
                seeds: r.int("n_cw")?.min(r.int("n_ccw")?),
            });
        }
        Ok(out)
    }

    /// The `mirror_consistency` view of a campaign, sorted (flow, relation, model, sign
    /// descending, φ, quantity).
    pub async fn mirror(&self, campaign: &str) -> Result<Vec<MirrorRow>, ReportError> {
        let mut out = self
            .read_rows(View::Mirror, campaign, |r, quantity| {
                Ok(MirrorRow {
                    flow: r.parse("flow")?,
                    relation: r.text("relation")?,
                    model_a: r.parse("model_a")?,
                    sign_a: r.sign("sign_a")?,
                    model_b: r.parse("model_b")?,
                    sign_b: r.sign("sign_b")?,
                    phi: r.coord("phi")?,
                    quantity,
                    discrepancy: r.value("discrepancy")?.unwrap_or(f64::NAN),
                    se: r.value("se")?,
                })
            })
            .await?;
        out.sort_by(|a, b| {
            (
                a.flow,
                &a.relation,
                a.model_a,
                std::cmp::Reverse(a.sign_a),
                a.model_b,
            )
                .cmp(&(
                    b.flow,
                    &b.relation,
                    b.model_a,
                    std::cmp::Reverse(b.sign_a),
                    b.model_b,
                ))
                .then(a.phi.total_cmp(&b.phi))
                .then(a.quantity.cmp(&b.quantity))
        });
        Ok(out)
    }
}

/// Rows of a view with their column names.
struct Rows {
    columns: Vec<&'static str>,
    rows: Vec<Vec<Cell>>,
}

impl Rows {
    fn iter(&self) -> impl Iterator<Item = RowRef<'_>> {
        self.rows.iter().map(|cells| RowRef {
            columns: &self.columns,
            cells,
        })
    }
}

/// One row of the chirality-parity view for λ/η (`part` "total") or one part's
/// contribution to it.
#[derive(Clone, Debug, PartialEq)]
pub struct ChiralityPartRow {
    /// Flow.
    pub flow: oddflow_runner::Flow,
    /// φ.
    pub phi: f64,
    /// Rate sign.
    pub sign: i32,
    /// "total", or the part (`stress_by_source` key).
    pub part: String,
    /// ½(I + II).
    pub even: Option<f64>,
    /// ½(I − II).
    pub odd: Option<f64>,
    /// Standard error of either.
    pub se: Option<f64>,
    /// Seeds of the ratchet with fewer.
    pub seeds: i64,
}

/// One row of a view, read by column name.
struct RowRef<'a> {
    columns: &'a [&'static str],
    cells: &'a [Cell],
}

impl RowRef<'_> {
    fn cell(&self, name: &str) -> Result<&Cell, ReportError> {
        self.columns
            .iter()
            .position(|c| *c == name)
            .map(|i| &self.cells[i])
            .ok_or_else(|| corrupt_row(format!("view without column {name}")))
    }

    fn text(&self, name: &str) -> Result<String, ReportError> {
        match self.cell(name)? {
            Cell::Text(s) => Ok(s.clone()),
            c => Err(corrupt_row(format!("column {name}: {c:?} is not text"))),
        }
    }

    fn parse<T: FromStr<Err = String>>(&self, name: &str) -> Result<T, ReportError> {
        self.text(name)?
            .parse()
            .map_err(|e: String| corrupt_row(format!("column {name}: {e}")))
    }

    fn int(&self, name: &str) -> Result<i64, ReportError> {
        match self.cell(name)? {
            Cell::Int(i) | Cell::Sign(i) => Ok(*i),
            c => Err(corrupt_row(format!(
                "column {name}: {c:?} is not an integer"
            ))),
        }
    }

    fn sign(&self, name: &str) -> Result<i32, ReportError> {
        let s = self.int(name)?;
        i32::try_from(s).map_err(|_| corrupt_row(format!("column {name}: {s} is not a sign")))
    }

    fn coord(&self, name: &str) -> Result<f64, ReportError> {
        match self.cell(name)? {
            Cell::Coord(x) => Ok(*x),
            Cell::Value(Some(x)) => Ok(*x),
            c => Err(corrupt_row(format!("column {name}: {c:?} is not a number"))),
        }
    }

    fn value(&self, name: &str) -> Result<Option<f64>, ReportError> {
        match self.cell(name)? {
            Cell::Value(v) => Ok(*v),
            Cell::Coord(x) => Ok(Some(*x)),
            c => Err(corrupt_row(format!("column {name}: {c:?} is not a number"))),
        }
    }

    /// The quantity of a row; `None` (with a warning) for one this version does not know.
    fn quantity(&self) -> Result<Option<Quantity>, ReportError> {
        let name = self.text("quantity")?;
        let q = Quantity::from_name(&name);
        if q.is_none() {
            tracing::warn!(quantity = %name, "skipping a quantity this report does not know");
        }
        Ok(q)
    }
}

fn corrupt_row(message: String) -> ReportError {
    ReportError::Corrupt {
        path: PathBuf::from("(view)"),
        message,
    }
}
