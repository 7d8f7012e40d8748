//! What a campaign will cost before it runs (`oddflow campaign FILE --estimate`): CPU
//! seconds per job and in total, and the wall time on a number of workers, from a cost
//! model ([`fit`]) fitted to the runs stored in a database, or to the bench's committed
//! figures (`docs/bench/cpu_per_strain.csv`) when the database has no usable runs.
//! Jobs derived from a mirror image cost nothing. Every figure says what it rests on.

mod fit;
mod render;
mod samples;

pub use fit::{CostFit, CostSample, UNMEASURED_FACTOR, fit};
pub use samples::{bench_samples, stored_samples};

use std::collections::BTreeMap;

use oddflow_runner::{Flow, Model};

use crate::campaign::Campaign;
use crate::job::Plan;

/// Runs read from a database for the cost model.
#[derive(Clone, Debug, Default)]
pub struct StoredRuns {
    /// The database, for messages (no password).
    pub location: String,
    /// Its finished runs that ran in one piece.
    pub samples: Vec<CostSample>,
}

/// Where one (model, flow) cost law comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupBasis {
    /// Model the law is used for.
    pub model: Model,
    /// Flow it is used for.
    pub flow: Flow,
    /// `"database"` or `"bench"`.
    pub source: &'static str,
    /// Numerics revision of the runs fitted.
    pub revision: u32,
    /// What was borrowed or assumed, if anything (empty: none).
    pub note: String,
    /// The fitted law.
    pub fit: CostFit,
}

/// The predicted cost of the jobs at one state point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointCost {
    /// Model.
    pub model: Model,
    /// Flow.
    pub flow: Flow,
    /// Areal fraction.
    pub phi: f64,
    /// Particles N.
    pub particles: usize,
    /// Strain of each job.
    pub strain: f64,
    /// Jobs simulated at this point (rate signs, seeds, friction variants).
    pub jobs: usize,
    /// Predicted CPU seconds of one job.
    pub cpu_seconds_per_job: f64,
    /// Its uncertainty factor (see [`CostFit::factor_at`]).
    pub factor: f64,
}

/// The estimate of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Campaign name.
    pub campaign: String,
    /// Numerics revision of the campaign's jobs.
    pub campaign_revision: u32,
    /// Jobs to simulate.
    pub jobs: usize,
    /// Jobs derived from mirror images (no cost).
    pub derived: usize,
    /// Workers (jobs at once) the wall time is for.
    pub workers: usize,
    /// Predicted CPU seconds in total.
    pub cpu_seconds: f64,
    /// Predicted wall seconds on `workers` (longest first onto the least loaded worker).
    pub wall_seconds: f64,
    /// Uncertainty factor of the totals: the largest of the jobs' (the error of a law is
    /// shared by all its jobs, so it does not average out).
    pub factor: f64,
    /// What the estimate rests on, in words (one line each).
    pub basis: Vec<String>,
    /// The cost laws used.
    pub groups: Vec<GroupBasis>,
    /// Cost per state point.
    pub points: Vec<PointCost>,
}

/// Estimates a campaign's cost on `workers` workers from `stored` runs (a database,
/// possibly empty) or, lacking those, the bench's figures. The error names a model
/// that neither covers.
pub fn estimate(
    campaign: &Campaign,
    stored: Option<&StoredRuns>,
    workers: usize,
) -> Result<Estimate, String> {
    if workers == 0 {
        return Err("workers = 0: allowed: 1 or more".into());
    }
    let revision = campaign
        .jobs()
        .first()
        .map_or(oddflow_runner::NUMERICS_REVISION, |j| {
            j.scene.numerics.latest_part_revision()
        });
    let bench = bench_samples();
    let mut basis = Vec::new();
    let db = choose_stored(stored, revision, &mut basis);
    let mut groups: BTreeMap<(Model, Flow), GroupBasis> = BTreeMap::new();
    let mut points: BTreeMap<(Model, Flow, u64, usize, u64), PointCost> = BTreeMap::new();
    let mut costs = Vec::new();
    let mut derived = 0;
    let mut factor: f64 = 1.0;
    for job in campaign.jobs() {
        if !matches!(job.plan, Plan::Run) {
            derived += 1;
            continue;
        }
        let s = &job.scene;
        let key = (s.model, s.flow);
        if !groups.contains_key(&key) {
            let g = law(s.model, s.flow, revision, &db, &bench, stored)?;
            groups.insert(key, g);
        }
        let g = &groups[&key];
        let cpu = g.fit.cpu_per_strain(s.particles, s.phi) * s.strain;
        let f = g.fit.factor_at(s.particles, s.phi);
        factor = factor.max(f);
        costs.push(cpu);
        let p = points
            .entry((
                s.model,
                s.flow,
                s.phi.to_bits(),
                s.particles,
                s.strain.to_bits(),
            ))
            .or_insert(PointCost {
                model: s.model,
                flow: s.flow,
                phi: s.phi,
                particles: s.particles,
                strain: s.strain,
                jobs: 0,
                cpu_seconds_per_job: cpu,
                factor: f,
            });
        p.jobs += 1;
    }
    Ok(Estimate {
        campaign: campaign.name.clone(),
        campaign_revision: revision,
        jobs: costs.len(),
        derived,
        workers,
        cpu_seconds: costs.iter().sum(),
        wall_seconds: makespan(&costs, workers),
        factor,
        basis,
        groups: groups.into_values().collect(),
        points: points.into_values().collect(),
    })
}

/// The stored runs the laws are fitted to: those of the campaign's numerics revision,
/// else those of the newest revision the database has (and `basis` says which), else
/// none (the bench's figures then).
fn choose_stored(
    stored: Option<&StoredRuns>,
    revision: u32,
    basis: &mut Vec<String>,
) -> Vec<CostSample> {
    let bench_file = "the bench's figures (docs/bench/cpu_per_strain.csv)";
    let Some(stored) = stored else {
        basis.push(format!("no database given: {bench_file}"));
        return Vec::new();
    };
    let usable: Vec<&CostSample> = stored
        .samples
        .iter()
        .filter(|s| s.cpu_per_strain > 0.0)
        .collect();
    if usable.is_empty() {
        basis.push(format!(
            "no usable runs in {}: falling back to {bench_file}",
            stored.location
        ));
        return Vec::new();
    }
    let used = if usable.iter().any(|s| s.revision == revision) {
        revision
    } else {
        let newest = usable.iter().map(|s| s.revision).max().unwrap_or(revision);
        basis.push(format!(
            "{} has no runs at numerics revision {revision} (the campaign's): fitted on its runs of revision {newest}",
            stored.location
        ));
        newest
    };
    let chosen: Vec<CostSample> = usable
        .into_iter()
        .filter(|s| s.revision == used)
        .cloned()
        .collect();
    basis.push(format!(
        "{} finished runs of numerics revision {used} in {} (each in one piece; wall seconds of one-thread jobs taken as CPU seconds)",
        chosen.len(),
        stored.location
    ));
    chosen
}

/// The cost law of (model, flow): fitted to the stored runs when they have it, else to
/// the bench's figures (the same flow, else the other flow, else the mirror ratchet).
fn law(
    model: Model,
    flow: Flow,
    revision: u32,
    db: &[CostSample],
    bench: &[CostSample],
    stored: Option<&StoredRuns>,
) -> Result<GroupBasis, String> {
    let slope = bench_slope(model, bench);
    let group = group_of(db, model, flow);
    if let Some(fit) = fit(&group.iter().collect::<Vec<_>>(), slope) {
        let note = if fit.b_fitted {
            String::new()
        } else {
            format!(
                "log N slope {slope:.2} from the bench ({})",
                slope_model(model).name()
            )
        };
        let revision = group[0].revision;
        return Ok(GroupBasis {
            model,
            flow,
            source: "database",
            revision,
            note,
            fit,
        });
    }
    if let Some(g) = bench_law(model, flow, revision, slope, bench, stored) {
        return Ok(g);
    }
    let covered: Vec<&str> = Model::EVERY
        .iter()
        .filter(|m| bench.iter().any(|s| s.model == **m))
        .map(|m| m.name())
        .collect();
    Err(format!(
        "model {}: no data for a cost estimate: no usable runs of it in {} and no bench figures (they cover {}); pass --db with a database that holds finished {} runs",
        model.name(),
        stored.map_or("the database (none given)".to_owned(), |s| s
            .location
            .clone()),
        covered.join(", "),
        model.name()
    ))
}

/// The bench's law for (model, flow): its figures for the same flow, else its mirror
/// ratchet's, else the other flow's, with what was borrowed said in the note.
fn bench_law(
    model: Model,
    flow: Flow,
    revision: u32,
    slope: f64,
    bench: &[CostSample],
    stored: Option<&StoredRuns>,
) -> Option<GroupBasis> {
    let other = match flow {
        Flow::Shear => Flow::Extension,
        Flow::Extension => Flow::Shear,
    };
    let candidates = [
        (model, flow, String::new()),
        (
            model.mirror(),
            flow,
            format!("taken from its mirror image {}", model.mirror().name()),
        ),
        (
            model,
            other,
            format!("{} cost taken from {}", flow.name(), other.name()),
        ),
    ];
    for (m, f, borrowed) in candidates {
        let all = group_of(bench, m, f);
        // the campaign's revision where the bench has it, else its newest
        let rev = if all.iter().any(|s| s.revision == revision) {
            revision
        } else {
            all.iter().map(|s| s.revision).max().unwrap_or(revision)
        };
        let chosen: Vec<&CostSample> = all.iter().filter(|s| s.revision == rev).collect();
        let Some(fit) = fit(&chosen, slope) else {
            continue;
        };
        let mut notes = vec!["bench figures".to_owned()];
        if stored.is_some_and(|s| !s.samples.is_empty()) {
            notes[0] = format!(
                "no stored runs of {} {}: bench figures",
                model.name(),
                flow.name()
            );
        }
        if !borrowed.is_empty() {
            notes.push(borrowed);
        }
        if rev != revision {
            notes.push(format!(
                "measured at numerics revision {rev}, not {revision}"
            ));
        }
        if !fit.b_fitted {
            notes.push(format!(
                "log N slope {slope:.2} from {}",
                slope_model(model).name()
            ));
        }
        if !fit.c_fitted {
            notes.push(format!(
                "φ dependence not measured (bench at φ = {})",
                fit.phi_range.0
            ));
        }
        return Some(GroupBasis {
            model,
            flow,
            source: "bench",
            revision: rev,
            note: notes.join("; "),
            fit,
        });
    }
    None
}

/// The samples of one (model, flow).
fn group_of(set: &[CostSample], m: Model, f: Flow) -> Vec<CostSample> {
    set.iter()
        .filter(|s| s.model == m && s.flow == f)
        .cloned()
        .collect()
}

/// The model whose bench N-scaling a law with a single N borrows: smooth for smooth
/// particles, gear for every frictional model.
fn slope_model(model: Model) -> Model {
    if model.frictional() {
        Model::Gear
    } else {
        Model::Smooth
    }
}

fn bench_slope(model: Model, bench: &[CostSample]) -> f64 {
    let m = slope_model(model);
    let group: Vec<&CostSample> = bench
        .iter()
        .filter(|s| s.model == m && s.flow == Flow::Shear)
        .collect();
    fit(&group, 1.4).map_or(1.4, |f| f.b)
}

/// Wall time of jobs of these costs on `workers` workers, each job onto the least
/// loaded worker, longest first.
fn makespan(costs: &[f64], workers: usize) -> f64 {
    let mut sorted = costs.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut load = vec![0.0_f64; workers.max(1)];
    for c in sorted {
        let i = (0..load.len())
            .min_by(|&a, &b| load[a].total_cmp(&load[b]))
            .unwrap_or(0);
        load[i] += c;
    }
    load.into_iter().fold(0.0, f64::max)
}

#[cfg(test)]
mod tests;
