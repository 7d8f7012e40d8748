//! Several hosts on one machine: network namespaces joined by a bridge that lives in a
//! namespace of its own (the root namespace is not touched). The PostgreSQL server runs
//! in host 1 (10.213.0.1), workers in hosts 2 and 3, each with its own host identity;
//! checkpoints go to a directory every host sees, as on a cluster's shared file system.
//! Every test builds and removes its own namespaces, and talks only to addresses inside
//! them and to loopback.
//!
//! Scenarios, all on `campaigns/smoke.toml` with the real engine, each compared byte
//! for byte with one uninterrupted worker on SQLite:
//! - four workers on two hosts;
//! - a worker host killed mid-campaign (every process in its namespace, SIGKILL);
//! - a worker host's link cut mid-campaign (its bridge port down; nothing is sent);
//! - the database server restarted mid-campaign.
//!
//! Needs root, iproute2 and PostgreSQL's server binaries; without them the tests say so
//! and return, unless ODDFLOW_REQUIRE_POSTGRES=1.

mod support;

use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use support::{PgServer, all_csv, assert_ok, smoke, smoke_reference, temp_dir, text, wait_for};

/// Namespaces of one test: `<tag>sw` (the bridge) and `<tag>h1..h3`.
struct Hosts {
    tag: String,
}

fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().expect("running ip");
    assert_ok(&out);
}

impl Hosts {
    fn new() -> Option<Hosts> {
        let root = support::is_root();
        let has_ip = Command::new("ip")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success());
        if !root || !has_ip {
            support::skip("network namespaces need root and iproute2 (`ip`)");
            return None;
        }
        static N: AtomicU32 = AtomicU32::new(0);
        let tag = format!(
            "o{}k{}",
            std::process::id() % 100_000,
            N.fetch_add(1, Ordering::Relaxed)
        );
        let hosts = Hosts { tag };
        let sw = hosts.ns("sw");
        ip(&["netns", "add", &sw]);
        ip(&["-n", &sw, "link", "add", "br0", "type", "bridge"]);
        ip(&["-n", &sw, "link", "set", "br0", "up"]);
        for i in 1..=3 {
            let h = hosts.ns(&format!("h{i}"));
            let (veth, port) = (format!("{}h{i}", hosts.tag), hosts.port(i));
            ip(&["netns", "add", &h]);
            ip(&["link", "add", &veth, "type", "veth", "peer", "name", &port]);
            ip(&["link", "set", &veth, "netns", &h]);
            ip(&["link", "set", &port, "netns", &sw]);
            ip(&["-n", &sw, "link", "set", &port, "master", "br0", "up"]);
            ip(&["-n", &h, "link", "set", "lo", "up"]);
            ip(&[
                "-n",
                &h,
                "addr",
                "add",
                &format!("10.213.0.{i}/24"),
                "dev",
                &veth,
            ]);
            ip(&["-n", &h, "link", "set", &veth, "up"]);
        }
        Some(hosts)
    }

    fn ns(&self, name: &str) -> String {
        format!("{}{name}", self.tag)
    }

    /// The bridge port of host i.
    fn port(&self, i: u32) -> String {
        format!("{}s{i}", self.tag)
    }

    fn prefix(&self, host: u32) -> Vec<String> {
        ["ip", "netns", "exec"]
            .map(String::from)
            .into_iter()
            .chain([self.ns(&format!("h{host}"))])
            .collect()
    }

    /// A worker on host `host` (identity `h<host>-<n>`).
    fn worker(&self, host: u32, n: u32, url: &str, ckpt: &std::path::Path) -> Child {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.ns(&format!("h{host}"))])
            .arg(env!("CARGO_BIN_EXE_oddflow"))
            .current_dir(support::WORKSPACE)
            .env_remove("ODDFLOW_FAKE_ENGINE")
            .env("ODDFLOW_HOST", format!("h{host}-{n}"))
            .args([
                "worker",
                "--db",
                url,
                "--lease-timeout",
                "4",
                "--heartbeat",
                "0.5",
            ])
            .args(["--op-timeout", "3", "--db-retry", "300"])
            .arg("--checkpoints")
            .arg(ckpt)
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        c.spawn().unwrap()
    }

    /// Registers the smoke campaign from host 2.
    fn register(&self, url: &str) {
        let out = Command::new("ip")
            .args(["netns", "exec", &self.ns("h2")])
            .arg(env!("CARGO_BIN_EXE_oddflow"))
            .arg("campaign")
            .arg(smoke())
            .args(["--db", url, "--register-only"])
            .output()
            .unwrap();
        assert_ok(&out);
    }

    /// SIGKILL to every process of a namespace.
    fn kill_host(&self, host: u32) {
        let out = Command::new("ip")
            .args(["netns", "pids", &self.ns(&format!("h{host}"))])
            .output()
            .unwrap();
        for pid in text(&out.stdout).split_whitespace() {
            let _ = Command::new("kill").args(["-KILL", pid]).status();
        }
    }

    fn link(&self, host: u32, up: bool) {
        ip(&[
            "-n",
            &self.ns("sw"),
            "link",
            "set",
            &self.port(host),
            if up { "up" } else { "down" },
        ]);
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for name in ["h1", "h2", "h3", "sw"] {
            let ns = self.ns(name);
            if let Ok(out) = Command::new("ip").args(["netns", "pids", &ns]).output() {
                for pid in text(&out.stdout).split_whitespace() {
                    let _ = Command::new("kill").args(["-KILL", pid]).status();
                }
            }
            let _ = Command::new("ip").args(["netns", "del", &ns]).status();
        }
    }
}

/// The server in host 1, reachable by the other hosts, with a `jobs` database.
fn server(hosts: &Hosts) -> Option<(PgServer, String)> {
    let pg = PgServer::start_with(
        "10.213.0.1",
        hosts.prefix(1),
        &["host all all 10.213.0.0/24 trust"],
    )?;
    let url = pg.create_db("jobs");
    Some((pg, url))
}

fn done(pg: &PgServer) -> i64 {
    pg.scalar("jobs", "SELECT count(*) FROM jobs WHERE state = 'done'")
        .parse()
        .unwrap()
}

/// A worker's output once it exits (15 minutes at most).
fn finish(child: Child) -> std::process::Output {
    support::finish(child, Duration::from_secs(900))
}

fn assert_complete_and_identical(pg: &PgServer) {
    assert_eq!(
        pg.scalar("jobs", "SELECT count(*) FROM jobs WHERE state <> 'done'"),
        "0"
    );
    assert_eq!(
        pg.scalar("jobs", "SELECT count(*) FROM results"),
        "64",
        "lost results"
    );
    assert_eq!(
        pg.scalar("jobs", "SELECT max(completions) FROM jobs"),
        "1",
        "duplicated results"
    );
    // The test process is in the root namespace: read over the server's socket.
    let csv = all_csv(&pg_socket_url(pg));
    assert!(
        csv == smoke_reference(),
        "results differ from the uninterrupted SQLite run"
    );
}

/// The server's URL over its Unix socket (the test process is in the root namespace,
/// which has no route to the hosts; the socket is on the shared file system).
fn pg_socket_url(pg: &PgServer) -> String {
    format!(
        "postgres://tester@localhost/jobs?host={}&port={}",
        pg.dir.display(),
        pg.port
    )
}

#[test]
fn four_workers_on_two_hosts_match_one_worker_on_sqlite() {
    let Some(hosts) = Hosts::new() else { return };
    let Some((pg, url)) = server(&hosts) else {
        return;
    };
    let dir = temp_dir("cluster-four");
    let ckpt = dir.join("ckpt");
    let _ = smoke_reference();
    hosts.register(&url);
    let workers: Vec<Child> = [(2, 1), (2, 2), (3, 1), (3, 2)]
        .into_iter()
        .map(|(h, n)| hosts.worker(h, n, &url, &ckpt))
        .collect();
    for w in workers {
        assert_ok(&finish(w));
    }
    let by_host = pg.scalar(
        "jobs",
        "SELECT string_agg(DISTINCT split_part(owner_host, '-', 1), ',') FROM attempts",
    );
    assert_eq!(by_host, "h2,h3", "both hosts ran jobs");
    assert_eq!(
        pg.scalar("jobs", "SELECT count(DISTINCT owner_host) FROM attempts"),
        "4",
        "all four workers ran jobs"
    );
    assert_complete_and_identical(&pg);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_worker_host_killed_mid_campaign() {
    let Some(hosts) = Hosts::new() else { return };
    let Some((pg, url)) = server(&hosts) else {
        return;
    };
    let dir = temp_dir("cluster-kill");
    let ckpt = dir.join("ckpt");
    let _ = smoke_reference();
    hosts.register(&url);
    let victims: Vec<Child> = (1..=2).map(|n| hosts.worker(2, n, &url, &ckpt)).collect();
    let survivor = hosts.worker(3, 1, &url, &ckpt);
    wait_for(Duration::from_secs(300), "ten finished jobs", || {
        done(&pg) >= 10
    });
    hosts.kill_host(2);
    for mut v in victims {
        let _ = v.wait();
    }
    let killed_with_jobs = pg.scalar(
        "jobs",
        "SELECT count(*) FROM jobs WHERE state = 'running' AND owner_host LIKE 'h2-%'",
    );
    assert_ok(&finish(survivor));
    eprintln!("host 2 killed holding {killed_with_jobs} running jobs");
    assert_eq!(
        pg.scalar(
            "jobs",
            "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"
        ),
        killed_with_jobs,
        "every job of the dead host was re-queued once"
    );
    assert_complete_and_identical(&pg);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_worker_host_link_cut_mid_campaign() {
    let Some(hosts) = Hosts::new() else { return };
    let Some((pg, url)) = server(&hosts) else {
        return;
    };
    let dir = temp_dir("cluster-cut");
    let ckpt = dir.join("ckpt");
    let _ = smoke_reference();
    hosts.register(&url);
    let cut: Vec<Child> = (1..=2).map(|n| hosts.worker(2, n, &url, &ckpt)).collect();
    let survivor = hosts.worker(3, 1, &url, &ckpt);
    wait_for(Duration::from_secs(300), "ten finished jobs", || {
        done(&pg) >= 10
    });
    hosts.link(2, false);
    assert_ok(&finish(survivor));
    // The campaign is complete while host 2 is still cut off; its workers are alive
    // and retrying. Reconnect them: whatever they finish now is refused (their leases
    // were taken over), and they exit.
    assert_complete_and_identical(&pg);
    let taken_over = pg.scalar(
        "jobs",
        "SELECT count(*) FROM attempts WHERE outcome = 'abandoned' AND owner_host LIKE 'h2-%'",
    );
    assert_ne!(taken_over, "0", "the cut host's jobs were taken over");
    hosts.link(2, true);
    for w in cut {
        let out = finish(w);
        assert_ok(&out);
        let log = text(&out.stderr);
        assert!(log.contains("retrying"), "the cut worker retried:\n{log}");
    }
    assert_complete_and_identical(&pg);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_database_server_restarted_mid_campaign() {
    let Some(hosts) = Hosts::new() else { return };
    let Some((mut pg, url)) = server(&hosts) else {
        return;
    };
    let dir = temp_dir("cluster-restart");
    let ckpt = dir.join("ckpt");
    let _ = smoke_reference();
    hosts.register(&url);
    let workers: Vec<Child> = [(2, 1), (3, 1)]
        .into_iter()
        .map(|(h, n)| hosts.worker(h, n, &url, &ckpt))
        .collect();
    wait_for(Duration::from_secs(300), "ten finished jobs", || {
        done(&pg) >= 10
    });
    pg.stop();
    std::thread::sleep(Duration::from_secs(3));
    pg.launch();
    for w in workers {
        let out = finish(w);
        assert_ok(&out);
        let log = text(&out.stderr);
        assert!(
            log.contains("retrying"),
            "the worker rode out the restart:\n{log}"
        );
    }
    assert_complete_and_identical(&pg);
    let _ = std::fs::remove_dir_all(&dir);
}
