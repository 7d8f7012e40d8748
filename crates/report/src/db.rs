//! Reading a results database through the orchestrator's store (so that one crate
//! knows the schema): which campaigns it holds, a campaign's definition, the aggregate,
//! parity and mirror views, the spring constants the runs used, and stored scenes (to
//! re-run a state point for a snapshot). A SQLite file is opened read-only: the report
//! never writes to it. One written by an older oddflow is copied to a temporary file,
//! and the copy is brought up to date. A `postgres://` URL is read in place.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use oddflow_orchestrator::{
    Cell, DbStore, Filter, JobResult, OrchestratorError, PgOptions, SqliteStore, Store,
    StoreOptions, Table, View, is_postgres_url,
};
use oddflow_runner::{Flow, Model, Numerics, Scene};

use crate::data::{
    AggregateRow, Aggregates, ChiralityParityRow, MirrorRow, Quantity, RateParityRow, Tables,
};
use crate::error::ReportError;

/// Job counts of one campaign's current revision (the `campaign_status` view).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CampaignCounts {
    /// Campaign name.
    pub name: String,
    /// Jobs of the current revision.
    pub jobs: i64,
    /// Finished with a result.
    pub done: i64,
    /// Failed permanently.
    pub failed: i64,
    /// Filled from a mirror image.
    pub derived: i64,
    /// Still pending or running.
    pub unfinished: i64,
    /// The builds that made the results, first used first: (build, results); results
    /// stored before builds were recorded count as "unknown build".
    pub builds: Vec<(String, i64)>,
}

/// A campaign's parameters, from its stored definition.
#[derive(Clone, Debug)]
pub struct CampaignInfo {
    /// Job counts.
    pub counts: CampaignCounts,
    /// Current revision.
    pub revision: String,
    /// `simulate` or `derive`.
    pub symmetry: String,
    /// Models of the grid.
    pub models: Vec<Model>,
    /// Flows of the grid.
    pub flows: Vec<Flow>,
    /// Areal fractions of the grid, ascending.
    pub phi: Vec<f64>,
    /// Rate signs of the grid.
    pub rates: Vec<i32>,
    /// Seeds of the grid.
    pub seeds: Vec<u64>,
    /// Number of particles N.
    pub particles: usize,
    /// Total strain of each run.
    pub strain: f64,
    /// Strain where averaging starts.
    pub average_from: f64,
    /// Numerical parameters shared by the runs (`None` if the stored form is not readable).
    pub numerics: Option<Numerics>,
    /// The `[[stiffness]]` entries, as stored (JSON), if any.
    pub stiffness_entries: Vec<String>,
}

/// Spring constants and contact bounds of the finished runs at one (model, flow, φ).
#[derive(Clone, Debug, PartialEq)]
pub struct StiffnessRow {
    /// Friction model.
    pub model: Model,
    /// Flow.
    pub flow: Flow,
    /// Areal fraction φ.
    pub phi: f64,
    /// Smallest and largest k_n used.
    pub kn: (f64, f64),
    /// Smallest and largest k_t used.
    pub kt: (f64, f64),
    /// Largest overlap over the runs, in a.
    pub max_overlap: f64,
    /// Largest tangential stretch over the runs, in a.
    pub max_stretch: f64,
    /// Finished runs.
    pub runs: i64,
}

/// A read-only connection to a results database.
#[derive(Debug)]
pub struct Database {
    store: DbStore,
    path: PathBuf,
    /// The friction variant whose rows are read (empty: the defaults).
    variant: String,
    /// Temporary directory of an upgraded copy, removed on close.
    copy: Option<PathBuf>,
}

impl Database {
    /// Opens an existing database read-only: a SQLite file or a `postgres://` URL.
    pub async fn open(path: &Path) -> Result<Database, ReportError> {
        let name = path.to_string_lossy().into_owned();
        let shown = PathBuf::from(shown_db(path));
        let store_err = |e: OrchestratorError| ReportError::Store {
            path: shown.clone(),
            message: e.to_string(),
        };
        let mut copy = None;
        let store = if is_postgres_url(&name) {
            DbStore::open(&name, &StoreOptions::default(), &PgOptions::default())
                .await
                .map_err(store_err)?
        } else {
            let read_only = StoreOptions {
                create: false,
                read_only: true,
                ..StoreOptions::default()
            };
            match SqliteStore::open(path, &read_only).await {
                Ok(s) => DbStore::Sqlite(s),
                Err(OrchestratorError::NoDatabase { .. }) => {
                    return Err(ReportError::NoDatabase {
                        path: path.to_owned(),
                    });
                }
                Err(OrchestratorError::SchemaTooOld { .. }) => {
                    let (dir, store) = Self::upgraded_copy(path).await?;
                    copy = Some(dir);
                    store
                }
                Err(e) => return Err(store_err(e)),
            }
        };
        Ok(Database {
            store,
            path: shown,
            variant: String::new(),
            copy,
        })
    }

    /// A database of an older schema: copied to a temporary directory, the copy migrated.
    async fn upgraded_copy(path: &Path) -> Result<(PathBuf, DbStore), ReportError> {
        let dir = std::env::temp_dir().join(format!(
            "oddflow-report-upgrade-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ));
        let io = |e| ReportError::Io {
            path: dir.clone(),
            source: e,
        };
        std::fs::create_dir_all(&dir).map_err(io)?;
        let file = dir.join("upgraded.sqlite");
        std::fs::copy(path, &file).map_err(|e| ReportError::Io {
            path: path.to_owned(),
            source: e,
        })?;
        tracing::info!(
            "{} has an older schema: reading an upgraded copy",
            path.display()
        );
        let opts = StoreOptions {
            create: false,
            ..StoreOptions::default()
        };
        let store = SqliteStore::open(&file, &opts)
            .await
            .map_err(|e| ReportError::Store {
                path: path.to_owned(),
                message: e.to_string(),
            })?;
        Ok((dir, DbStore::Sqlite(store)))
    }

    /// Reads the rows of friction variant `variant` (e.g. `"slip"`; empty for the
    /// defaults) from now on.
    pub fn select_variant(&mut self, variant: &str) {
        variant.clone_into(&mut self.variant);
    }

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

    /// The database file (or URL).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the connection (and removes an upgraded copy).
    pub async fn close(&self) {
        self.store.close().await;
        if let Some(dir) = &self.copy {
            let _ = std::fs::remove_dir_all(dir);
        }
    }

    fn store_err(&self, e: OrchestratorError) -> ReportError {
        ReportError::Store {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn corrupt(&self, message: String) -> ReportError {
        ReportError::Corrupt {
            path: self.path.clone(),
            message,
        }
    }

    /// Job counts of every campaign, by name.
    pub async fn campaigns(&self) -> Result<Vec<CampaignCounts>, ReportError> {
        let statuses = self
            .store
            .status(None)
            .await
            .map_err(|e| self.store_err(e))?;
        Ok(statuses
            .into_iter()
            .map(|s| CampaignCounts {
                name: s.campaign,
                jobs: s.jobs,
                done: s.done,
                failed: s.failed,
                derived: s.derived,
                unfinished: s.pending + s.running,
                builds: s
                    .builds
                    .iter()
                    .filter(|b| b.results > 0)
                    .map(|b| (b.build.clone(), b.results))
                    .collect(),
            })
            .collect())
    }

    /// The requested campaign, or the one with the most finished jobs (ties: first by name).
    pub async fn choose_campaign(
        &self,
        requested: Option<&str>,
    ) -> Result<CampaignCounts, ReportError> {
        let all = self.campaigns().await?;
        let names = || {
            all.iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let chosen = match requested {
            Some(name) => {
                all.iter()
                    .find(|c| c.name == name)
                    .ok_or_else(|| ReportError::Campaign {
                        path: self.path.clone(),
                        message: format!(
                            "no campaign {name:?}; campaigns here: {}",
                            if all.is_empty() {
                                "none".into()
                            } else {
                                names()
                            }
                        ),
                    })?
            }
            None => all
                .iter()
                .max_by(|a, b| a.done.cmp(&b.done).then(b.name.cmp(&a.name)))
                .ok_or_else(|| ReportError::Campaign {
                    path: self.path.clone(),
                    message: "holds no campaign yet".into(),
                })?,
        };
        Ok(chosen.clone())
    }

    /// The parameters of a campaign's current revision.
    pub async fn campaign_info(&self, counts: CampaignCounts) -> Result<CampaignInfo, ReportError> {
        let def = self
            .store
            .definition(&counts.name)
            .await
            .map_err(|e| self.store_err(e))?
            .ok_or_else(|| {
                self.corrupt(format!(
                    "campaign {:?} has no stored definition",
                    counts.name
                ))
            })?;
        let json: serde_json::Value = serde_json::from_str(&def.definition).map_err(|e| {
            self.corrupt(format!(
                "campaign {:?}: definition is not JSON: {e}",
                counts.name
            ))
        })?;
        parse_definition(&json, counts, def.revision, def.symmetry).map_err(|m| self.corrupt(m))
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
        let t = self.rows(View::Aggregates, campaign).await?;
        let mut out = Vec::new();
        for r in t.iter() {
            let Some(quantity) = r.quantity()? else {
                continue;
            };
            out.push(AggregateRow {
                model: r.parse("model")?,
                flow: r.parse("flow")?,
                phi: r.coord("phi")?,
                sign: r.sign("sign")?,
                quantity,
                n: r.int("n")?,
                n_derived: r.int("n_derived")?,
                mean: r.value("mean")?.unwrap_or(f64::NAN),
                se: r.value("se")?,
            });
        }
        Ok(Aggregates::new(out))
    }

    /// The `rate_parity` view of a campaign, sorted (flow, model, φ, quantity).
    pub async fn rate_parity(&self, campaign: &str) -> Result<Vec<RateParityRow>, ReportError> {
        let t = self.rows(View::RateParity, campaign).await?;
        let mut out = Vec::new();
        for r in t.iter() {
            let Some(quantity) = r.quantity()? else {
                continue;
            };
            out.push(RateParityRow {
                flow: r.parse("flow")?,
                model: r.parse("model")?,
                phi: r.coord("phi")?,
                quantity,
                even: r.value("even")?.unwrap_or(f64::NAN),
                odd: r.value("odd")?.unwrap_or(f64::NAN),
                se: r.value("se")?,
                n_derived: r.int("n_derived")?,
            });
        }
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
        let t = self.rows(View::ChiralityParity, campaign).await?;
        let mut out = Vec::new();
        for r in t.iter() {
            let Some(quantity) = r.quantity()? else {
                continue;
            };
            out.push(ChiralityParityRow {
                flow: r.parse("flow")?,
                phi: r.coord("phi")?,
                sign: r.sign("sign")?,
                quantity,
                even: r.value("even")?.unwrap_or(f64::NAN),
                odd: r.value("odd")?.unwrap_or(f64::NAN),
                se: r.value("se")?,
                n_derived: r.int("n_derived")?,
            });
        }
        out.sort_by(|a, b| {
            a.flow
                .cmp(&b.flow)
                .then(a.phi.total_cmp(&b.phi))
                .then(b.sign.cmp(&a.sign))
                .then(a.quantity.cmp(&b.quantity))
        });
        Ok(out)
    }

    /// The `mirror_consistency` view of a campaign, sorted (flow, relation, model, sign
    /// descending, φ, quantity).
    pub async fn mirror(&self, campaign: &str) -> Result<Vec<MirrorRow>, ReportError> {
        let t = self.rows(View::Mirror, campaign).await?;
        let mut out = Vec::new();
        for r in t.iter() {
            let Some(quantity) = r.quantity()? else {
                continue;
            };
            out.push(MirrorRow {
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
            });
        }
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

    async fn job_results(&self, campaign: &str) -> Result<Vec<JobResult>, ReportError> {
        self.store
            .job_results(campaign)
            .await
            .map_err(|e| self.store_err(e))
    }

    fn parse_name<T: FromStr<Err = String>>(
        &self,
        text: &str,
        what: &str,
    ) -> Result<T, ReportError> {
        text.parse()
            .map_err(|e: String| self.corrupt(format!("{what}: {e}")))
    }

    fn result_value(&self, json: &str) -> Result<serde_json::Value, ReportError> {
        serde_json::from_str(json).map_err(|e| self.corrupt(format!("result_json: {e}")))
    }

    /// Engagement statistics and contact fabric at +ṡ, means over seeds, per (variant,
    /// flow, model, φ) of every variant; a derived job takes its source's (the
    /// engagement statistics and F:D̂ are even under the symmetries, F:Ĝ takes the
    /// job's odd parity).
    pub async fn engagement(
        &self,
        campaign: &str,
    ) -> Result<
        std::collections::BTreeMap<(String, Flow, Model, i64), crate::rules::ContactStats>,
        ReportError,
    > {
        let mut out: std::collections::BTreeMap<_, crate::rules::ContactStats> = Default::default();
        for j in self.job_results(campaign).await? {
            let Some(json) = j.result_json.as_deref().filter(|_| j.sign == 1) else {
                continue;
            };
            let model: Model = self.parse_name(&j.model, "model")?;
            let flow: Flow = self.parse_name(&j.flow, "flow")?;
            // the fabric's F:Ĝ is odd: a job filled from its mirror image takes the sign
            let parity = j.odd_parity as f64;
            let v = self.result_value(json)?;
            let Some(e) = v.get("engagement").filter(|e| !e.is_null()) else {
                continue;
            };
            let num = |k: &str| e.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0);
            let s = out
                .entry((j.variant.clone(), flow, model, (j.phi * 1e9).round() as i64))
                .or_default();
            s.n += 1;
            s.lifetime_strain += num("lifetime_strain");
            s.releases += num("releases_per_particle_strain");
            s.held_per_step += num("held_per_step");
            if let (Some(d), Some(g)) = (
                v.get("fabric_d").and_then(|x| x.as_f64()),
                v.get("fabric_g").and_then(|x| x.as_f64()),
            ) {
                s.n_fabric += 1;
                s.fabric_d += d;
                s.fabric_g += parity * g;
            }
        }
        for s in out.values_mut() {
            let n = f64::from(s.n.max(1));
            s.lifetime_strain /= n;
            s.releases /= n;
            s.held_per_step /= n;
            let nf = f64::from(s.n_fabric.max(1));
            s.fabric_d /= nf;
            s.fabric_g /= nf;
        }
        Ok(out)
    }

    /// Spring constants and contact bounds of the finished runs, per (flow, model, φ).
    pub async fn stiffness(&self, campaign: &str) -> Result<Vec<StiffnessRow>, ReportError> {
        let mut out: Vec<StiffnessRow> = Vec::new();
        for j in self.job_results(campaign).await? {
            if j.state != "done" || j.variant != self.variant {
                continue;
            }
            let Some(json) = j.result_json.as_deref() else {
                continue;
            };
            let v = self.result_value(json)?;
            let num = |k: &str| {
                v.get(k)
                    .and_then(|x| x.as_f64())
                    .ok_or_else(|| self.corrupt(format!("result_json of job {}: no {k}", j.id)))
            };
            let (kn, kt) = (num("kn")?, num("kt")?);
            let (overlap, stretch) = (num("max_overlap")?, num("max_stretch")?);
            let model: Model = self.parse_name(&j.model, "model")?;
            let flow: Flow = self.parse_name(&j.flow, "flow")?;
            match out
                .iter_mut()
                .find(|r| r.model == model && r.flow == flow && r.phi == j.phi)
            {
                Some(r) => {
                    r.kn = (r.kn.0.min(kn), r.kn.1.max(kn));
                    r.kt = (r.kt.0.min(kt), r.kt.1.max(kt));
                    r.max_overlap = r.max_overlap.max(overlap);
                    r.max_stretch = r.max_stretch.max(stretch);
                    r.runs += 1;
                }
                None => out.push(StiffnessRow {
                    model,
                    flow,
                    phi: j.phi,
                    kn: (kn, kn),
                    kt: (kt, kt),
                    max_overlap: overlap,
                    max_stretch: stretch,
                    runs: 1,
                }),
            }
        }
        out.sort_by(|a, b| {
            (a.flow, a.model)
                .cmp(&(b.flow, b.model))
                .then(a.phi.total_cmp(&b.phi))
        });
        Ok(out)
    }

    /// The stored scene of the campaign's job of `model` in `flow` at positive rate whose
    /// φ is closest to `phi` (lowest seed first), if the campaign has one.
    pub async fn scene_near(
        &self,
        campaign: &str,
        model: Model,
        flow: Flow,
        phi: f64,
    ) -> Result<Option<Scene>, ReportError> {
        let jobs = self.job_results(campaign).await?;
        let best = jobs
            .iter()
            .filter(|j| {
                j.variant == self.variant && j.model == model.name() && j.flow == flow.name()
            })
            .min_by(|a, b| {
                (a.phi - phi)
                    .abs()
                    .total_cmp(&(b.phi - phi).abs())
                    .then(b.sign.cmp(&a.sign))
                    .then(a.seed.cmp(&b.seed))
            });
        best.map(|j| {
            serde_json::from_str(&j.scene).map_err(|e| {
                self.corrupt(format!(
                    "stored scene of {model} {flow} is not a scene: {e}"
                ))
            })
        })
        .transpose()
    }
}

/// How a database is named in messages and pages: a file by its path, a server by its
/// URL without password.
pub fn shown_db(path: &Path) -> String {
    let name = path.to_string_lossy();
    if is_postgres_url(&name) {
        oddflow_orchestrator::redact(&name)
    } else {
        name.into_owned()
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

/// Reads the fields the report shows from a stored campaign definition (the
/// orchestrator's `Campaign` as canonical JSON).
fn parse_definition(
    json: &serde_json::Value,
    counts: CampaignCounts,
    revision: String,
    symmetry: String,
) -> Result<CampaignInfo, String> {
    let name = counts.name.clone();
    let field = |key: &str| {
        json.get(key)
            .ok_or_else(|| format!("campaign {name:?}: definition lacks {key:?}"))
    };
    let number = |key: &str| {
        field(key)?
            .as_f64()
            .ok_or_else(|| format!("campaign {name:?}: definition field {key:?} is not a number"))
    };
    let list = |key: &str| -> Result<Vec<serde_json::Value>, String> {
        field(key)?
            .as_array()
            .cloned()
            .ok_or_else(|| format!("campaign {name:?}: definition field {key:?} is not a list"))
    };
    let parse_each = |key: &str| -> Result<Vec<String>, String> {
        list(key)?
            .iter()
            .map(|v| {
                v.as_str()
                    .map(str::to_owned)
                    .ok_or_else(|| format!("campaign {name:?}: {key:?} holds a non-string"))
            })
            .collect()
    };
    let models = parse_each("models")?
        .iter()
        .map(|s| s.parse::<Model>())
        .collect::<Result<Vec<_>, _>>()?;
    let flows = parse_each("flows")?
        .iter()
        .map(|s| s.parse::<Flow>())
        .collect::<Result<Vec<_>, _>>()?;
    let nums = |key: &str| -> Result<Vec<f64>, String> {
        list(key)?
            .iter()
            .map(|v| {
                v.as_f64()
                    .ok_or_else(|| format!("campaign {name:?}: {key:?} holds a non-number"))
            })
            .collect()
    };
    let mut phi = nums("phi")?;
    phi.sort_by(f64::total_cmp);
    Ok(CampaignInfo {
        revision,
        symmetry,
        models,
        flows,
        phi,
        rates: nums("rates")?.into_iter().map(|r| r as i32).collect(),
        seeds: nums("seeds")?.into_iter().map(|s| s as u64).collect(),
        particles: number("particles")? as usize,
        strain: number("strain")?,
        average_from: number("average_from")?,
        // a definition stored before numerics revision 2 has no `events`: it ran lagged
        numerics: json.get("numerics").and_then(|v| {
            let mut v = v.clone();
            if let Some(o) = v.as_object_mut() {
                o.entry("events").or_insert_with(|| {
                    serde_json::Value::from(oddflow_runner::Events::LEGACY.name())
                });
            }
            serde_json::from_value(v).ok()
        }),
        stiffness_entries: json
            .get("stiffness")
            .and_then(|v| v.as_array())
            .map(|a| a.iter().map(|e| e.to_string()).collect())
            .unwrap_or_default(),
        counts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definition_fields_are_read() {
        let json = serde_json::json!({
            "name": "q", "models": ["smooth", "ratchet-ccw"], "flows": ["shear"], "phi": [0.6, 0.3],
            "rates": [1, -1], "seeds": [1, 2], "particles": 150, "strain": 15.0, "average_from": 3.0,
            "numerics": {"delta": 0.001}, "stiffness": [], "symmetry": "simulate", "checkpoint_every": 1.0
        });
        let counts = CampaignCounts {
            name: "q".into(),
            ..CampaignCounts::default()
        };
        let info = parse_definition(&json, counts, "r1".into(), "simulate".into()).unwrap();
        assert_eq!(info.models, [Model::Smooth, Model::RatchetCcw]);
        assert_eq!(info.phi, [0.3, 0.6]);
        assert_eq!(
            (info.particles, info.strain, info.average_from),
            (150, 15.0, 3.0)
        );
        assert_eq!(info.seeds, [1, 2]);
        assert_eq!(info.numerics.map(|n| n.delta), Some(0.001));
    }

    #[test]
    fn definition_without_particles_is_refused_by_name() {
        let json = serde_json::json!({"models": [], "flows": [], "phi": [], "rates": [], "seeds": [], "strain": 1.0, "average_from": 0.0});
        let counts = CampaignCounts {
            name: "q".into(),
            ..CampaignCounts::default()
        };
        let err = parse_definition(&json, counts, "r".into(), "simulate".into()).unwrap_err();
        assert!(err.contains("\"particles\""), "{err}");
    }
}
