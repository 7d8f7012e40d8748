//! A job: one scene of one campaign, its stable id and key hash, and whether it is run or
//! derived from its mirror image.

use oddflow_runner::Scene;
use serde::Serialize;

use crate::hash::{canonical_json, fnv1a64, hex};

/// What to do with a job.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Plan {
    /// Simulate it.
    Run,
    /// Do not run it: its values follow from the result of `source` by a symmetry.
    Derive {
        /// Id of the job whose result is mapped.
        source: String,
        /// The symmetry that maps the source onto this job.
        transform: Transform,
    },
}

/// A symmetry that maps one state point onto another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transform {
    /// Reflection: x → −x in shear (with ṡ → −ṡ), y → −y in extension.
    Reflect,
    /// 90° rotation in extension (ṡ → −ṡ).
    Rotate,
    /// Reflection followed by the 90° rotation (extension).
    ReflectRotate,
}

impl Transform {
    /// Name as stored in the database.
    pub fn name(self) -> &'static str {
        match self {
            Transform::Reflect => "reflect",
            Transform::Rotate => "rotate",
            Transform::ReflectRotate => "reflect-rotate",
        }
    }

    /// Factor on the odd quantities (λ, λ/η, θ): −1 when a reflection is involved.
    pub fn odd_parity(self) -> i32 {
        match self {
            Transform::Rotate => 1,
            Transform::Reflect | Transform::ReflectRotate => -1,
        }
    }
}

/// One job of a campaign.
#[derive(Clone, Debug)]
pub struct JobSpec {
    /// 16 hex digits: FNV-1a 64 of the canonical JSON `{"campaign": .., "scene": ..}`.
    pub id: String,
    /// Campaign name.
    pub campaign: String,
    /// The scene the runner gets.
    pub scene: Scene,
    /// FNV-1a 64 of the scene without model, flow, phi, rate and seed (the key columns).
    pub params_hash: String,
    /// Canonical JSON of `scene`, as stored.
    pub scene_json: String,
    /// Run or derive.
    pub plan: Plan,
    /// The variant label the views group by: the scene's friction variant
    /// ([`Scene::variant`]) and the campaign's sweep point, if any.
    pub variant: String,
}

#[derive(Serialize)]
struct IdInput<'a> {
    campaign: &'a str,
    scene: &'a Scene,
}

impl JobSpec {
    /// A job to run, with its id and key hash computed from the canonical JSON.
    pub fn new(campaign: &str, scene: Scene) -> Result<JobSpec, serde_json::Error> {
        let id = hex(fnv1a64(
            canonical_json(&IdInput {
                campaign,
                scene: &scene,
            })?
            .as_bytes(),
        ));
        let params_hash = params_hash(&scene)?;
        let scene_json = canonical_json(&scene)?;
        Ok(JobSpec {
            id,
            campaign: campaign.to_owned(),
            params_hash,
            scene_json,
            plan: Plan::Run,
            variant: scene.variant(),
            scene,
        })
    }

    /// The job with the sweep point `label` added to its variant label.
    pub fn with_sweep(mut self, label: &str) -> JobSpec {
        if !label.is_empty() {
            self.variant = match self.variant.as_str() {
                "" => label.to_owned(),
                v => format!("{v} {label}"),
            };
        }
        self
    }

    /// Short human label: `gear shear phi=0.7 rate=+1 seed=2`.
    pub fn label(&self) -> String {
        label(&self.scene)
    }
}

/// Short human label of a scene's key fields.
pub fn label(scene: &Scene) -> String {
    format!(
        "{} {} phi={} rate={:+} seed={}",
        scene.model, scene.flow, scene.phi, scene.rate, scene.seed
    )
}

/// Hash of every scene parameter except the key fields (model, flow, phi, rate, seed).
fn params_hash(scene: &Scene) -> Result<String, serde_json::Error> {
    let mut value = serde_json::to_value(scene)?;
    if let Some(map) = value.as_object_mut() {
        for key in ["model", "flow", "phi", "rate", "seed"] {
            map.remove(key);
        }
    }
    Ok(hex(fnv1a64(serde_json::to_string(&value)?.as_bytes())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use oddflow_runner::{Flow, Model};

    fn scene() -> Scene {
        Scene::new(Model::Gear, Flow::Shear, 0.5, 1, 7, 50, 2.0)
    }

    #[test]
    fn id_is_stable_and_depends_on_campaign_and_scene() {
        let a = JobSpec::new("c", scene()).unwrap();
        assert_eq!(a.id, JobSpec::new("c", scene()).unwrap().id);
        assert_ne!(a.id, JobSpec::new("d", scene()).unwrap().id);
        let mut s = scene();
        s.strain = 3.0;
        assert_ne!(a.id, JobSpec::new("c", s).unwrap().id);
        assert_eq!(a.id.len(), 16);
    }

    #[test]
    fn params_hash_ignores_key_fields_only() {
        let a = JobSpec::new("c", scene()).unwrap();
        let mut s = scene();
        s.seed = 8;
        s.phi = 0.6;
        s.model = Model::Smooth;
        assert_eq!(
            a.params_hash,
            JobSpec::new("c", s.clone()).unwrap().params_hash
        );
        s.numerics.d_max = 1e-3;
        assert_ne!(a.params_hash, JobSpec::new("c", s).unwrap().params_hash);
    }
}
