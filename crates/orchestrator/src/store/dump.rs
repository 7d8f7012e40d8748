//! Copying campaigns between stores (`oddflow export`): every row of a campaign's
//! campaigns, revisions, jobs, memberships, attempts, results and time series, column by column with
//! its type, so that numbers arrive bit for bit and the jobs keep their insertion order
//! (claims go lowest seed first, then in that order).

use sqlx::Row;
use sqlx::postgres::PgPool;
use sqlx::sqlite::SqlitePool;

/// Column types of the copied tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Int,
    Real,
    Text,
    Blob,
}

/// One value of a copied row.
#[derive(Clone, Debug, PartialEq)]
enum Field {
    Int(Option<i64>),
    Real(Option<f64>),
    Text(Option<String>),
    Blob(Option<Vec<u8>>),
}

struct TableSpec {
    name: &'static str,
    columns: &'static [(&'static str, Kind)],
    /// Rows of one campaign (`$1`).
    filter: &'static str,
    /// Order in SQLite and PostgreSQL (rowid and ord are the insertion order).
    order_sqlite: &'static str,
    order_postgres: &'static str,
}

use Kind::{Blob, Int, Real, Text};

const JOBS_OF_CAMPAIGN: &str = "job_id IN (SELECT id FROM jobs WHERE campaign = $1)";

/// The copied tables, parents first.
const TABLES: [TableSpec; 7] = [
    TableSpec {
        name: "campaigns",
        columns: &[
            ("name", Text),
            ("revision", Text),
            ("symmetry", Text),
            ("source_file", Text),
            ("updated_at", Real),
        ],
        filter: "name = $1",
        order_sqlite: "name",
        order_postgres: "name",
    },
    TableSpec {
        name: "campaign_revisions",
        columns: &[
            ("campaign", Text),
            ("revision", Text),
            ("definition", Text),
            ("created_at", Real),
        ],
        filter: "campaign = $1",
        order_sqlite: "created_at, revision",
        order_postgres: "created_at, revision",
    },
    TableSpec {
        name: "jobs",
        columns: &[
            ("id", Text),
            ("campaign", Text),
            ("model", Text),
            ("variant", Text),
            ("flow", Text),
            ("phi", Real),
            ("sign", Int),
            ("seed", Int),
            ("params_hash", Text),
            ("scene", Text),
            ("state", Text),
            ("derived_from", Text),
            ("transform", Text),
            ("odd_parity", Int),
            ("attempts", Int),
            ("completions", Int),
            ("worker", Text),
            ("owner_host", Text),
            ("owner_pid", Int),
            ("owner_start", Int),
            ("created_at", Real),
            ("started_at", Real),
            ("finished_at", Real),
            ("heartbeat_at", Real),
            ("progress", Real),
            ("error", Text),
        ],
        filter: "campaign = $1",
        order_sqlite: "rowid",
        order_postgres: "ord",
    },
    TableSpec {
        name: "campaign_jobs",
        columns: &[("campaign", Text), ("revision", Text), ("job_id", Text)],
        filter: "campaign = $1",
        order_sqlite: "campaign, revision, job_id",
        order_postgres: "campaign, revision, job_id",
    },
    TableSpec {
        name: "attempts",
        columns: &[
            ("job_id", Text),
            ("attempt", Int),
            ("worker", Text),
            ("owner_host", Text),
            ("owner_pid", Int),
            ("owner_start", Int),
            ("resumed", Int),
            ("started_at", Real),
            ("ended_at", Real),
            ("outcome", Text),
            ("detail", Text),
            ("build", Text),
        ],
        filter: JOBS_OF_CAMPAIGN,
        order_sqlite: "job_id, attempt",
        order_postgres: "job_id, attempt",
    },
    TableSpec {
        name: "results",
        columns: &[
            ("job_id", Text),
            ("eta", Real),
            ("eta_se", Real),
            ("lambda", Real),
            ("lambda_se", Real),
            ("lambda_over_eta", Real),
            ("lambda_over_eta_se", Real),
            ("theta", Real),
            ("n1", Real),
            ("psi1", Real),
            ("p", Real),
            ("sxx", Real),
            ("sxy", Real),
            ("syy", Real),
            ("z", Real),
            ("stuck_fraction", Real),
            ("max_overlap", Real),
            ("max_stretch", Real),
            ("kn", Real),
            ("kt", Real),
            ("steps", Int),
            ("strain", Real),
            ("average_from", Real),
            ("samples", Int),
            ("wall_seconds", Real),
            ("result_json", Text),
            ("committed_at", Real),
            ("build", Text),
            ("steady", Int),
            ("steady_from", Real),
            ("statistical_inefficiency", Real),
            ("effective_samples", Real),
        ],
        filter: JOBS_OF_CAMPAIGN,
        order_sqlite: "job_id",
        order_postgres: "job_id",
    },
    TableSpec {
        name: "series",
        columns: &[("job_id", Text), ("format", Int), ("data", Blob)],
        filter: JOBS_OF_CAMPAIGN,
        order_sqlite: "job_id",
        order_postgres: "job_id",
    },
];

/// The rows of some campaigns, table by table in [`TABLES`] order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dump {
    /// Campaign names.
    pub campaigns: Vec<String>,
    /// Per table, its rows.
    tables: Vec<Vec<Vec<Field>>>,
}

impl Dump {
    /// Rows per table, as (table, rows) for messages.
    pub fn counts(&self) -> Vec<(&'static str, usize)> {
        TABLES
            .iter()
            .zip(&self.tables)
            .map(|(t, rows)| (t.name, rows.len()))
            .collect()
    }
}

fn select(spec: &TableSpec, order: &str) -> String {
    let cols: Vec<&str> = spec.columns.iter().map(|c| c.0).collect();
    format!(
        "SELECT {} FROM {} WHERE {} ORDER BY {order}",
        cols.join(", "),
        spec.name,
        spec.filter
    )
}

fn insert(spec: &TableSpec) -> String {
    let cols: Vec<&str> = spec.columns.iter().map(|c| c.0).collect();
    let slots: Vec<String> = (1..=cols.len()).map(|i| format!("${i}")).collect();
    format!(
        "INSERT INTO {} ({}) VALUES ({})",
        spec.name,
        cols.join(", "),
        slots.join(", ")
    )
}

/// Campaign names held by a store (`None`: all of them).
fn wanted(all: Vec<String>, campaign: Option<&str>) -> Vec<String> {
    match campaign {
        Some(c) => all.into_iter().filter(|n| n == c).collect(),
        None => all,
    }
}

macro_rules! backend {
    ($read:ident, $write:ident, $names:ident, $delete:ident, $pool:ty, $row:ty, $db:ty, $order:ident) => {
        pub(crate) async fn $names(pool: &$pool) -> Result<Vec<String>, sqlx::Error> {
            sqlx::query_scalar("SELECT name FROM campaigns ORDER BY name")
                .fetch_all(pool)
                .await
        }

        pub(crate) async fn $read(
            pool: &$pool,
            campaign: Option<&str>,
        ) -> Result<Dump, sqlx::Error> {
            let campaigns = wanted($names(pool).await?, campaign);
            let mut tables = vec![Vec::new(); TABLES.len()];
            for name in &campaigns {
                for (spec, rows) in TABLES.iter().zip(tables.iter_mut()) {
                    let sql = select(spec, spec.$order);
                    for r in sqlx::query(sqlx::AssertSqlSafe(sql))
                        .bind(name)
                        .fetch_all(pool)
                        .await?
                    {
                        let row: &$row = &r;
                        let fields = spec
                            .columns
                            .iter()
                            .enumerate()
                            .map(|(i, &(_, kind))| {
                                Ok(match kind {
                                    Int => Field::Int(row.try_get(i)?),
                                    Real => Field::Real(row.try_get(i)?),
                                    Text => Field::Text(row.try_get(i)?),
                                    Blob => Field::Blob(row.try_get(i)?),
                                })
                            })
                            .collect::<Result<Vec<_>, sqlx::Error>>()?;
                        rows.push(fields);
                    }
                }
            }
            Ok(Dump { campaigns, tables })
        }

        /// Deletes the campaigns' rows (children first), inside `tx`.
        async fn $delete(
            tx: &mut sqlx::Transaction<'_, $db>,
            campaign: &str,
        ) -> Result<(), sqlx::Error> {
            for spec in TABLES.iter().rev() {
                let sql = format!("DELETE FROM {} WHERE {}", spec.name, spec.filter);
                sqlx::query(sqlx::AssertSqlSafe(sql))
                    .bind(campaign)
                    .execute(&mut **tx)
                    .await?;
            }
            Ok(())
        }

        /// Writes a dump in one transaction; with `replace`, campaigns already present are
        /// deleted first. Returns the campaigns that were present and not replaced.
        pub(crate) async fn $write(
            pool: &$pool,
            dump: &Dump,
            replace: bool,
        ) -> Result<Vec<String>, sqlx::Error> {
            let present = $names(pool).await?;
            let clash: Vec<String> = dump
                .campaigns
                .iter()
                .filter(|c| present.contains(c))
                .cloned()
                .collect();
            if !replace && !clash.is_empty() {
                return Ok(clash);
            }
            let mut tx = pool.begin().await?;
            for c in &clash {
                $delete(&mut tx, c).await?;
            }
            for (spec, rows) in TABLES.iter().zip(&dump.tables) {
                let sql = insert(spec);
                for row in rows {
                    let mut q = sqlx::query(sqlx::AssertSqlSafe(sql.clone()));
                    for f in row {
                        q = match f {
                            Field::Int(v) => q.bind(*v),
                            Field::Real(v) => q.bind(*v),
                            Field::Text(v) => q.bind(v.clone()),
                            Field::Blob(v) => q.bind(v.clone()),
                        };
                    }
                    q.execute(&mut *tx).await?;
                }
            }
            tx.commit().await?;
            Ok(Vec::new())
        }
    };
}

backend!(
    read_sqlite,
    write_sqlite,
    names_sqlite,
    delete_sqlite,
    SqlitePool,
    sqlx::sqlite::SqliteRow,
    sqlx::Sqlite,
    order_sqlite
);
backend!(
    read_postgres,
    write_postgres,
    names_postgres,
    delete_postgres,
    PgPool,
    sqlx::postgres::PgRow,
    sqlx::Postgres,
    order_postgres
);
