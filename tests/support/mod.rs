//! Real parts for the cluster tests: a PostgreSQL server in a temporary directory (run as
//! the unprivileged `postgres` user when the tests run as root, since postgres refuses
//! root), and the `oddflow` binary.
//!
//! Without PostgreSQL's server binaries these tests print why and return, unless
//! `ODDFLOW_REQUIRE_POSTGRES=1` (set by .ci/run, which installs them), where a missing
//! server fails the test.

#![allow(dead_code)]

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

pub const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

/// The `oddflow` binary with the fake engine switched off.
pub fn oddflow() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_oddflow"));
    c.current_dir(WORKSPACE)
        .env_remove("ODDFLOW_FAKE_ENGINE")
        .env_remove("ODDFLOW_HOST")
        .env_remove("PGPASSWORD");
    c
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

pub fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "failed: {}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
}

pub fn smoke() -> PathBuf {
    Path::new(WORKSPACE).join("campaigns/smoke.toml")
}

/// A fresh directory that the `postgres` user can enter too.
pub fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "oddflow-test-{name}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Whether the tests run as root.
pub fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

/// uid and gid of a user, from /etc/passwd.
fn user_ids(name: &str) -> Option<(u32, u32)> {
    let passwd = std::fs::read_to_string("/etc/passwd").ok()?;
    passwd.lines().find_map(|l| {
        let f: Vec<&str> = l.split(':').collect();
        (f.first() == Some(&name))
            .then(|| Some((f.get(2)?.parse().ok()?, f.get(3)?.parse().ok()?)))?
    })
}

/// Directory holding `initdb` and `postgres`.
fn server_bin_dir() -> Option<PathBuf> {
    let mut dirs: Vec<PathBuf> = vec!["/usr/local/bin".into(), "/usr/local/pgsql/bin".into()];
    if let Ok(entries) = std::fs::read_dir("/usr/lib/postgresql") {
        let mut versions: Vec<PathBuf> = entries.flatten().map(|e| e.path().join("bin")).collect();
        versions.sort();
        dirs.extend(versions.into_iter().rev());
    }
    if let Ok(path) = std::env::var("PATH") {
        dirs.extend(std::env::split_paths(&path));
    }
    dirs.into_iter()
        .find(|d| d.join("initdb").is_file() && d.join("postgres").is_file())
}

/// Whether PostgreSQL tests must run (CI) rather than be skipped.
pub fn required() -> bool {
    std::env::var("ODDFLOW_REQUIRE_POSTGRES").is_ok_and(|v| v == "1")
}

/// Prints why a test does not run, or fails it when the parts are required.
pub fn skip(why: &str) {
    assert!(!required(), "ODDFLOW_REQUIRE_POSTGRES=1 but {why}");
    eprintln!("SKIPPED: {why}");
}

/// A free TCP port on loopback.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A PostgreSQL server of one test. Stopped (fast shutdown) and removed on drop.
pub struct PgServer {
    pub dir: PathBuf,
    pub port: u16,
    pub listen: String,
    bin: PathBuf,
    /// Command prefix that runs a program as the server's user (and in a namespace).
    prefix: Vec<String>,
    child: Option<Child>,
}

impl PgServer {
    /// initdb in a temp dir and start the server on 127.0.0.1, trust authentication.
    pub fn start() -> Option<PgServer> {
        Self::start_with("127.0.0.1", Vec::new(), &[])
    }

    /// A server on 127.0.0.1 whose TCP clients must give `password` (SCRAM); the
    /// socket, which the tests' psql uses, stays trusted.
    pub fn start_with_password(password: &str) -> Option<PgServer> {
        Self::start_inner("127.0.0.1", Vec::new(), &[], Some(password))
    }

    /// Starts a server listening on `listen` with `ns_prefix` (e.g. `ip netns exec h1`)
    /// before the command and extra pg_hba lines.
    pub fn start_with(listen: &str, ns_prefix: Vec<String>, hba: &[&str]) -> Option<PgServer> {
        Self::start_inner(listen, ns_prefix, hba, None)
    }

    fn start_inner(
        listen: &str,
        ns_prefix: Vec<String>,
        hba: &[&str],
        password: Option<&str>,
    ) -> Option<PgServer> {
        let Some(bin) = server_bin_dir() else {
            skip("no PostgreSQL server binaries (initdb, postgres) found");
            return None;
        };
        let dir = temp_dir("pg");
        let mut prefix = ns_prefix;
        if is_root() {
            let Some((uid, gid)) = user_ids("postgres") else {
                skip(
                    "running as root, and there is no unprivileged `postgres` user to run the server",
                );
                return None;
            };
            std::os::unix::fs::chown(&dir, Some(uid), Some(gid)).unwrap();
            prefix.extend(
                [
                    "setpriv",
                    "--reuid=postgres",
                    "--regid=postgres",
                    "--init-groups",
                ]
                .map(String::from),
            );
        }
        let data = dir.join("data");
        let mut initdb = Self::command(&prefix, &bin.join("initdb"));
        initdb.arg("-D").arg(&data).args([
            "-U",
            "tester",
            "-E",
            "UTF8",
            "--no-locale",
            "--no-sync",
        ]);
        match password {
            Some(pw) => {
                let file = dir.join("pwfile");
                std::fs::write(&file, pw).unwrap();
                if let Some((uid, gid)) = user_ids("postgres").filter(|_| is_root()) {
                    std::os::unix::fs::chown(&file, Some(uid), Some(gid)).unwrap();
                }
                initdb
                    .args(["--auth-local=trust", "--auth-host=scram-sha-256"])
                    .arg(format!("--pwfile={}", file.display()));
            }
            None => {
                initdb.arg("--auth=trust");
            }
        }
        let out = initdb.output().unwrap();
        assert_ok(&out);
        if !hba.is_empty() {
            let path = data.join("pg_hba.conf");
            let mut conf = std::fs::read_to_string(&path).unwrap();
            for line in hba {
                conf.push_str(line);
                conf.push('\n');
            }
            std::fs::write(&path, conf).unwrap();
        }
        let port = if listen == "127.0.0.1" {
            free_port()
        } else {
            5432
        };
        let mut server = PgServer {
            dir,
            port,
            listen: listen.to_owned(),
            bin,
            prefix,
            child: None,
        };
        server.launch();
        Some(server)
    }

    fn command(prefix: &[String], program: &Path) -> Command {
        match prefix.split_first() {
            Some((first, rest)) => {
                let mut c = Command::new(first);
                c.args(rest).arg(program);
                c
            }
            None => Command::new(program),
        }
    }

    /// Starts the postmaster and waits until it accepts connections.
    pub fn launch(&mut self) {
        let log = std::fs::File::create(
            self.dir
                .join(format!("pg-{}.log", Instant::now().elapsed().as_nanos())),
        )
        .unwrap();
        let child = Self::command(&self.prefix, &self.bin.join("postgres"))
            .arg("-D")
            .arg(self.dir.join("data"))
            .args(["-c", &format!("listen_addresses={}", self.listen)])
            .args(["-p", &self.port.to_string()])
            .arg("-k")
            .arg(&self.dir)
            .args(["-c", "fsync=off", "-c", "synchronous_commit=off"])
            .args(["-c", "max_connections=200"])
            .args([
                "-c",
                "tcp_keepalives_idle=2",
                "-c",
                "tcp_keepalives_interval=1",
            ])
            .args(["-c", "tcp_keepalives_count=2"])
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap();
        self.child = Some(child);
        let t0 = Instant::now();
        while !self.ready() {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "postgres did not start"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn ready(&self) -> bool {
        self.psql("postgres", "SELECT 1")
            .is_some_and(|s| s.trim() == "1")
    }

    /// Runs one SQL statement through psql over the server's socket directory.
    pub fn psql(&self, db: &str, sql: &str) -> Option<String> {
        let out = Command::new("psql")
            .args(["-X", "-At", "-h"])
            .arg(&self.dir)
            .args([
                "-p",
                &self.port.to_string(),
                "-U",
                "tester",
                "-d",
                db,
                "-c",
                sql,
            ])
            .stderr(Stdio::null())
            .output()
            .ok()?;
        out.status.success().then(|| text(&out.stdout))
    }

    /// A new database; returns its URL (no password: trust authentication).
    pub fn create_db(&self, name: &str) -> String {
        self.psql("postgres", &format!("CREATE DATABASE {name}"))
            .expect("CREATE DATABASE failed");
        self.url(name)
    }

    pub fn url(&self, db: &str) -> String {
        format!("postgres://tester@{}:{}/{db}", self.listen, self.port)
    }

    /// Fast shutdown (SIGINT to the postmaster), waiting for it to exit.
    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = Command::new("kill")
                .args(["-INT", &c.id().to_string()])
                .status();
            let _ = c.wait();
        }
    }

    /// A scalar of a query, as text.
    pub fn scalar(&self, db: &str, sql: &str) -> String {
        self.psql(db, sql)
            .unwrap_or_else(|| panic!("query failed: {sql}"))
            .trim()
            .to_owned()
    }
}

impl Drop for PgServer {
    fn drop(&mut self) {
        self.stop();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Waits for a child (a worker) to exit and returns its output; kills it and fails the
/// test after `timeout`.
pub fn finish(mut child: Child, timeout: Duration) -> Output {
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t0.elapsed() > timeout {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "worker did not finish in {timeout:?}:\n{}",
                text(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Polls `cond` every 100 ms until it holds or `timeout` passes.
pub fn wait_for(timeout: Duration, what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(
            t0.elapsed() < timeout,
            "timed out after {timeout:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// `oddflow results --view V --format csv` of a database, for every view.
pub fn all_csv(db: &str) -> String {
    let mut out = String::new();
    for view in [
        "aggregates",
        "rate-parity",
        "chirality-parity",
        "mirror",
        "runs",
    ] {
        let o = oddflow()
            .args(["results", "--db", db, "--view", view, "--format", "csv"])
            .output()
            .unwrap();
        assert_ok(&o);
        out.push_str(&format!("## {view}\n{}", text(&o.stdout)));
    }
    out
}

/// A campaign file run uninterrupted by one worker into a fresh SQLite file: the
/// reference of the fault tests, as `all_csv` text.
pub fn reference(file: &Path) -> String {
    let dir = temp_dir("reference");
    let db = dir.join("ref.sqlite");
    let out = oddflow()
        .arg("campaign")
        .arg(file)
        .arg("--db")
        .arg(&db)
        .args(["--workers", "1", "--progress", "plain"])
        .output()
        .unwrap();
    assert_ok(&out);
    let csv = all_csv(&db.to_string_lossy());
    let _ = std::fs::remove_dir_all(&dir);
    csv
}

/// [`reference`] of campaigns/smoke.toml, computed once per test binary.
pub fn smoke_reference() -> &'static str {
    static REF: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    REF.get_or_init(|| reference(&smoke()))
}
