//! Per-job results of one campaign, read through the runner's own `RunResult`: the
//! engagement statistics and contact fabric, the spring constants and contact bounds, and
//! the stored scenes (to re-run a state point for a snapshot).

use std::collections::BTreeMap;
use std::str::FromStr;

use oddflow_orchestrator::{JobResult, Store};
use oddflow_runner::{Flow, Model, RunResult, Scene};

use super::{Database, StiffnessRow};
use crate::error::ReportError;
use crate::variants::ContactStats;

impl Database {
    async fn job_results(&self, campaign: &str) -> Result<Vec<JobResult>, ReportError> {
        self.store
            .job_results(campaign)
            .await
            .map_err(|e| self.store_err(e))
    }

    fn parse_name<T: FromStr<Err = String>>(
        &self,
        text: &str,
        what: &str,
    ) -> Result<T, ReportError> {
        text.parse()
            .map_err(|e: String| self.corrupt(format!("{what}: {e}")))
    }

    /// A stored result, read by the runner's own `Deserialize` (fields added since the
    /// result was stored take their defaults there), and whether it has the contact fabric:
    /// a result stored before the fabric existed reads 0 for it, and is left out of the
    /// fabric's means.
    fn stored_result(&self, job: &JobResult, json: &str) -> Result<(RunResult, bool), ReportError> {
        let bad =
            |e: serde_json::Error| self.corrupt(format!("result_json of job {}: {e}", job.id));
        let value: serde_json::Value = serde_json::from_str(json).map_err(bad)?;
        let has_fabric = value.get("fabric_d").is_some_and(|v| !v.is_null());
        Ok((serde_json::from_value(value).map_err(bad)?, has_fabric))
    }

    /// Engagement statistics and contact fabric at +ṡ, means over seeds, per (variant,
    /// flow, model, φ) of every variant; a derived job takes its source's (the
    /// engagement statistics and F:D̂ are even under the symmetries, F:Ĝ takes the
    /// job's odd parity).
    pub async fn engagement(
        &self,
        campaign: &str,
    ) -> Result<BTreeMap<(String, Flow, Model, i64), ContactStats>, ReportError> {
        let mut out: BTreeMap<_, ContactStats> = BTreeMap::new();
        for j in self.job_results(campaign).await? {
            let Some(json) = j.result_json.as_deref().filter(|_| j.sign == 1) else {
                continue;
            };
            let model: Model = self.parse_name(&j.model, "model")?;
            let flow: Flow = self.parse_name(&j.flow, "flow")?;
            // the fabric's F:Ĝ is odd: a job filled from its mirror image takes the sign
            let parity = j.odd_parity as f64;
            let (r, has_fabric) = self.stored_result(&j, json)?;
            let Some(e) = &r.engagement else {
                continue;
            };
            let s = out
                .entry((j.variant.clone(), flow, model, (j.phi * 1e9).round() as i64))
                .or_default();
            s.n += 1;
            s.lifetime_strain += e.lifetime_strain;
            s.releases += e.releases_per_particle_strain;
            s.held_per_step += e.held_per_step;
            if has_fabric {
                s.n_fabric += 1;
                s.fabric_d += r.fabric_d;
                s.fabric_g += parity * r.fabric_g;
            }
        }
        for s in out.values_mut() {
            let n = f64::from(s.n.max(1));
            s.lifetime_strain /= n;
            s.releases /= n;
            s.held_per_step /= n;
            let nf = f64::from(s.n_fabric.max(1));
            s.fabric_d /= nf;
            s.fabric_g /= nf;
        }
        Ok(out)
    }

    /// Spring constants and contact bounds of the finished runs, per (flow, model, φ).
    pub async fn stiffness(&self, campaign: &str) -> Result<Vec<StiffnessRow>, ReportError> {
        let mut out: Vec<StiffnessRow> = Vec::new();
        for j in self.job_results(campaign).await? {
            if j.state != "done" || j.variant != self.variant {
                continue;
            }
            let Some(json) = j.result_json.as_deref() else {
                continue;
            };
            let (r, _) = self.stored_result(&j, json)?;
            let (kn, kt) = (r.kn, r.kt);
            let (overlap, stretch) = (r.max_overlap, r.max_stretch);
            let model: Model = self.parse_name(&j.model, "model")?;
            let flow: Flow = self.parse_name(&j.flow, "flow")?;
            match out
                .iter_mut()
                .find(|r| r.model == model && r.flow == flow && r.phi == j.phi)
            {
                Some(r) => {
                    r.kn = (r.kn.0.min(kn), r.kn.1.max(kn));
                    r.kt = (r.kt.0.min(kt), r.kt.1.max(kt));
                    r.max_overlap = r.max_overlap.max(overlap);
                    r.max_stretch = r.max_stretch.max(stretch);
                    r.runs += 1;
                }
                None => out.push(StiffnessRow {
                    model,
                    flow,
                    phi: j.phi,
                    kn: (kn, kn),
                    kt: (kt, kt),
                    max_overlap: overlap,
                    max_stretch: stretch,
                    runs: 1,
                }),
            }
        }
        out.sort_by(|a, b| {
            (a.flow, a.model)
                .cmp(&(b.flow, b.model))
                .then(a.phi.total_cmp(&b.phi))
        });
        Ok(out)
    }

    /// The stored scene of the campaign's job of `model` in `flow` at positive rate whose
    /// φ is closest to `phi` (lowest seed first), if the campaign has one.
    pub async fn scene_near(
        &self,
        campaign: &str,
        model: Model,
        flow: Flow,
        phi: f64,
    ) -> Result<Option<Scene>, ReportError> {
        let jobs = self.job_results(campaign).await?;
        let best = jobs
            .iter()
            .filter(|j| {
                j.variant == self.variant && j.model == model.name() && j.flow == flow.name()
            })
            .min_by(|a, b| {
                (a.phi - phi)
                    .abs()
                    .total_cmp(&(b.phi - phi).abs())
                    .then(b.sign.cmp(&a.sign))
                    .then(a.seed.cmp(&b.seed))
            });
        best.map(|j| {
            Scene::from_stored_json(&j.scene).map_err(|e| {
                self.corrupt(format!(
                    "stored scene of {model} {flow} is not a scene: {e}"
                ))
            })
        })
        .transpose()
    }
}

/// A finished job with its stored time series (jobs without one are left out).
#[derive(Clone, Debug)]
pub struct StoredRun {
    /// Job id.
    pub id: String,
    /// Model.
    pub model: Model,
    /// Seed.
    pub seed: i64,
    /// The job's variant label (friction beyond the model, sweep axes).
    pub variant: String,
    /// The job's scene.
    pub scene: Scene,
    /// The stored result.
    pub result: RunResult,
    /// The stored series.
    pub series: oddflow_runner::TimeSeries,
}

impl Database {
    /// The simulated, finished jobs of a campaign that have a stored time series, in the
    /// store's job order.
    pub async fn stored_runs(&self, campaign: &str) -> Result<Vec<StoredRun>, ReportError> {
        let mut out = Vec::new();
        for j in self.job_results(campaign).await? {
            let Some(json) = j.result_json.as_deref() else {
                continue;
            };
            if j.state != "done" {
                continue;
            }
            let Some((scene, _format, blob)) = self
                .store
                .series(&j.id)
                .await
                .map_err(|e| self.store_err(e))?
            else {
                continue;
            };
            let scene: Scene = serde_json::from_str(&scene)
                .map_err(|e| self.corrupt(format!("scene of job {}: {e}", j.id)))?;
            let series = oddflow_runner::TimeSeries::decode(&blob)
                .map_err(|e| self.corrupt(format!("series of job {}: {e}", j.id)))?;
            let (result, _) = self.stored_result(&j, json)?;
            out.push(StoredRun {
                id: j.id.clone(),
                model: self.parse_name(&j.model, "model")?,
                seed: j.seed,
                variant: j.variant.clone(),
                scene,
                result,
                series,
            });
        }
        Ok(out)
    }
}
