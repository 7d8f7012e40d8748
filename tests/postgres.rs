//! The PostgreSQL store against a real server on loopback: the same bits as SQLite in
//! every view, export in both directions, exclusive claims under contention, twenty
//! random worker kills, a server restart mid-campaign, SIGTERM, and credentials that
//! never show. The server is started by the test (see tests/support); without its
//! binaries the tests say so and return, unless ODDFLOW_REQUIRE_POSTGRES=1.

mod support;

use std::collections::HashSet;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use oddflow_orchestrator::{
    Campaign, Cell, DbStore, Engine, Filter, LogReporter, Owner, PgOptions, RunnerOptions, Store,
    StoreOptions, View, run_campaign,
};
use support::{
    PgServer, all_csv, assert_ok, finish, oddflow, smoke, smoke_reference, temp_dir, text,
};

fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

async fn open(db: &str) -> DbStore {
    DbStore::open(db, &StoreOptions::default(), &PgOptions::default())
        .await
        .unwrap()
}

/// A campaign of every model, both flows and signs, five seeds; with `derive`, mirror
/// images are derived (campaign `five-derived`) instead of simulated (`five`).
fn five_seed_campaign(dir: &Path, derive: bool) -> Campaign {
    let (symmetry, name) = if derive {
        ("derive", "five-derived")
    } else {
        ("simulate", "five")
    };
    let text = std::fs::read_to_string(smoke())
        .unwrap()
        .replace("seeds = [1, 2]", "seeds = [1, 2, 3, 4, 5]")
        .replace(
            "symmetry = \"simulate\"",
            &format!("symmetry = \"{symmetry}\""),
        )
        .replace("name = \"smoke\"", &format!("name = \"{name}\""));
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, &text).unwrap();
    Campaign::load(&file).unwrap()
}

async fn run_fake(store: Arc<DbStore>, campaign: &Campaign, dir: &Path) {
    let mut opts = RunnerOptions::for_database(&dir.join("x.sqlite"));
    opts.engine = Engine::Fake { job_millis: 0 };
    opts.checkpoint_dir = dir.join("ckpt");
    let report = run_campaign(
        store,
        campaign,
        None,
        opts,
        Arc::new(AtomicBool::new(false)),
        Arc::new(LogReporter),
    )
    .await
    .unwrap();
    assert!(report.completed > 0 && report.failed == 0, "{report:?}");
}

/// Cell-by-cell equality, floats compared by their bits.
fn same_bits(a: &[Vec<Cell>], b: &[Vec<Cell>]) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!("{} rows against {}", a.len(), b.len()));
    }
    for (i, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (ca, cb) in ra.iter().zip(rb) {
            let equal = match (ca, cb) {
                (Cell::Value(Some(x)), Cell::Value(Some(y))) | (Cell::Coord(x), Cell::Coord(y)) => {
                    x.to_bits() == y.to_bits()
                }
                _ => ca == cb,
            };
            if !equal {
                return Err(format!("row {i}: {ca:?} against {cb:?}\n{ra:?}\n{rb:?}"));
            }
        }
    }
    Ok(())
}

#[test]
fn every_view_gives_the_same_bits_in_both_stores() {
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("bits");
    let dir = temp_dir("bits");
    let campaigns = [
        five_seed_campaign(&dir, false),
        five_seed_campaign(&dir, true),
    ];
    rt().block_on(async {
        let sqlite = Arc::new(open(&dir.join("a.sqlite").to_string_lossy()).await);
        let postgres = Arc::new(open(&url).await);
        for campaign in &campaigns {
            run_fake(sqlite.clone(), campaign, &dir).await;
            run_fake(postgres.clone(), campaign, &dir).await;
        }
        for view in View::ALL {
            let a = sqlite.table(view, &Filter::default()).await.unwrap();
            let b = postgres.table(view, &Filter::default()).await.unwrap();
            assert_eq!(a.columns, b.columns);
            assert!(!a.rows.is_empty(), "{view:?} is empty");
            if let Err(e) = same_bits(&a.rows, &b.rows) {
                panic!("{view:?}: {e}");
            }
        }
        let (a, b) = (
            sqlite.status(None).await.unwrap(),
            postgres.status(None).await.unwrap(),
        );
        assert_eq!(
            (a[0].jobs, a[0].done, a[0].derived),
            (b[0].jobs, b[0].done, b[0].derived)
        );
        assert_eq!(a[0].checkpoint_every, Some(0.25));
        // both stores label the campaign with the revision of its stored numerics
        assert_eq!(a[0].numerics, oddflow_runner::NUMERICS_REVISION.to_string());
        assert_eq!(a[0].numerics, b[0].numerics);
        assert_eq!(b[0].checkpoint_every, Some(0.25));
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_copies_campaigns_both_ways_bit_for_bit() {
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("export");
    let dir = temp_dir("export");
    let campaign = five_seed_campaign(&dir, true);
    let (a, c) = (dir.join("a.sqlite"), dir.join("c.sqlite"));
    rt().block_on(async {
        run_fake(Arc::new(open(&a.to_string_lossy()).await), &campaign, &dir).await;
    });
    let export = |from: &str, to: &str, extra: &[&str]| {
        oddflow()
            .args(["export", "--db", from, "--to", to])
            .args(extra)
            .output()
            .unwrap()
    };
    let (a_s, c_s) = (a.to_string_lossy(), c.to_string_lossy());
    assert_ok(&export(&a_s, &url, &[]));
    // A second copy without --replace is refused and changes nothing.
    let again = export(&a_s, &url, &[]);
    assert!(!again.status.success());
    assert!(
        text(&again.stderr).contains("already in") && text(&again.stderr).contains("--replace")
    );
    assert_ok(&export(&a_s, &url, &["--replace"]));
    assert_ok(&export(&url, &c_s, &[]));
    rt().block_on(async {
        let (da, dc) = (
            open(&a_s).await.dump(None).await.unwrap(),
            open(&c_s).await.dump(None).await.unwrap(),
        );
        assert_eq!(da.campaigns, vec!["five-derived".to_string()]);
        assert!(
            da == dc,
            "the round trip SQLite -> PostgreSQL -> SQLite changed rows"
        );
    });
    assert_eq!(all_csv(&a_s), all_csv(&url));
    assert_eq!(all_csv(&a_s), all_csv(&c_s));
    // An unknown campaign is named in the error.
    let none = oddflow()
        .args(["export", "--db", &url, "--to", &c_s, "--campaign", "nope"])
        .output()
        .unwrap();
    assert!(!none.status.success() && text(&none.stderr).contains("\"nope\""));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn concurrent_claims_are_exclusive() {
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("claims");
    let dir = temp_dir("claims");
    let campaign = five_seed_campaign(&dir, true);
    let ids = rt().block_on(async {
        let store = Arc::new(open(&url).await);
        store.register(&campaign, None).await.unwrap();
        let (pending, running) = store.busy("five-derived").await.unwrap();
        assert!(pending > 0 && running == 0, "({pending}, {running})");
        let mut tasks = Vec::new();
        for k in 0..16 {
            let store = store.clone();
            tasks.push(tokio::spawn(async move {
                let owner = Owner {
                    host: format!("claimer{k}"),
                    pid: k,
                    start: 1,
                };
                let mut mine = Vec::new();
                while let Some(job) = store.claim("five-derived", &owner, "w").await.unwrap() {
                    mine.push(job.id);
                }
                mine
            }));
        }
        let mut all = Vec::new();
        for t in tasks {
            all.extend(t.await.unwrap());
        }
        // every claimed job is running now, none pending
        assert_eq!(store.busy("five-derived").await.unwrap(), (0, pending));
        all
    });
    let unique: HashSet<&String> = ids.iter().collect();
    let simulated: usize = pg
        .scalar(
            "claims",
            "SELECT count(*) FROM jobs WHERE state <> 'derived'",
        )
        .parse()
        .unwrap();
    assert_eq!(unique.len(), ids.len(), "a job was claimed twice");
    assert_eq!(ids.len(), simulated, "every simulated job is claimed once");
    assert_eq!(pg.scalar("claims", "SELECT max(attempts) FROM jobs"), "1");
    let _ = std::fs::remove_dir_all(&dir);
}

fn worker(url: &str, host: &str, ckpt: &Path, extra: &[&str]) -> Child {
    oddflow()
        .env("ODDFLOW_HOST", host)
        .args([
            "worker",
            "--db",
            url,
            "--lease-timeout",
            "3",
            "--heartbeat",
            "0.5",
        ])
        .args(["--op-timeout", "3", "--db-retry", "120"])
        .arg("--checkpoints")
        .arg(ckpt)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn register(url: &str) {
    register_file(url, &smoke());
}

fn register_file(url: &str, file: &Path) {
    let out = oddflow()
        .arg("campaign")
        .arg(file)
        .args(["--db", url, "--register-only"])
        .output()
        .unwrap();
    assert_ok(&out);
}

/// Checks a finished smoke campaign: every simulated job done exactly once, the same
/// numbers as one uninterrupted worker on SQLite.
fn assert_complete_and_identical(pg: &PgServer, db: &str, url: &str, reference: &str) {
    assert_eq!(
        pg.scalar(db, "SELECT count(*) FROM jobs WHERE state <> 'done'"),
        "0"
    );
    assert_eq!(
        pg.scalar(db, "SELECT count(*) FROM results"),
        "64",
        "lost results"
    );
    assert_eq!(
        pg.scalar(db, "SELECT max(completions) FROM jobs"),
        "1",
        "duplicated results"
    );
    let got = all_csv(url);
    assert!(
        got == reference,
        "results differ from the uninterrupted SQLite run"
    );
}

#[test]
fn twenty_worker_kills_lose_and_duplicate_nothing() {
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("kills");
    let dir = temp_dir("kills");
    let ckpt = dir.join("ckpt");
    // The smoke grid at five times the strain, so that twenty kills fit in it.
    let file = dir.join("long.toml");
    let long = std::fs::read_to_string(smoke())
        .unwrap()
        .replace("name = \"smoke\"", "name = \"long\"")
        .replace("strain = 1.0", "strain = 5.0");
    std::fs::write(&file, long).unwrap();
    let reference = support::reference(&file);
    register_file(&url, &file);
    // Each worker is its own "host": its jobs come back only when the lease runs out.
    let mut n = 0;
    let mut spawn = |url: &str| {
        n += 1;
        worker(url, &format!("host{n}"), &ckpt, &[])
    };
    let mut live: Vec<Child> = (0..3).map(|_| spawn(&url)).collect();
    // A fixed pseudo-random schedule (xorshift): which worker, and when.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut kills = 0;
    while kills < 20 {
        std::thread::sleep(Duration::from_millis(150 + next() % 500));
        let done: i64 = pg
            .scalar("kills", "SELECT count(*) FROM jobs WHERE state = 'done'")
            .parse()
            .unwrap();
        if done >= 60 {
            break;
        }
        let k = (next() % live.len() as u64) as usize;
        let mut victim = live.swap_remove(k);
        victim.kill().unwrap();
        victim.wait().unwrap();
        kills += 1;
        live.push(spawn(&url));
    }
    for w in live {
        assert_ok(&finish(w, Duration::from_secs(600)));
    }
    eprintln!(
        "{kills} kills; attempts abandoned: {}, resumed from a checkpoint: {}",
        pg.scalar(
            "kills",
            "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"
        ),
        pg.scalar("kills", "SELECT count(*) FROM attempts WHERE resumed = 1")
    );
    assert_eq!(kills, 20, "the campaign finished before twenty kills");
    assert_complete_and_identical(&pg, "kills", &url, &reference);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_server_restart_mid_campaign_is_ridden_out() {
    let Some(mut pg) = PgServer::start() else {
        return;
    };
    let url = pg.create_db("restart");
    let dir = temp_dir("restart");
    let ckpt = dir.join("ckpt");
    let _ = smoke_reference();
    register(&url);
    let workers: Vec<Child> = (1..=2)
        .map(|k| worker(&url, &format!("r{k}"), &ckpt, &[]))
        .collect();
    support::wait_for(Duration::from_secs(300), "ten finished jobs", || {
        pg.scalar("restart", "SELECT count(*) FROM jobs WHERE state = 'done'")
            .parse::<i64>()
            .unwrap()
            >= 10
    });
    // status names the workers (host, pid, lease age) and their running jobs.
    let st = oddflow().args(["status", "--db", &url]).output().unwrap();
    assert_ok(&st);
    let st = text(&st.stdout);
    assert!(
        st.contains("worker r") && st.contains("heartbeat") && st.contains("running in smoke: "),
        "{st}"
    );
    pg.stop();
    std::thread::sleep(Duration::from_secs(3));
    pg.launch();
    for w in workers {
        let out = finish(w, Duration::from_secs(600));
        assert_ok(&out);
        assert!(
            text(&out.stderr).contains("retrying"),
            "{}",
            text(&out.stderr)
        );
    }
    assert_complete_and_identical(&pg, "restart", &url, smoke_reference());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_checkpoints_and_gives_the_job_back() {
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("term");
    let dir = temp_dir("term");
    let ckpt = dir.join("ckpt");
    register(&url);
    let mut slow = oddflow();
    slow.env("ODDFLOW_FAKE_ENGINE", "1")
        .env("ODDFLOW_FAKE_ENGINE_MS", "20000")
        .args([
            "worker",
            "--db",
            &url,
            "--campaign",
            "smoke",
            "--heartbeat",
            "0.2",
        ])
        .arg("--checkpoints")
        .arg(&ckpt)
        .stderr(Stdio::piped());
    let child = slow.spawn().unwrap();
    support::wait_for(
        Duration::from_secs(30),
        "a job past its first checkpoint",
        || {
            pg.scalar(
                "term",
                "SELECT count(*) FROM jobs WHERE state = 'running' AND progress >= 0.25",
            ) == "1"
        },
    );
    let t0 = std::time::Instant::now();
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let out = finish(child, Duration::from_secs(10));
    let took = t0.elapsed();
    assert!(
        !out.status.success(),
        "an interrupted worker exits non-zero"
    );
    assert!(
        text(&out.stderr).contains("interrupt"),
        "{}",
        text(&out.stderr)
    );
    assert!(
        took < Duration::from_secs(5),
        "gave the job back after {took:?}"
    );
    assert_eq!(
        pg.scalar("term", "SELECT count(*) FROM jobs WHERE state = 'running'"),
        "0"
    );
    assert_eq!(
        pg.scalar(
            "term",
            "SELECT outcome FROM attempts ORDER BY started_at LIMIT 1"
        ),
        "interrupted"
    );
    let id = pg.scalar(
        "term",
        "SELECT job_id FROM attempts WHERE outcome = 'interrupted'",
    );
    assert!(ckpt.join(format!("{id}.ckpt")).exists(), "checkpoint kept");
    // The next worker resumes it from the checkpoint.
    let mut fast = oddflow();
    fast.env("ODDFLOW_FAKE_ENGINE", "1")
        .env("ODDFLOW_FAKE_ENGINE_MS", "0")
        .args(["worker", "--db", &url])
        .arg("--checkpoints")
        .arg(&ckpt);
    assert_ok(&fast.output().unwrap());
    assert_eq!(
        pg.scalar(
            "term",
            &format!("SELECT resumed FROM attempts WHERE job_id = '{id}' AND attempt = 2")
        ),
        "1"
    );
    assert_eq!(
        pg.scalar("term", "SELECT count(*) FROM jobs WHERE state = 'done'"),
        "64"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn credentials_never_appear_in_output_scripts_or_errors() {
    let Some(pg) = PgServer::start() else { return };
    pg.create_db("creds");
    let secret = "pw-S3CRET-42";
    // Trust authentication ignores the password, so a URL with one connects.
    let url = format!(
        "postgres://tester:{secret}@127.0.0.1:{}/creds?sslmode=disable",
        pg.port
    );
    let dir = temp_dir("creds");
    let mut outputs = Vec::new();
    let mut cmd = |args: &[&str], fake: bool| {
        let mut c = oddflow();
        c.args(args).env("PGPASSWORD", secret);
        if fake {
            c.env("ODDFLOW_FAKE_ENGINE", "1")
                .env("ODDFLOW_FAKE_ENGINE_MS", "0");
        }
        let o = c.output().unwrap();
        outputs.push((args.join(" "), text(&o.stdout) + &text(&o.stderr)));
        o
    };
    let smoke_s = smoke().to_string_lossy().into_owned();
    let script = dir.join("smoke.sbatch");
    assert_ok(&cmd(
        &["campaign", &smoke_s, "--db", &url, "--register-only"],
        false,
    ));
    assert_ok(&cmd(
        &[
            "worker",
            "--db",
            &url,
            "--checkpoints",
            &dir.to_string_lossy(),
        ],
        true,
    ));
    assert_ok(&cmd(&["status", "--db", &url], false));
    assert_ok(&cmd(&["results", "--db", &url, "--format", "csv"], false));
    assert_ok(&cmd(
        &[
            "slurm",
            &smoke_s,
            "--db",
            &url,
            "--tasks",
            "2",
            "--out",
            &script.to_string_lossy(),
        ],
        false,
    ));
    let closed = format!(
        "postgres://tester:{secret}@127.0.0.1:{}/creds",
        support::free_port()
    );
    let refused = cmd(&["status", "--db", &closed, "--busy-timeout", "2"], false);
    assert!(!refused.status.success());
    let bad = cmd(
        &[
            "status",
            "--db",
            &format!("postgres://tester:{secret}@[::1/x"),
        ],
        false,
    );
    assert!(!bad.status.success());
    let script_text = std::fs::read_to_string(&script).unwrap();
    assert!(script_text.contains("exec ") && script_text.contains("sslmode=disable"));
    assert!(!script_text.contains(secret), "{script_text}");
    for (args, out) in &outputs {
        assert!(
            !out.contains(secret),
            "`oddflow {args}` printed the password:\n{out}"
        );
    }
    // The refused connection still says where it tried.
    let (_, refused_text) = &outputs[outputs.len() - 2];
    assert!(
        refused_text.contains("postgres://tester@127.0.0.1"),
        "{refused_text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_report_reads_postgresql_through_the_store_as_it_reads_sqlite() {
    let Some(pg) = PgServer::start() else { return };
    pg.create_db("report");
    let secret = "pw-R3PORT-7";
    let url = format!("postgres://tester:{secret}@127.0.0.1:{}/report", pg.port);
    let dir = temp_dir("report");
    let sqlite = dir.join("a.sqlite").to_string_lossy().into_owned();
    for db in [sqlite.as_str(), url.as_str()] {
        let out = oddflow()
            .env("ODDFLOW_FAKE_ENGINE", "1")
            .env("ODDFLOW_FAKE_ENGINE_MS", "0")
            .arg("campaign")
            .arg(smoke())
            .args(["--db", db, "--progress", "plain"])
            .arg("--checkpoints")
            .arg(dir.join("ckpt"))
            .output()
            .unwrap();
        assert_ok(&out);
    }
    let report = |db: &str, out: &Path| {
        let o = oddflow()
            .args(["report", "--db", db, "--no-snapshots", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert_ok(&o);
        assert!(!(text(&o.stdout) + &text(&o.stderr)).contains(secret));
    };
    let (a, b) = (dir.join("from-sqlite"), dir.join("from-postgres"));
    report(&sqlite, &a);
    report(&url, &b);
    let shown = format!("postgres://tester@127.0.0.1:{}/report", pg.port);
    let mut compared = 0;
    for entry in std::fs::read_dir(&a).unwrap() {
        let name = entry.unwrap().file_name();
        let (pa, pb) = (a.join(&name), b.join(&name));
        if pa.is_dir() {
            continue;
        }
        let (ta, tb) = (std::fs::read(&pa).unwrap(), std::fs::read(&pb).unwrap());
        let (sa, sb) = (String::from_utf8_lossy(&ta), String::from_utf8_lossy(&tb));
        assert!(!sb.contains(secret), "{name:?} holds the password");
        // The pages name their database; everything else is the same, byte for byte.
        assert_eq!(
            sa.replace(&sqlite, "DB"),
            sb.replace(&shown, "DB"),
            "{name:?} differs between the stores"
        );
        compared += 1;
    }
    assert!(compared >= 5, "compared only {compared} files");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn passwords_come_from_the_url_pgpassword_or_pgpass_and_never_show() {
    let secret = "pw-AUTH-9q";
    let Some(pg) = PgServer::start_with_password(secret) else {
        return;
    };
    pg.create_db("auth");
    let dir = temp_dir("auth");
    let bare = format!("postgres://tester@127.0.0.1:{}/auth", pg.port);
    let with_pw = format!("postgres://tester:{secret}@127.0.0.1:{}/auth", pg.port);
    let status = |url: &str, env: &[(&str, &str)]| {
        let mut c = oddflow();
        c.args(["status", "--db", url, "--busy-timeout", "5"])
            .env("HOME", &dir);
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        let all = text(&o.stdout) + &text(&o.stderr);
        assert!(!all.contains(secret), "the password was printed:\n{all}");
        (o.status.success(), all)
    };
    // From the URL, from PGPASSWORD, from ~/.pgpass.
    assert!(status(&with_pw, &[]).0);
    assert!(status(&bare, &[("PGPASSWORD", secret)]).0);
    let pgpass = dir.join(".pgpass");
    std::fs::write(
        &pgpass,
        format!("127.0.0.1:{}:auth:tester:{secret}\n", pg.port),
    )
    .unwrap();
    assert!(
        Command::new("chmod")
            .arg("600")
            .arg(&pgpass)
            .status()
            .unwrap()
            .success()
    );
    assert!(status(&bare, &[]).0, "the password from ~/.pgpass");
    std::fs::remove_file(&pgpass).unwrap();
    // Without one, or with a wrong one, the server refuses, and the message names the
    // user and the server but not what was tried.
    let (ok, msg) = status(&bare, &[]);
    assert!(!ok && msg.contains("postgres://tester@127.0.0.1"), "{msg}");
    let wrong = format!(
        "postgres://tester:{secret}-wrong@127.0.0.1:{}/auth",
        pg.port
    );
    let (ok, msg) = status(&wrong, &[]);
    assert!(
        !ok && msg.contains("password authentication failed"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn builds_are_recorded_and_slurm_takes_its_time_limit_from_the_estimate() {
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("builds");
    let dir = temp_dir("builds");
    let file = dir.join("tiny.toml");
    std::fs::write(
        &file,
        "name = \"tiny\"\nparticles = 60\nstrain = 0.3\naverage_from = 0.1\n[grid]\n\
         models = [\"smooth\", \"gear\"]\nflows = [\"shear\"]\nphi = [0.4, 0.6]\nrates = [1]\nseeds = [1]\n",
    )
    .unwrap();
    let out = oddflow()
        .arg("campaign")
        .arg(&file)
        .args(["--db", &url, "--workers", "2", "--progress", "plain"])
        .arg("--checkpoints")
        .arg(dir.join("ckpt"))
        .output()
        .unwrap();
    assert_ok(&out);
    let status = oddflow().args(["status", "--db", &url]).output().unwrap();
    assert_ok(&status);
    let version = text(&oddflow().arg("--version").output().unwrap().stdout);
    let build = version.trim().strip_prefix("oddflow ").unwrap().to_owned();
    assert!(
        text(&status.stdout).contains(&format!("builds of tiny: {build}: 4 results of 4 attempts")),
        "{}",
        text(&status.stdout)
    );
    // without --time, the script's limit comes from the estimate, fitted on these runs
    let script = dir.join("tiny.sbatch");
    let out = oddflow()
        .arg("slurm")
        .arg(&file)
        .args(["--db", &url, "--tasks", "2"])
        .arg("--checkpoints")
        .arg(dir.join("ckpt"))
        .arg("--logs")
        .arg(dir.join("logs"))
        .arg("--out")
        .arg(&script)
        .output()
        .unwrap();
    assert_ok(&out);
    let stdout = text(&out.stdout);
    let runs = format!(
        "4 finished runs of numerics revision {}",
        oddflow_runner::NUMERICS_REVISION
    );
    assert!(stdout.contains(&runs), "{stdout}");
    let time = stdout
        .lines()
        .find_map(|l| l.strip_prefix("--time not given: "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no time in:\n{stdout}"));
    let sbatch = std::fs::read_to_string(&script).unwrap();
    assert!(
        sbatch.contains(&format!("#SBATCH --time={time}\n")),
        "{sbatch}"
    );
}
