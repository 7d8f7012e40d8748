//! A single-node Slurm cluster (slurmctld, slurmd and munge in a temporary directory,
//! on private ports and a private munge socket) runs the smoke campaign as a job array
//! written by `oddflow slurm --submit`, against a PostgreSQL server on loopback. One
//! array task is cancelled mid-job (Slurm sends SIGTERM, then SIGKILL after KillWait =
//! 5 s): its worker checkpoints and gives the job back, the other tasks finish the
//! campaign, and the results equal one uninterrupted worker on SQLite byte for byte.
//!
//! Needs root, slurm-wlm, munge and PostgreSQL's server binaries (.ci/run installs
//! them); without them the test says so and returns, unless ODDFLOW_REQUIRE_SLURM=1.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use support::{
    PgServer, all_csv, assert_ok, oddflow, smoke, smoke_reference, temp_dir, text, wait_for,
};

fn skip(why: &str) {
    assert!(
        !std::env::var("ODDFLOW_REQUIRE_SLURM").is_ok_and(|v| v == "1"),
        "ODDFLOW_REQUIRE_SLURM=1 but {why}"
    );
    eprintln!("SKIPPED: {why}");
}

fn found(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The daemons of one test; shut down on drop.
struct Slurm {
    dir: PathBuf,
    conf: PathBuf,
}

impl Slurm {
    fn start() -> Option<Slurm> {
        if !support::is_root() {
            skip("a single-node Slurm needs root");
            return None;
        }
        for p in [
            "slurmctld",
            "slurmd",
            "munged",
            "sbatch",
            "scancel",
            "squeue",
            "sinfo",
        ] {
            if !found(p) {
                skip(&format!("{p} not found (apt-get install slurm-wlm munge)"));
                return None;
            }
        }
        let dir = temp_dir("slurm");
        let munge = dir.join("munge");
        for d in ["munge", "state", "spool", "log", "logs", "ckpt"] {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        let chmod = |mode: &str, p: &Path| {
            assert!(
                Command::new("chmod")
                    .arg(mode)
                    .arg(p)
                    .status()
                    .unwrap()
                    .success()
            )
        };
        chmod("711", &dir);
        chmod("711", &munge);
        let out = Command::new("dd")
            .args(["if=/dev/urandom", "bs=1024", "count=1"])
            .arg(format!("of={}", munge.join("munge.key").display()))
            .output()
            .unwrap();
        assert_ok(&out);
        chmod("400", &munge.join("munge.key"));
        assert!(
            Command::new("chown")
                .args(["-R", "munge:munge"])
                .arg(&munge)
                .status()
                .unwrap()
                .success()
        );
        let m = |f: &str| munge.join(f).display().to_string();
        let out = Command::new("runuser")
            .args(["-u", "munge", "--", "munged"])
            .arg(format!("--socket={}", m("sock")))
            .arg(format!("--key-file={}", m("munge.key")))
            .arg(format!("--pid-file={}", m("munged.pid")))
            .arg(format!("--log-file={}", m("munged.log")))
            .arg(format!("--seed-file={}", m("seed")))
            .output()
            .unwrap();
        assert_ok(&out);
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .unwrap()
            .trim()
            .split('.')
            .next()
            .unwrap()
            .to_owned();
        let topology = text(&Command::new("slurmd").arg("-C").output().unwrap().stdout);
        let field = |name: &str| {
            topology
                .split_whitespace()
                .find_map(|f| f.strip_prefix(&format!("{name}=")).map(str::to_owned))
                .unwrap_or_else(|| "1".into())
        };
        let (cpus, sockets, cores, threads) = (
            field("CPUs"),
            field("SocketsPerBoard"),
            field("CoresPerSocket"),
            field("ThreadsPerCore"),
        );
        let d = |s: &str| dir.join(s).display().to_string();
        let conf = format!(
            "ClusterName=oddflowtest\nSlurmctldHost={host}\nSlurmUser=root\nSlurmctldPort=16817\nSlurmdPort=16818\n\
             AuthType=auth/munge\nAuthInfo=socket={}\nStateSaveLocation={}\nSlurmdSpoolDir={}\n\
             SlurmctldPidFile={}\nSlurmdPidFile={}\nSlurmctldLogFile={}\nSlurmdLogFile={}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nJobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
             MpiDefault=none\nMailProg=/bin/true\nReturnToService=2\nKillWait=5\n\
             SchedulerParameters=batch_sched_delay=0,sched_min_interval=100000\n\
             NodeName={host} CPUs={cpus} Sockets={sockets} CoresPerSocket={cores} ThreadsPerCore={threads} RealMemory=1000 State=UNKNOWN\n\
             PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            m("sock"),
            d("state"),
            d("spool"),
            d("slurmctld.pid"),
            d("slurmd.pid"),
            d("log/slurmctld.log"),
            d("log/slurmd.log"),
        );
        let conf_path = dir.join("slurm.conf");
        std::fs::write(&conf_path, conf).unwrap();
        let slurm = Slurm {
            dir,
            conf: conf_path,
        };
        for daemon in ["slurmctld", "slurmd"] {
            let out = slurm
                .cmd(daemon)
                .arg("-f")
                .arg(&slurm.conf)
                .output()
                .unwrap();
            assert_ok(&out);
        }
        wait_for(Duration::from_secs(60), "an idle Slurm node", || {
            text(
                &slurm
                    .cmd("sinfo")
                    .args(["-h", "-o", "%T"])
                    .output()
                    .unwrap()
                    .stdout,
            )
            .lines()
            .any(|l| l.trim() == "idle")
        });
        Some(slurm)
    }

    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }
}

impl Drop for Slurm {
    fn drop(&mut self) {
        let _ = self
            .cmd("scancel")
            .args(["--cluster", "oddflowtest", "-u", "root"])
            .output();
        let _ = self.cmd("scontrol").arg("shutdown").output();
        std::thread::sleep(Duration::from_millis(500));
        for pid_file in ["slurmctld.pid", "slurmd.pid", "munge/munged.pid"] {
            if let Ok(pid) = std::fs::read_to_string(self.dir.join(pid_file)) {
                signal(pid.trim(), "KILL");
            }
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Sends `SIG<name>` to a process; whether it still exists does not matter here.
fn signal(pid: &str, name: &str) {
    let _ = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(pid)
        .status();
}

/// Stops (SIGSTOP) a worker in the first quarter of a job and returns its pid and the
/// array task it runs in. A job is in its first quarter while it has no checkpoint yet
/// (the smoke campaign writes one every quarter of its strain); the task is found from its
/// log, where the worker names itself `host:pid/w0` when it starts a job. Workers caught
/// later in their jobs are let go on at once.
fn freeze_a_worker_early_in_a_job(
    pg: &PgServer,
    logs: &Path,
    checkpoints: &Path,
) -> (String, String) {
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while std::time::Instant::now() < deadline {
        let running = pg.scalar(
            "slurm",
            "SELECT concat_ws(' ', owner_pid, id) FROM jobs WHERE state = 'running' \
             ORDER BY started_at DESC LIMIT 1",
        );
        let Some((pid, job)) = running.split_once(' ') else {
            std::thread::sleep(Duration::from_millis(5));
            continue;
        };
        signal(pid, "STOP");
        let still = pg.scalar(
            "slurm",
            &format!(
                "SELECT count(*) FROM jobs WHERE state = 'running' AND id = '{job}' \
                 AND owner_pid = {pid}"
            ),
        ) == "1";
        let checkpointed = std::fs::read_dir(checkpoints)
            .map(|entries| {
                entries
                    .flatten()
                    .any(|e| e.file_name().to_string_lossy().starts_with(job))
            })
            .unwrap_or(true);
        let marker = format!(":{pid}/w");
        let task = std::fs::read_dir(logs).ok().and_then(|entries| {
            entries.flatten().find_map(|e| {
                let path = e.path();
                let log = std::fs::read_to_string(&path).ok()?;
                log.contains(&marker)
                    .then(|| path.file_stem()?.to_str().map(str::to_owned))
                    .flatten()
            })
        });
        match task {
            Some(task) if still && !checkpointed => return (pid.to_owned(), task),
            _ => signal(pid, "CONT"),
        }
    }
    panic!("no worker was caught in the first quarter of a job within a minute");
}

/// Waits until a stopped process has SIGTERM pending (or runs again, or is gone).
fn wait_for_pending_sigterm(pid: &str) {
    let status = format!("/proc/{pid}/status");
    wait_for(Duration::from_secs(30), "Slurm's SIGTERM", || {
        let Ok(s) = std::fs::read_to_string(&status) else {
            return true;
        };
        let field = |name: &str| {
            s.lines()
                .find_map(|l| l.strip_prefix(name))
                .map(str::trim)
                .unwrap_or("")
                .to_owned()
        };
        let pending = u64::from_str_radix(&field("ShdPnd:"), 16).unwrap_or(0)
            | u64::from_str_radix(&field("SigPnd:"), 16).unwrap_or(0);
        !field("State:").starts_with('T') || pending & (1 << (15 - 1)) != 0
    });
}

/// One single-node Slurm at a time: the tests of this file share its ports.
static ONE_SLURM: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_slurm() -> std::sync::MutexGuard<'static, ()> {
    ONE_SLURM.lock().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn a_slurm_array_finishes_the_campaign_after_a_task_is_cancelled() {
    let _one = one_slurm();
    let Some(slurm) = Slurm::start() else { return };
    let Some(pg) = PgServer::start() else { return };
    let url = pg.create_db("slurm");
    let reference = smoke_reference();
    let script = slurm.dir.join("smoke.sbatch");
    let out = oddflow()
        .env("SLURM_CONF", &slurm.conf)
        .arg("slurm")
        .arg(smoke())
        .args([
            "--db",
            &url,
            "--tasks",
            "3",
            "--cpus-per-task",
            "1",
            "--time",
            "00:20:00",
        ])
        .args(["--lease-timeout", "10", "--heartbeat", "0.5", "--submit"])
        .arg("--checkpoints")
        .arg(slurm.dir.join("ckpt"))
        .arg("--logs")
        .arg(slurm.dir.join("logs"))
        .arg("--out")
        .arg(&script)
        .output()
        .unwrap();
    assert_ok(&out);
    let stdout = text(&out.stdout);
    let array = stdout
        .lines()
        .find_map(|l| l.strip_prefix("submitted job array "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no job id in:\n{stdout}"))
        .to_owned();
    let script_text = std::fs::read_to_string(&script).unwrap();
    assert!(script_text.lines().last().unwrap().starts_with("exec "));
    // Wait until two tasks run jobs, then cancel one of them mid-job.
    wait_for(
        Duration::from_secs(120),
        "two running jobs and five done",
        || {
            pg.scalar("slurm", "SELECT count(*) FROM jobs WHERE state = 'running'") == "2"
                && pg
                    .scalar("slurm", "SELECT count(*) FROM jobs WHERE state = 'done'")
                    .parse::<i64>()
                    .unwrap()
                    >= 5
        },
    );
    // A smoke job lasts well under a second, and Slurm's SIGTERM reaches a task some time
    // after `scancel` returns, so a task picked at random may well have finished its job
    // by then. Freeze a worker early in a job (its job cannot end while it is stopped),
    // cancel that worker's task, and let it go on once the SIGTERM is pending: it is then
    // handled mid-job.
    let (pid, task) =
        freeze_a_worker_early_in_a_job(&pg, &slurm.dir.join("logs"), &slurm.dir.join("ckpt"));
    let cancel = slurm.cmd("scancel").arg(&task).output().unwrap();
    wait_for_pending_sigterm(&pid);
    signal(&pid, "CONT");
    assert_ok(&cancel);
    wait_for(Duration::from_secs(900), "the array to finish", || {
        text(
            &slurm
                .cmd("squeue")
                .args(["-h", "-r", "-j", &array])
                .output()
                .unwrap()
                .stdout,
        )
        .trim()
        .is_empty()
    });
    let log_dir = slurm.dir.join("logs");
    let cancelled_log =
        std::fs::read_to_string(log_dir.join(format!("{task}.out"))).unwrap_or_default();
    assert!(
        cancelled_log.contains("interrupt"),
        "the cancelled task's worker got SIGTERM and stopped cleanly:\n{cancelled_log}"
    );
    assert_eq!(
        pg.scalar(
            "slurm",
            "SELECT count(*) FROM attempts WHERE outcome = 'interrupted'"
        ),
        "1",
        "the cancelled task gave its job back; its log:\n{cancelled_log}\nattempts:\n{}",
        pg.scalar(
            "slurm",
            "SELECT string_agg(concat_ws(' ', job_id, attempt, worker, outcome, detail), E'\\n' \
             ORDER BY started_at) FROM attempts"
        )
    );
    assert_eq!(
        pg.scalar("slurm", "SELECT count(*) FROM jobs WHERE state <> 'done'"),
        "0"
    );
    assert_eq!(pg.scalar("slurm", "SELECT max(completions) FROM jobs"), "1");
    assert!(
        all_csv(&url) == reference,
        "results differ from the uninterrupted SQLite run"
    );
}

/// The single-run script of docs/cluster.md ("One run under Slurm"): the batch process
/// `exec`s `oddflow run`, is sent SIGTERM as `--signal=B:TERM@…` sends it (here by
/// `scancel --batch --signal=TERM` once the first checkpoint exists), checkpoints and
/// exits 143; the same script submitted again resumes the run to its end, and the folder
/// holds what an uninterrupted run's does, bit for bit (summary.json but its wall time).
#[test]
fn a_single_run_under_slurm_stops_on_sigterm_and_the_same_script_resumes_it() {
    let _one = one_slurm();
    let Some(slurm) = Slurm::start() else { return };
    let scene = "--model ratchet-cw --flow shear --phi 0.65 --rate +1 --particles 80 --strain 12";
    let reference = slurm.dir.join("reference");
    let out = oddflow()
        .arg("run")
        .args(scene.split(' '))
        .args(["--checkpoint-every", "0.5", "--out"])
        .arg(&reference)
        .output()
        .unwrap();
    assert_ok(&out);
    let dir = slurm.dir.join("r1");
    let script = slurm.dir.join("run.sbatch");
    let bin = env!("CARGO_BIN_EXE_oddflow");
    let log = slurm.dir.join("logs");
    std::fs::write(
        &script,
        format!(
            "#!/bin/bash\n#SBATCH --time=00:20:00\n#SBATCH --cpus-per-task=1\n\
             #SBATCH --signal=B:TERM@120\n#SBATCH --output={log}/%j.out\nset -euo pipefail\n\
             dir={dir}\nif [[ -f $dir/run.json ]]; then\n  exec {bin} run --resume \"$dir\"\nfi\n\
             exec {bin} run {scene} --checkpoint-every 0.5 --out \"$dir\"\n",
            log = log.display(),
            dir = dir.display(),
        ),
    )
    .unwrap();
    let submit = || {
        let out = slurm
            .cmd("sbatch")
            .arg("--parsable")
            .arg(&script)
            .output()
            .unwrap();
        assert_ok(&out);
        text(&out.stdout).trim().to_owned()
    };
    let gone = |job: &str| {
        wait_for(Duration::from_secs(300), "the job to end", || {
            text(
                &slurm
                    .cmd("squeue")
                    .args(["-h", "-j", job])
                    .output()
                    .unwrap()
                    .stdout,
            )
            .trim()
            .is_empty()
        })
    };
    let first = submit();
    wait_for(Duration::from_secs(120), "the first checkpoint", || {
        dir.join("checkpoint.json").exists()
    });
    let cancel = slurm
        .cmd("scancel")
        .args(["--batch", "--signal=TERM", &first])
        .output()
        .unwrap();
    assert_ok(&cancel);
    gone(&first);
    let first_log = std::fs::read_to_string(log.join(format!("{first}.out"))).unwrap();
    assert!(
        first_log.contains("interrupted by SIGTERM")
            && first_log.contains(&format!("oddflow run --resume {}", dir.display())),
        "{first_log}"
    );
    let second = submit();
    gone(&second);
    let second_log = std::fs::read_to_string(log.join(format!("{second}.out"))).unwrap();
    assert!(second_log.contains("resuming"), "{second_log}");
    let folder = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let mut bytes = std::fs::read(e.path()).unwrap();
                if name == "summary.json" {
                    let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                    v.as_object_mut().unwrap().remove("wall_seconds");
                    bytes = serde_json::to_vec(&v).unwrap();
                }
                (name, bytes)
            })
            .collect();
        files.sort();
        files
    };
    assert!(
        folder(&dir) == folder(&reference),
        "the resumed folder differs from the uninterrupted run's:\n{second_log}"
    );
}
