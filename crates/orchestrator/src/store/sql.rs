//! What the SQL both backends run needs of a database, as ordinary traits, so that the
//! shared queries (`life_cycle`, `steady`) are generic functions over a [`Backend`]
//! instead of a macro expanded once per backend.
//!
//! sqlx states the types a database can bind and decode as bounds on the value types
//! (`i64: Encode<'_, DB>`), which a generic function would have to repeat; [`Bind`] and
//! [`Get`] turn each into a bound on the database itself, so that [`Sql`] can gather
//! them as supertraits and `DB: Sql` is all a shared query asks.

use std::future::Future;

use sqlx::query::Query;
use sqlx::{
    ColumnIndex, Database, Decode, Encode, Executor, IntoArguments, Pool, Postgres, Row, Sqlite,
    Type,
};

use crate::error::OrchestratorError;

/// A statement with its arguments, of either backend.
type Statement<DB> = Query<'static, DB, <DB as Database>::Arguments>;

/// The store of one backend, as the shared queries see it.
pub(crate) trait Backend: Sync {
    /// Its database.
    type Db: Sql;
    /// The statement (if any) that serialises registrations.
    const REGISTRATION_LOCK: Option<&'static str>;
    /// Its connection pool.
    fn pool(&self) -> &Pool<Self::Db>;
    /// Maps a query error, saying what was being done.
    fn err(&self, context: &'static str) -> impl FnOnce(sqlx::Error) -> OrchestratorError + '_;
}

/// A database that binds `T`.
pub(crate) trait Bind<T>: Database {
    /// Appends `value` to the statement's arguments.
    fn bind_to(q: Statement<Self>, value: T) -> Statement<Self>;
}

impl<DB: Database, T> Bind<T> for DB
where
    T: for<'t> Encode<'t, DB> + Type<DB>,
{
    fn bind_to(q: Statement<Self>, value: T) -> Statement<Self> {
        q.bind(value)
    }
}

/// A database that decodes `T` from a column named by a string.
pub(crate) trait Get<T>: Database {
    /// The value of `column` in `row`.
    fn get_from(row: &Self::Row, column: &str) -> Result<T, sqlx::Error>;
}

impl<DB: Database, T> Get<T> for DB
where
    T: for<'r> Decode<'r, DB> + Type<DB>,
    for<'c> &'c str: ColumnIndex<DB::Row>,
{
    fn get_from(row: &Self::Row, column: &str) -> Result<T, sqlx::Error> {
        row.try_get(column)
    }
}

/// The rows a statement changed, for either backend's query result.
pub(crate) trait Affected {
    /// Rows changed.
    fn rows(&self) -> u64;
}

impl Affected for sqlx::sqlite::SqliteQueryResult {
    fn rows(&self) -> u64 {
        self.rows_affected()
    }
}

impl Affected for sqlx::postgres::PgQueryResult {
    fn rows(&self) -> u64 {
        self.rows_affected()
    }
}

/// A database whose statements run on a connection (a transaction) or a pool.
pub(crate) trait Run: Database {
    /// Runs a statement on a connection; the rows it changed.
    fn execute_in(
        q: Statement<Self>,
        c: &mut Self::Connection,
    ) -> impl Future<Output = Result<u64, sqlx::Error>> + Send;
    /// Runs a statement on the pool; the rows it changed.
    fn execute_on(
        q: Statement<Self>,
        pool: &Pool<Self>,
    ) -> impl Future<Output = Result<u64, sqlx::Error>> + Send;
    /// Every row of a query.
    fn fetch_all(
        q: Statement<Self>,
        pool: &Pool<Self>,
    ) -> impl Future<Output = Result<Vec<Self::Row>, sqlx::Error>> + Send;
    /// The one row of a query, if any.
    fn fetch_optional(
        q: Statement<Self>,
        pool: &Pool<Self>,
    ) -> impl Future<Output = Result<Option<Self::Row>, sqlx::Error>> + Send;
}

impl<DB: Database> Run for DB
where
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    DB::Arguments: IntoArguments<DB>,
    DB::QueryResult: Affected,
{
    async fn execute_in(q: Statement<DB>, c: &mut DB::Connection) -> Result<u64, sqlx::Error> {
        Ok(q.execute(c).await?.rows())
    }

    async fn execute_on(q: Statement<DB>, pool: &Pool<DB>) -> Result<u64, sqlx::Error> {
        Ok(q.execute(pool).await?.rows())
    }

    async fn fetch_all(q: Statement<DB>, pool: &Pool<DB>) -> Result<Vec<DB::Row>, sqlx::Error> {
        q.fetch_all(pool).await
    }

    async fn fetch_optional(
        q: Statement<DB>,
        pool: &Pool<DB>,
    ) -> Result<Option<DB::Row>, sqlx::Error> {
        q.fetch_optional(pool).await
    }
}

/// A value the shared queries bind: text is bound as an owned `String` (both backends
/// copy it into the arguments anyway), so that [`Sql`] names no borrowed types.
pub(crate) trait Arg {
    /// What is bound.
    type Owned;
    /// The value to bind.
    fn owned(self) -> Self::Owned;
}

macro_rules! arg_as_is {
    ($($t:ty),*) => {$(
        impl Arg for $t {
            type Owned = $t;
            fn owned(self) -> $t {
                self
            }
        }
    )*};
}
arg_as_is!(
    i64,
    f64,
    Option<i64>,
    Option<f64>,
    Vec<u8>,
    String,
    Option<String>
);

impl Arg for &str {
    type Owned = String;
    fn owned(self) -> String {
        self.to_owned()
    }
}

impl Arg for &String {
    type Owned = String;
    fn owned(self) -> String {
        self.clone()
    }
}

impl Arg for Option<&str> {
    type Owned = Option<String>;
    fn owned(self) -> Option<String> {
        self.map(str::to_owned)
    }
}

/// Everything the shared queries bind, read and run.
pub(crate) trait Sql:
    Run
    + Bind<i64>
    + Bind<f64>
    + Bind<Option<i64>>
    + Bind<Option<f64>>
    + Bind<Vec<u8>>
    + Bind<String>
    + Bind<Option<String>>
    + Get<String>
    + Get<Option<String>>
    + Get<i64>
    + Get<Option<i64>>
    + Get<f64>
    + Get<Vec<u8>>
{
}

impl Sql for Sqlite {}
impl Sql for Postgres {}

/// A statement of the shared SQL, bound and run through [`Sql`].
pub(crate) struct Stmt<DB: Database>(Statement<DB>);

/// A statement of the shared SQL (`$n` placeholders).
pub(crate) fn query<DB: Sql>(sql: &'static str) -> Stmt<DB> {
    Stmt(sqlx::query(sql))
}

impl<DB: Sql> Stmt<DB> {
    /// Binds the next placeholder.
    pub(crate) fn bind<T: Arg>(self, value: T) -> Self
    where
        DB: Bind<T::Owned>,
    {
        Stmt(DB::bind_to(self.0, value.owned()))
    }

    /// Runs it in a transaction; the rows it changed.
    pub(crate) async fn execute(self, c: &mut DB::Connection) -> Result<u64, sqlx::Error> {
        DB::execute_in(self.0, c).await
    }

    /// Runs it on the pool; the rows it changed.
    pub(crate) async fn execute_on(self, pool: &Pool<DB>) -> Result<u64, sqlx::Error> {
        DB::execute_on(self.0, pool).await
    }

    /// Every row it reads.
    pub(crate) async fn fetch_all(self, pool: &Pool<DB>) -> Result<Vec<Record<DB>>, sqlx::Error> {
        let rows = DB::fetch_all(self.0, pool).await?;
        Ok(rows.into_iter().map(Record).collect())
    }

    /// The row it reads, if any.
    pub(crate) async fn fetch_optional(
        self,
        pool: &Pool<DB>,
    ) -> Result<Option<Record<DB>>, sqlx::Error> {
        Ok(DB::fetch_optional(self.0, pool).await?.map(Record))
    }

    /// The one row it reads (an error if none).
    pub(crate) async fn fetch_one(self, pool: &Pool<DB>) -> Result<Record<DB>, sqlx::Error> {
        self.fetch_optional(pool)
            .await?
            .ok_or(sqlx::Error::RowNotFound)
    }
}

/// A row read by a [`Stmt`].
pub(crate) struct Record<DB: Database>(DB::Row);

impl<DB: Database> Record<DB> {
    /// The value of a column.
    pub(crate) fn get<T>(&self, column: &str) -> Result<T, sqlx::Error>
    where
        DB: Get<T>,
    {
        DB::get_from(&self.0, column)
    }
}
