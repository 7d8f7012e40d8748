//! Who owns a running job: host name, process id and the process's start time, so that a
//! restarted orchestrator can tell a job of a live process from one left behind by a
//! killed one. On the same host a process is alive when `/proc/<pid>/stat` exists, is not
//! a zombie and has the recorded start time (a reused pid has another); for other hosts,
//! or without `/proc`, the heartbeat lease decides.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Identity of an orchestrator process.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Owner {
    /// Host name (`$ODDFLOW_HOST`, else `/proc/sys/kernel/hostname`, else `$HOSTNAME`,
    /// else `"localhost"`).
    pub host: String,
    /// Process id.
    pub pid: u32,
    /// Start time of the process in clock ticks since boot (0 when unknown).
    pub start: u64,
}

/// Owner columns of a running job, as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct Lease {
    /// Job id.
    pub job_id: String,
    /// Owner that claimed it.
    pub owner: Owner,
    /// Last heartbeat (Unix seconds).
    pub heartbeat_at: f64,
}

impl Owner {
    /// This process.
    pub fn current() -> Owner {
        let pid = std::process::id();
        Owner {
            host: host_name(),
            pid,
            start: process_start(pid).unwrap_or(0),
        }
    }

    /// Name of a worker slot of this process, e.g. `node1:4242/w0`.
    pub fn worker_name(&self, slot: usize) -> String {
        format!("{}:{}/w{slot}", self.host, self.pid)
    }

    /// Whether a running job's owner is gone: for this host by process liveness, else
    /// (or when liveness cannot be checked) by a heartbeat older than `lease`.
    pub fn is_stale(&self, lease: &Lease, now: f64, timeout: Duration) -> bool {
        if lease.owner == *self {
            return false;
        }
        let expired = now - lease.heartbeat_at > timeout.as_secs_f64();
        if lease.owner.host != self.host || !proc_available() {
            return expired;
        }
        match process_start(lease.owner.pid) {
            Some(start) => lease.owner.start != 0 && start != lease.owner.start,
            None => true,
        }
    }
}

/// Current time in Unix seconds.
pub fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// `$ODDFLOW_HOST` when set (hosts that share a name, e.g. containers or network
/// namespaces of one machine, must be told apart), else the kernel's host name.
fn host_name() -> String {
    if let Ok(h) = std::env::var("ODDFLOW_HOST")
        && !h.trim().is_empty()
    {
        return h.trim().to_owned();
    }
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok().filter(|s| !s.is_empty()))
        .unwrap_or_else(|| "localhost".to_owned())
}

fn proc_available() -> bool {
    std::path::Path::new("/proc/self/stat").exists()
}

/// Start time (field 22 of `/proc/<pid>/stat`) of a live, non-zombie process.
fn process_start(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may contain spaces: split after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // fields[0] is field 3 (state), so field 22 is fields[19].
    if matches!(fields.first(), Some(&"Z") | Some(&"X")) {
        return None;
    }
    fields.get(19)?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lease(owner: Owner, heartbeat_at: f64) -> Lease {
        Lease {
            job_id: "j".into(),
            owner,
            heartbeat_at,
        }
    }

    #[test]
    fn own_jobs_and_live_processes_are_not_stale() {
        let me = Owner::current();
        assert!(me.start > 0, "this test needs /proc");
        assert!(!me.is_stale(&lease(me.clone(), 0.0), now(), Duration::from_secs(1)));
        // A live process of the same host (pid 1) is not stale even with an old heartbeat.
        let init = Owner {
            host: me.host.clone(),
            pid: 1,
            start: process_start(1).unwrap(),
        };
        assert!(!me.is_stale(&lease(init, 0.0), now(), Duration::from_secs(1)));
    }

    #[test]
    fn dead_or_reused_pids_are_stale() {
        let me = Owner::current();
        let reused = Owner {
            host: me.host.clone(),
            pid: 1,
            start: 1 + process_start(1).unwrap(),
        };
        assert!(me.is_stale(&lease(reused, now()), now(), Duration::from_secs(3600)));
        let dead = Owner {
            host: me.host.clone(),
            pid: u32::MAX - 1,
            start: 5,
        };
        assert!(me.is_stale(&lease(dead, now()), now(), Duration::from_secs(3600)));
    }

    #[test]
    fn other_hosts_go_by_the_lease() {
        let me = Owner::current();
        let other = Owner {
            host: format!("{}-other", me.host),
            pid: me.pid,
            start: me.start,
        };
        let t = now();
        assert!(!me.is_stale(&lease(other.clone(), t - 10.0), t, Duration::from_secs(60)));
        assert!(me.is_stale(&lease(other, t - 100.0), t, Duration::from_secs(60)));
    }
}
