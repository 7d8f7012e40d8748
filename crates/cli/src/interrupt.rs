//! Ctrl-C and SIGTERM (Slurm's time limit, `scancel`) for the commands that simulate:
//! the first signal sets a stop flag that the runs look at between steps (they write a
//! checkpoint and stop), a second one quits at once. The signal received gives the exit
//! code of an interrupted command: 128 + its number (130 for SIGINT, 143 for SIGTERM).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use tokio::signal::unix::{Signal, SignalKind, signal};

/// SIGINT's number.
const SIGINT: i32 = 2;
/// SIGTERM's number.
const SIGTERM: i32 = 15;

/// What the handler prints on the first and on a second signal.
pub(crate) struct Messages {
    pub(crate) first: &'static str,
    pub(crate) second: &'static str,
}

/// The signal that stopped a command (0 before any).
#[derive(Clone, Default)]
pub(crate) struct Received(Arc<AtomicI32>);

impl Received {
    /// The signal's name and the exit code that reports it (128 + its number), once one
    /// has arrived.
    pub(crate) fn exit(&self) -> Option<(&'static str, u8)> {
        match self.0.load(Ordering::Relaxed) {
            SIGINT => Some(("SIGINT", 128 + SIGINT as u8)),
            SIGTERM => Some(("SIGTERM", 128 + SIGTERM as u8)),
            _ => None,
        }
    }
}

/// Installs the handler (inside a tokio runtime): the signals are registered before this
/// returns, so that none sent afterwards takes the default action and kills the process.
pub(crate) fn spawn_interrupt_handler(stop: Arc<AtomicBool>, say: Messages) -> Received {
    let received = Received::default();
    let mut int = signal(SignalKind::interrupt()).ok();
    let mut term = signal(SignalKind::terminate()).ok();
    let seen = received.0.clone();
    tokio::spawn(async move {
        let Some(first) = next(&mut int, &mut term).await else {
            return;
        };
        seen.store(first, Ordering::Relaxed);
        eprintln!("{}", say.first);
        stop.store(true, Ordering::Relaxed);
        if let Some(second) = next(&mut int, &mut term).await {
            eprintln!("{}", say.second);
            std::process::exit(128 + second);
        }
    });
    received
}

/// The number of the next SIGINT or SIGTERM (`None` once neither can arrive).
async fn next(int: &mut Option<Signal>, term: &mut Option<Signal>) -> Option<i32> {
    tokio::select! {
        Some(()) = recv(int) => Some(SIGINT),
        Some(()) = recv(term) => Some(SIGTERM),
        else => None,
    }
}

async fn recv(s: &mut Option<Signal>) -> Option<()> {
    match s {
        Some(s) => s.recv().await,
        None => None,
    }
}

/// An interrupted command's end: the message to print and the exit code.
#[derive(Debug)]
pub(crate) struct Stopped {
    pub(crate) code: u8,
    pub(crate) message: String,
}

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Stopped {}
