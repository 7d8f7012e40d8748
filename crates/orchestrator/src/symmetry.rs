//! Mirror symmetries of the state points (docs/physics.md §5.1) and the choice, for
//! `symmetry = "derive"`, of which jobs are simulated and which are filled from a mirror.
//!
//! - Shear, reflection x → −x: (model, ṡ) ↦ (mirror model, −ṡ); odd quantities (λ, λ/η, θ)
//!   change sign, even ones (η, p, Z, N1, Ψ1, stuck fraction) are equal.
//! - Extension, reflection y → −y: (model, ṡ) ↦ (mirror model, ṡ); odd quantities change sign.
//! - Extension, 90° rotation: (model, ṡ) ↦ (model, −ṡ); everything is equal.
//!
//! Of each set of equivalent state points the grid contains, one is simulated: the first in
//! the order smooth, gear, ratchet-cw, ratchet-ccw, and +ṡ before −ṡ. So ratchet-ccw comes
//! from ratchet-cw (at −ṡ in shear, at the same ṡ in extension) and achiral −ṡ from +ṡ.

use std::collections::HashMap;

use oddflow_runner::{Flow, Model};

use crate::job::{JobSpec, Plan, Transform};

/// The state points a symmetry maps (model, sign) onto, without the identity, rotation
/// listed before reflection∘rotation (both reach the same point for achiral models).
pub fn images(flow: Flow, model: Model, sign: i32) -> Vec<(Model, i32, Transform)> {
    let candidates = match flow {
        Flow::Shear => vec![(model.mirror(), -sign, Transform::Reflect)],
        Flow::Extension => vec![
            (model.mirror(), sign, Transform::Reflect),
            (model, -sign, Transform::Rotate),
            (model.mirror(), -sign, Transform::ReflectRotate),
        ],
    };
    let mut out: Vec<(Model, i32, Transform)> = Vec::new();
    for c in candidates {
        let is_identity = c.0 == model && c.1 == sign;
        if !is_identity && !out.iter().any(|o| o.0 == c.0 && o.1 == c.1) {
            out.push(c);
        }
    }
    out
}

/// Whether the job (flow, model, sign) of a `symmetry = "simulate"` grid starts from the
/// mirror image of its seed's configuration: when its reflection partner is in the grid
/// and ranks before it. The partner then follows the exact mirror image of its trajectory
/// (bit for bit, tests `mirror_image_runs_follow_each_other_in_*`), so the
/// mirror-consistency check of the pair is exact instead of statistical. Rotation partners
/// in extension stay independent runs.
pub fn starts_mirrored(
    flow: Flow,
    model: Model,
    sign: i32,
    models: &[Model],
    signs: &[i32],
) -> bool {
    let partner = match flow {
        Flow::Shear => (model.mirror(), -sign),
        Flow::Extension => (model.mirror(), sign),
    };
    partner != (model, sign)
        && models.contains(&partner.0)
        && signs.contains(&partner.1)
        && rank(partner.0, partner.1) < rank(model, sign)
}

/// Preference of a state point as the simulated member of its mirror set (lower first).
fn rank(model: Model, sign: i32) -> usize {
    let m = Model::ALL
        .iter()
        .position(|&x| x == model)
        .unwrap_or(Model::ALL.len());
    2 * m + usize::from(sign < 0)
}

/// Where a job sits in the grid: (flow, φ bits, rate sign, seed, friction variant); the
/// model is kept apart. A reflection keeps the variant (the rule and the friction
/// coefficients are the same for both chiralities).
type Point = (Flow, u64, i32, u64, String);

fn point(job: &JobSpec) -> (Point, Model) {
    let s = &job.scene;
    (
        (s.flow, s.phi.to_bits(), s.rate, s.seed, job.variant.clone()),
        s.model,
    )
}

/// Marks each job that a symmetry maps from another job of the same campaign as
/// [`Plan::Derive`]. Fails when a job and its mirror differ in other parameters
/// (e.g. a stiffness table that treats the two ratchets differently).
pub fn plan_derived(jobs: &mut [JobSpec]) -> Result<(), String> {
    let index: HashMap<(Point, Model), usize> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| (point(j), i))
        .collect();
    let mut plans = Vec::with_capacity(jobs.len());
    for job in jobs.iter() {
        let (p, model) = point(job);
        let best = images(job.scene.flow, model, job.scene.rate)
            .into_iter()
            .filter_map(|(m, s, t)| {
                let key = (p.0, p.1, s, p.3, p.4.clone());
                index.get(&(key, m)).map(|&i| (rank(m, s), i, t))
            })
            .min_by_key(|c| c.0);
        plans.push(match best {
            Some((r, i, t)) if r < rank(model, job.scene.rate) => {
                check_same_params(job, &jobs[i])?;
                Plan::Derive {
                    source: jobs[i].id.clone(),
                    transform: t,
                }
            }
            _ => Plan::Run,
        });
    }
    for (job, plan) in jobs.iter_mut().zip(plans) {
        job.plan = plan;
    }
    Ok(())
}

fn check_same_params(job: &JobSpec, source: &JobSpec) -> Result<(), String> {
    if job.params_hash == source.params_hash {
        return Ok(());
    }
    Err(format!(
        "symmetry = \"derive\": {} would be derived from its mirror {}, but their other \
         parameters differ (see [[stiffness]] models); give both the same parameters or use \
         symmetry = \"simulate\"",
        job.label(),
        source.label()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use oddflow_runner::Scene;

    fn jobs(flow: Flow) -> Vec<JobSpec> {
        let mut out = Vec::new();
        for model in Model::ALL {
            for rate in [1, -1] {
                out.push(
                    JobSpec::new("c", Scene::new(model, flow, 0.5, rate, 1, 20, 1.0)).unwrap(),
                );
            }
        }
        out
    }

    fn plan_of(jobs: &[JobSpec], model: Model, rate: i32) -> Option<(Model, i32, Transform)> {
        let job = jobs
            .iter()
            .find(|j| j.scene.model == model && j.scene.rate == rate)
            .unwrap();
        match &job.plan {
            Plan::Run => None,
            Plan::Derive { source, transform } => {
                let s = jobs.iter().find(|j| &j.id == source).unwrap();
                Some((s.scene.model, s.scene.rate, *transform))
            }
        }
    }

    #[test]
    fn shear_runs_four_and_derives_four() {
        let mut js = jobs(Flow::Shear);
        plan_derived(&mut js).unwrap();
        use Model::*;
        assert_eq!(plan_of(&js, Smooth, 1), None);
        assert_eq!(plan_of(&js, Gear, 1), None);
        assert_eq!(plan_of(&js, RatchetCw, 1), None);
        assert_eq!(plan_of(&js, RatchetCw, -1), None);
        assert_eq!(
            plan_of(&js, Smooth, -1),
            Some((Smooth, 1, Transform::Reflect))
        );
        assert_eq!(plan_of(&js, Gear, -1), Some((Gear, 1, Transform::Reflect)));
        assert_eq!(
            plan_of(&js, RatchetCcw, 1),
            Some((RatchetCw, -1, Transform::Reflect))
        );
        assert_eq!(
            plan_of(&js, RatchetCcw, -1),
            Some((RatchetCw, 1, Transform::Reflect))
        );
    }

    #[test]
    fn extension_runs_three_and_derives_five() {
        let mut js = jobs(Flow::Extension);
        plan_derived(&mut js).unwrap();
        use Model::*;
        for m in [Smooth, Gear, RatchetCw] {
            assert_eq!(plan_of(&js, m, 1), None);
            assert_eq!(plan_of(&js, m, -1), Some((m, 1, Transform::Rotate)));
        }
        assert_eq!(
            plan_of(&js, RatchetCcw, 1),
            Some((RatchetCw, 1, Transform::Reflect))
        );
        assert_eq!(
            plan_of(&js, RatchetCcw, -1),
            Some((RatchetCw, 1, Transform::ReflectRotate))
        );
    }

    #[test]
    fn positive_rates_only_derive_ccw_in_extension_but_not_in_shear() {
        let mut shear: Vec<_> = jobs(Flow::Shear)
            .into_iter()
            .filter(|j| j.scene.rate == 1)
            .collect();
        plan_derived(&mut shear).unwrap();
        assert!(shear.iter().all(|j| j.plan == Plan::Run));
        let mut ext: Vec<_> = jobs(Flow::Extension)
            .into_iter()
            .filter(|j| j.scene.rate == 1)
            .collect();
        plan_derived(&mut ext).unwrap();
        assert_eq!(ext.iter().filter(|j| j.plan != Plan::Run).count(), 1);
    }

    #[test]
    fn mismatched_mirror_parameters_are_an_error() {
        let mut js = jobs(Flow::Shear);
        for j in js.iter_mut().filter(|j| j.scene.model == Model::RatchetCcw) {
            let mut s = j.scene.clone();
            s.numerics.kn = Some(123.0);
            *j = JobSpec::new("c", s).unwrap();
        }
        let err = plan_derived(&mut js).unwrap_err();
        assert!(err.contains("ratchet-ccw"), "{err}");
    }
}
