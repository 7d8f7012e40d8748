//! Reading a results database, read-only: which campaigns it holds, a campaign's
//! definition, the aggregate, parity and mirror views of the migrations, the spring
//! constants the runs used, and stored scenes (to re-run a state point for a snapshot).
//! The report never writes to the database and never migrates it.

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use oddflow_runner::{Flow, Model, Numerics, Scene};
use sqlx::Row;
use sqlx::sqlite::{SqliteConnectOptions, SqlitePool, SqlitePoolOptions, SqliteRow};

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
    pool: SqlitePool,
    path: PathBuf,
    /// The friction variant whose rows are read (empty: the defaults), or `None` for a
    /// database written before variants existed (every row is the default then).
    variant: Option<String>,
}

impl Database {
    /// Opens an existing database read-only.
    pub async fn open(path: &Path) -> Result<Database, ReportError> {
        if !path.exists() {
            return Err(ReportError::NoDatabase {
                path: path.to_owned(),
            });
        }
        let connect = SqliteConnectOptions::new()
            .filename(path)
            .read_only(true)
            .create_if_missing(false)
            .busy_timeout(Duration::from_secs(30));
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(connect)
            .await
            .map_err(|source| ReportError::Database {
                path: path.to_owned(),
                context: "opening read-only".into(),
                source,
            })?;
        let mut db = Database {
            pool,
            path: path.to_owned(),
            variant: None,
        };
        db.check_schema().await?;
        let has_variants: i64 = sqlx::query_scalar(
            "SELECT COUNT(*) FROM pragma_table_info('aggregates') WHERE name = 'variant'",
        )
        .fetch_one(&db.pool)
        .await
        .map_err(db.err("reading the schema"))?;
        if has_variants > 0 {
            db.variant = Some(String::new());
        }
        Ok(db)
    }

    /// Reads the rows of friction variant `variant` (e.g. `"slip"`; empty for the
    /// defaults) from now on. A database without variants has only the default.
    pub fn select_variant(&mut self, variant: &str) {
        if self.variant.is_some() {
            self.variant = Some(variant.to_owned());
        }
    }

    /// The friction variants of a campaign that have results, defaults (empty) first.
    pub async fn variants(&self, campaign: &str) -> Result<Vec<String>, ReportError> {
        if self.variant.is_none() {
            return Ok(vec![String::new()]);
        }
        sqlx::query_scalar(
            "SELECT DISTINCT variant FROM aggregates WHERE campaign = ? ORDER BY variant",
        )
        .bind(campaign)
        .fetch_all(&self.pool)
        .await
        .map_err(self.err("reading the friction variants"))
    }

    /// `sql` restricted to the selected variant: `WHERE campaign = ?` (or
    /// `j.campaign = ?`) gains `AND variant = ?`, bound second.
    fn scoped(&self, sql: &str) -> String {
        if self.variant.is_none() {
            return sql.to_owned();
        }
        sql.replacen(
            "WHERE j.campaign = ?",
            "WHERE j.campaign = ? AND j.variant = ?",
            1,
        )
        .replacen(
            "WHERE campaign = ?",
            "WHERE campaign = ? AND variant = ?",
            1,
        )
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the connection.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    fn err(&self, context: &str) -> impl FnOnce(sqlx::Error) -> ReportError + '_ {
        let context = context.to_owned();
        move |source| ReportError::Database {
            path: self.path.clone(),
            context,
            source,
        }
    }

    fn corrupt(&self, message: String) -> ReportError {
        ReportError::Corrupt {
            path: self.path.clone(),
            message,
        }
    }

    async fn check_schema(&self) -> Result<(), ReportError> {
        let needed = [
            "campaign_status",
            "aggregates",
            "rate_parity",
            "chirality_parity",
            "mirror_consistency",
        ];
        let names: Vec<String> =
            sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'view'")
                .fetch_all(&self.pool)
                .await
                .map_err(self.err("reading the schema"))?;
        let missing: Vec<&str> = needed
            .into_iter()
            .filter(|n| !names.iter().any(|m| m == n))
            .collect();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(self.corrupt(format!(
                "not an oddflow results database (views {} missing); create it with `oddflow campaign`",
                missing.join(", ")
            )))
        }
    }

    /// Job counts of every campaign, by name.
    pub async fn campaigns(&self) -> Result<Vec<CampaignCounts>, ReportError> {
        let rows = sqlx::query(
            "SELECT campaign, jobs, done, failed, derived, pending + running AS unfinished
             FROM campaign_status ORDER BY campaign",
        )
        .fetch_all(&self.pool)
        .await
        .map_err(self.err("reading campaign status"))?;
        rows.iter()
            .map(|r| counts(r).map_err(self.err("reading campaign status")))
            .collect()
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
        let row = sqlx::query(
            "SELECT c.revision, c.symmetry, r.definition FROM campaigns c
             JOIN campaign_revisions r ON r.campaign = c.name AND r.revision = c.revision WHERE c.name = ?",
        )
        .bind(&counts.name)
        .fetch_optional(&self.pool)
        .await
        .map_err(self.err("reading the campaign definition"))?
        .ok_or_else(|| self.corrupt(format!("campaign {:?} has no stored definition", counts.name)))?;
        let get = |c: &str| {
            row.try_get::<String, _>(c)
                .map_err(self.err("reading the campaign definition"))
        };
        let (revision, symmetry, definition) =
            (get("revision")?, get("symmetry")?, get("definition")?);
        let json: serde_json::Value = serde_json::from_str(&definition).map_err(|e| {
            self.corrupt(format!(
                "campaign {:?}: definition is not JSON: {e}",
                counts.name
            ))
        })?;
        parse_definition(&json, counts, revision, symmetry).map_err(|m| self.corrupt(m))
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

    async fn rows(
        &self,
        sql: &'static str,
        campaign: &str,
        context: &str,
    ) -> Result<Vec<SqliteRow>, ReportError> {
        let mut q = sqlx::query(sqlx::AssertSqlSafe(self.scoped(sql))).bind(campaign);
        if let Some(v) = &self.variant {
            q = q.bind(v.clone());
        }
        q.fetch_all(&self.pool).await.map_err(self.err(context))
    }

    /// The `aggregates` view of a campaign.
    pub async fn aggregates(&self, campaign: &str) -> Result<Aggregates, ReportError> {
        let ctx = "reading the aggregates view";
        let sql = "SELECT model, flow, phi, sign, quantity, n, n_derived, mean, se2 FROM aggregates WHERE campaign = ?";
        let mut out = Vec::new();
        for r in self.rows(sql, campaign, ctx).await? {
            let Some(quantity) = self.quantity(&r, ctx)? else {
                continue;
            };
            out.push(AggregateRow {
                model: self.parse(&r, "model", ctx)?,
                flow: self.parse(&r, "flow", ctx)?,
                phi: self.get(&r, "phi", ctx)?,
                sign: self.get(&r, "sign", ctx)?,
                quantity,
                n: self.get(&r, "n", ctx)?,
                n_derived: self.get::<Option<i64>>(&r, "n_derived", ctx)?.unwrap_or(0),
                mean: self.get(&r, "mean", ctx)?,
                se: se(self.get(&r, "se2", ctx)?),
            });
        }
        Ok(Aggregates::new(out))
    }

    /// The `rate_parity` view of a campaign, sorted (flow, model, φ, quantity).
    pub async fn rate_parity(&self, campaign: &str) -> Result<Vec<RateParityRow>, ReportError> {
        let ctx = "reading the rate_parity view";
        let sql = "SELECT flow, model, phi, quantity, even, odd, se2, n_derived FROM rate_parity WHERE campaign = ?";
        let mut out = Vec::new();
        for r in self.rows(sql, campaign, ctx).await? {
            let Some(quantity) = self.quantity(&r, ctx)? else {
                continue;
            };
            out.push(RateParityRow {
                flow: self.parse(&r, "flow", ctx)?,
                model: self.parse(&r, "model", ctx)?,
                phi: self.get(&r, "phi", ctx)?,
                quantity,
                even: self.get(&r, "even", ctx)?,
                odd: self.get(&r, "odd", ctx)?,
                se: se(self.get(&r, "se2", ctx)?),
                n_derived: self.get::<Option<i64>>(&r, "n_derived", ctx)?.unwrap_or(0),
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
        let ctx = "reading the chirality_parity view";
        let sql = "SELECT flow, phi, sign, quantity, even, odd, se2, n_derived FROM chirality_parity WHERE campaign = ?";
        let mut out = Vec::new();
        for r in self.rows(sql, campaign, ctx).await? {
            let Some(quantity) = self.quantity(&r, ctx)? else {
                continue;
            };
            out.push(ChiralityParityRow {
                flow: self.parse(&r, "flow", ctx)?,
                phi: self.get(&r, "phi", ctx)?,
                sign: self.get(&r, "sign", ctx)?,
                quantity,
                even: self.get(&r, "even", ctx)?,
                odd: self.get(&r, "odd", ctx)?,
                se: se(self.get(&r, "se2", ctx)?),
                n_derived: self.get::<Option<i64>>(&r, "n_derived", ctx)?.unwrap_or(0),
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
        let ctx = "reading the mirror_consistency view";
        let sql = "SELECT flow, relation, model_a, sign_a, model_b, sign_b, phi, quantity, discrepancy, se2
                   FROM mirror_consistency WHERE campaign = ?";
        let mut out = Vec::new();
        for r in self.rows(sql, campaign, ctx).await? {
            let Some(quantity) = self.quantity(&r, ctx)? else {
                continue;
            };
            out.push(MirrorRow {
                flow: self.parse(&r, "flow", ctx)?,
                relation: self.get(&r, "relation", ctx)?,
                model_a: self.parse(&r, "model_a", ctx)?,
                sign_a: self.get(&r, "sign_a", ctx)?,
                model_b: self.parse(&r, "model_b", ctx)?,
                sign_b: self.get(&r, "sign_b", ctx)?,
                phi: self.get(&r, "phi", ctx)?,
                quantity,
                discrepancy: self.get(&r, "discrepancy", ctx)?,
                se: se(self.get(&r, "se2", ctx)?),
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
        let ctx = "reading the engagement statistics";
        if self.variant.is_none() {
            return Ok(Default::default());
        }
        let rows = sqlx::query(
            "SELECT j.variant, j.flow, j.model, j.phi, j.odd_parity, r.result_json FROM current_jobs j
             JOIN results r ON r.job_id = (CASE WHEN j.state = 'derived' THEN j.derived_from ELSE j.id END)
             WHERE j.campaign = ? AND j.sign = 1 AND j.state IN ('done', 'derived')
             ORDER BY j.id",
        )
        .bind(campaign)
        .fetch_all(&self.pool)
        .await
        .map_err(self.err(ctx))?;
        let mut out: std::collections::BTreeMap<_, crate::rules::ContactStats> = Default::default();
        for r in &rows {
            let model: Model = self.parse(r, "model", ctx)?;
            let flow: Flow = self.parse(r, "flow", ctx)?;
            let phi: f64 = self.get(r, "phi", ctx)?;
            let variant: String = self.get(r, "variant", ctx)?;
            let json: String = self.get(r, "result_json", ctx)?;
            // the fabric's F:Ĝ is odd: a job filled from its mirror image takes the sign
            let parity = self.get::<i64>(r, "odd_parity", ctx)? as f64;
            let v: serde_json::Value = serde_json::from_str(&json)
                .map_err(|e| self.corrupt(format!("result_json: {e}")))?;
            let Some(e) = v.get("engagement").filter(|e| !e.is_null()) else {
                continue;
            };
            let num = |k: &str| e.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0);
            let s = out
                .entry((variant, flow, model, (phi * 1e9).round() as i64))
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
        let ctx = "reading the spring constants of the results";
        let sql = "SELECT j.model, j.flow, j.phi, MIN(r.kn) AS kn_min, MAX(r.kn) AS kn_max, MIN(r.kt) AS kt_min,
                          MAX(r.kt) AS kt_max, MAX(r.max_overlap) AS overlap, MAX(r.max_stretch) AS stretch,
                          COUNT(*) AS runs
                   FROM current_jobs j JOIN results r ON r.job_id = j.id
                   WHERE j.campaign = ? AND j.state = 'done' GROUP BY j.model, j.flow, j.phi";
        let mut out = Vec::new();
        for r in self.rows(sql, campaign, ctx).await? {
            out.push(StiffnessRow {
                model: self.parse(&r, "model", ctx)?,
                flow: self.parse(&r, "flow", ctx)?,
                phi: self.get(&r, "phi", ctx)?,
                kn: (self.get(&r, "kn_min", ctx)?, self.get(&r, "kn_max", ctx)?),
                kt: (self.get(&r, "kt_min", ctx)?, self.get(&r, "kt_max", ctx)?),
                max_overlap: self.get(&r, "overlap", ctx)?,
                max_stretch: self.get(&r, "stretch", ctx)?,
                runs: self.get(&r, "runs", ctx)?,
            });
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
        let ctx = "reading a stored scene";
        let sql = self.scoped(
            "SELECT scene FROM current_jobs WHERE campaign = ? AND model = ? AND flow = ?
             ORDER BY ABS(phi - ?), sign DESC, seed LIMIT 1",
        );
        let mut q = sqlx::query_scalar(sqlx::AssertSqlSafe(sql)).bind(campaign);
        if let Some(v) = &self.variant {
            q = q.bind(v.clone());
        }
        let text: Option<String> = q
            .bind(model.name())
            .bind(flow.name())
            .bind(phi)
            .fetch_optional(&self.pool)
            .await
            .map_err(self.err(ctx))?;
        text.map(|t| {
            serde_json::from_str(&t).map_err(|e| {
                self.corrupt(format!(
                    "stored scene of {model} {flow} is not a scene: {e}"
                ))
            })
        })
        .transpose()
    }

    fn get<'r, T>(&self, r: &'r SqliteRow, column: &str, ctx: &str) -> Result<T, ReportError>
    where
        T: sqlx::Decode<'r, sqlx::Sqlite> + sqlx::Type<sqlx::Sqlite>,
    {
        r.try_get(column)
            .map_err(self.err(&format!("{ctx}, column {column}")))
    }

    fn parse<T: FromStr<Err = String>>(
        &self,
        r: &SqliteRow,
        column: &str,
        ctx: &str,
    ) -> Result<T, ReportError> {
        let text: String = self.get(r, column, ctx)?;
        text.parse()
            .map_err(|e: String| self.corrupt(format!("{ctx}: column {column}: {e}")))
    }

    /// The quantity of a row; `None` (with a warning) for one this version does not know.
    fn quantity(&self, r: &SqliteRow, ctx: &str) -> Result<Option<Quantity>, ReportError> {
        let name: String = self.get(r, "quantity", ctx)?;
        let q = Quantity::from_name(&name);
        if q.is_none() {
            tracing::warn!(quantity = %name, "skipping a quantity this report does not know");
        }
        Ok(q)
    }
}

/// Standard error from the stored squared standard error (NULL for a single seed).
fn se(se2: Option<f64>) -> Option<f64> {
    se2.map(|v| v.max(0.0).sqrt())
}

fn counts(r: &SqliteRow) -> Result<CampaignCounts, sqlx::Error> {
    Ok(CampaignCounts {
        name: r.try_get("campaign")?,
        jobs: r.try_get("jobs")?,
        done: r.try_get("done")?,
        failed: r.try_get("failed")?,
        derived: r.try_get("derived")?,
        unfinished: r.try_get("unfinished")?,
    })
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
