//! The estimate as text for reading, and as one JSON object.

use std::fmt::Write as _;

use super::Estimate;

/// Seconds as a short duration: `0.25 s`, `45.0 s`, `12.5 min`, `3.2 h`, `2.1 d`.
pub fn duration(seconds: f64) -> String {
    if seconds < 1.0 {
        format!("{seconds:.2} s")
    } else if seconds < 60.0 {
        format!("{seconds:.1} s")
    } else if seconds < 3600.0 {
        format!("{:.1} min", seconds / 60.0)
    } else if seconds < 86400.0 * 2.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.1} d", seconds / 86400.0)
    }
}

impl Estimate {
    /// The estimate for reading: basis, laws, cost per state point, totals.
    pub fn text(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "estimate for campaign {} (numerics revision {}): {} jobs to simulate, {} derived from mirror images (no cost)",
            self.campaign, self.campaign_revision, self.jobs, self.derived
        );
        for b in &self.basis {
            let _ = writeln!(o, "based on: {b}");
        }
        for g in &self.groups {
            let note = if g.note.is_empty() {
                String::new()
            } else {
                format!(" [{}]", g.note)
            };
            let _ = writeln!(
                o,
                "  {} {}: {} (revision {}) {}{note}",
                g.model.name(),
                g.flow.name(),
                g.source,
                g.revision,
                g.fit.describe()
            );
        }
        let _ = writeln!(o, "per job (model flow φ N strain: jobs × CPU each):");
        for p in &self.points {
            let _ = writeln!(
                o,
                "  {} {} φ={} N={} strain={}: {} × {} (×/÷ {:.2})",
                p.model.name(),
                p.flow.name(),
                p.phi,
                p.particles,
                p.strain,
                p.jobs,
                duration(p.cpu_seconds_per_job),
                p.factor
            );
        }
        let (lo, hi) = (
            self.cpu_seconds / self.factor,
            self.cpu_seconds * self.factor,
        );
        let _ = writeln!(
            o,
            "total: {:.2} CPU-hours (range {:.2} … {:.2} for ×/÷ {:.2}); wall {} on {} workers (range {} … {})",
            self.cpu_seconds / 3600.0,
            lo / 3600.0,
            hi / 3600.0,
            self.factor,
            duration(self.wall_seconds),
            self.workers,
            duration(self.wall_seconds / self.factor),
            duration(self.wall_seconds * self.factor)
        );
        o
    }

    /// One JSON object: totals, uncertainty, basis, laws and per-job figures.
    pub fn json(&self) -> serde_json::Value {
        let groups: Vec<serde_json::Value> = self
            .groups
            .iter()
            .map(|g| {
                serde_json::json!({
                    "model": g.model.name(), "flow": g.flow.name(), "source": g.source,
                    "numerics_revision": g.revision, "note": g.note, "runs": g.fit.runs,
                    "a": g.fit.a, "b_log_n": g.fit.b, "c_phi": g.fit.c,
                    "n_range": [g.fit.n_range.0, g.fit.n_range.1],
                    "phi_range": [g.fit.phi_range.0, g.fit.phi_range.1],
                    "uncertainty_factor": g.fit.factor,
                })
            })
            .collect();
        let points: Vec<serde_json::Value> = self
            .points
            .iter()
            .map(|p| {
                serde_json::json!({
                    "model": p.model.name(), "flow": p.flow.name(), "phi": p.phi,
                    "particles": p.particles, "strain": p.strain, "jobs": p.jobs,
                    "cpu_seconds_per_job": p.cpu_seconds_per_job, "uncertainty_factor": p.factor,
                })
            })
            .collect();
        serde_json::json!({
            "campaign": self.campaign,
            "numerics_revision": self.campaign_revision,
            "jobs": self.jobs,
            "derived": self.derived,
            "workers": self.workers,
            "cpu_seconds": self.cpu_seconds,
            "cpu_hours": self.cpu_seconds / 3600.0,
            "wall_seconds": self.wall_seconds,
            "uncertainty_factor": self.factor,
            "cpu_seconds_range": [self.cpu_seconds / self.factor, self.cpu_seconds * self.factor],
            "wall_seconds_range": [self.wall_seconds / self.factor, self.wall_seconds * self.factor],
            "basis": self.basis,
            "laws": groups,
            "per_job": points,
        })
    }
}
