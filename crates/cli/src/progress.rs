//! How `oddflow run` shows its progress: a bar on a terminal, lines on stderr off one.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// Off a terminal (a batch job, a pipe), one line on stderr every [`ProgressLines::EVERY`]
/// of the run: strain, elapsed time, ETA and η over the last strain unit.
pub(crate) struct ProgressLines {
    on: bool,
    start: std::time::Instant,
    /// The next fraction of the run to report at.
    next: std::sync::Mutex<f64>,
}

impl ProgressLines {
    const EVERY: f64 = 0.05;

    pub(crate) fn new(on: bool) -> Self {
        ProgressLines {
            on,
            start: std::time::Instant::now(),
            next: std::sync::Mutex::new(Self::EVERY),
        }
    }

    pub(crate) fn report(&self, p: &oddflow_runner::Progress) {
        let done = if p.total > 0.0 {
            p.strain / p.total
        } else {
            1.0
        };
        let Ok(mut next) = self.next.lock() else {
            return;
        };
        if !self.on || done < *next {
            return;
        }
        while *next <= done {
            *next += Self::EVERY;
        }
        drop(next);
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if done > 0.0 {
            elapsed * (1.0 - done) / done
        } else {
            0.0
        };
        let viscosity = p.eta.map_or_else(|| "-".into(), |e| format!("{e:.4}"));
        eprintln!(
            "progress: strain {:.3}/{} ({:.0} %), elapsed {}, ETA {}, steps {}, eta (last strain) {viscosity}",
            p.strain,
            p.total,
            100.0 * done,
            clock(elapsed),
            clock(eta),
            p.steps,
        );
    }
}

/// Seconds as `1h02m03s`, `2m03s` or `3s`.
fn clock(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match (s / 3600, s % 3600 / 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, m, sec) => format!("{m}m{sec:02}s"),
        (h, m, sec) => format!("{h}h{m:02}m{sec:02}s"),
    }
}

/// The bar of a run on a terminal.
pub(crate) fn progress_bar() -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} strain {msg} [{bar:40}] {percent}% ({per_sec}, ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    })
}
