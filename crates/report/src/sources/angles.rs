//! Contacts by their angle to the flow (docs/physics.md §4.2) for the sources page: per
//! φ, the contact density, the engaged fraction and the mean normal and tangential force
//! against the angle of the contact normal, ratchets against smooth and gear-like
//! particles, in shear at rate +1, means over seeds.
//!
//! Ratchet II at +1 is, in a campaign that derives it, the mirror image of ratchet I at
//! −1: the reflection x → −x maps bin k to bin 35 − k and reverses F·t, and leaves the
//! density, the engaged fraction and F·n as they are (§4.2; tested bit for bit on
//! mirrored runs). A simulated ratchet II at +1 is taken as it is.

use std::collections::BTreeMap;

use oddflow_runner::{ANGLE_BINS, ContactsByAngle, Flow, Model};

use crate::db::StoredRun;
use crate::plot::{Figure, Panel, Point, Series};
use crate::steady::mean_se;

/// The bins of `c` as the run's mirror image sees them.
pub fn mirrored(c: &ContactsByAngle) -> ContactsByAngle {
    let rev = |v: &[f64], s: f64| v.iter().rev().map(|x| s * x).collect::<Vec<f64>>();
    ContactsByAngle {
        from_strain: c.from_strain,
        samples: c.samples,
        density: rev(&c.density, 1.0),
        engaged_fraction: rev(&c.engaged_fraction, 1.0),
        normal_force: rev(&c.normal_force, 1.0),
        tangential_force: rev(&c.tangential_force, -1.0),
    }
}

/// The shear runs at +1 by (φ × 1000, model), ratchet II from ratchet I's mirror images
/// at −1 when the campaign has no ratchet II of its own; steady runs only.
pub fn by_model(runs: &[StoredRun]) -> BTreeMap<(i64, Model), Vec<ContactsByAngle>> {
    let mut out: BTreeMap<(i64, Model), Vec<ContactsByAngle>> = BTreeMap::new();
    let steady = |r: &&StoredRun| {
        r.scene.flow == Flow::Shear
            && r.variant.is_empty()
            && r.result.steady_state.as_ref().is_none_or(|s| s.steady)
    };
    let own_ii = runs
        .iter()
        .filter(steady)
        .any(|r| r.model == Model::RatchetCcw && r.scene.rate > 0);
    for r in runs.iter().filter(steady) {
        let Some(c) = &r.result.contacts_by_angle else {
            continue;
        };
        let phi = (r.scene.phi * 1000.0).round() as i64;
        match (r.model, r.scene.rate > 0) {
            (m, true) => out.entry((phi, m)).or_default().push(c.clone()),
            (Model::RatchetCw, false) if !own_ii => out
                .entry((phi, Model::RatchetCcw))
                .or_default()
                .push(mirrored(c)),
            _ => {}
        }
    }
    out
}

/// The four quantities drawn, with their axis labels.
const QUANTITIES: [(&str, &str); 4] = [
    ("contact density", "contacts per particle per radian"),
    ("engaged fraction", "fraction of the bin's contacts"),
    ("normal force F·n", "6πη0a²|ṡ| (negative: repulsive)"),
    ("tangential force F·t", "6πη0a²|ṡ|"),
];

fn values(c: &ContactsByAngle, q: usize) -> &[f64] {
    match q {
        0 => &c.density,
        1 => &c.engaged_fraction,
        2 => &c.normal_force,
        _ => &c.tangential_force,
    }
}

/// One figure per φ of `phis` (× 1000) that has runs.
pub fn figures(runs: &[StoredRun], phis: &[i64]) -> Vec<Figure> {
    let grouped = by_model(runs);
    let models = [
        Model::Smooth,
        Model::Gear,
        Model::RatchetCw,
        Model::RatchetCcw,
    ];
    let width = 180.0 / ANGLE_BINS as f64;
    phis.iter()
        .filter(|phi| models.iter().any(|m| grouped.contains_key(&(**phi, *m))))
        .map(|&phi| {
            let panel = |q: usize| Panel {
                title: QUANTITIES[q].0.into(),
                x_label: "angle of the contact normal to the flow (degrees)".into(),
                y_label: QUANTITIES[q].1.into(),
                log_x: false,
                log_y: false,
                series: models
                    .iter()
                    .filter_map(|m| {
                        let runs = grouped.get(&(phi, *m))?;
                        let points = (0..ANGLE_BINS)
                            .map(|k| {
                                let v: Vec<f64> = runs.iter().map(|c| values(c, q)[k]).collect();
                                let (mean, se) = mean_se(&v);
                                Point {
                                    x: (k as f64 + 0.5) * width,
                                    y: mean,
                                    se,
                                }
                            })
                            .collect();
                        Some(Series {
                            label: format!(
                                "{} ({} seeds)",
                                crate::data::model_label(*m),
                                runs.len()
                            ),
                            style: crate::model_style(*m),
                            points,
                        })
                    })
                    .collect(),
            };
            let phi_text = (phi as f64 / 1000.0).to_string();
            Figure {
                name: format!("angles_phi{phi}"),
                title: format!("Contacts by angle, shear, φ = {phi_text}"),
                caption: format!(
                    "Shear at rate +1, φ = {phi_text}: per bin of 5° of the contact normal's \
                     angle θ to the flow direction (0 … 180°), the contacts per particle per \
                     radian (Σ density × π/36 = Z/2), the engaged fraction, and the mean \
                     normal and tangential spring forces, over each run's steady window; means \
                     over seeds with one standard error. Ratchet II is ratchet I's mirror image \
                     at the reversed rate where the campaign derives it."
                ),
                panels: (0..4).map(panel).collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mirror_reverses_the_bins_and_the_tangential_force_only() {
        let n = ANGLE_BINS;
        let ramp = |s: f64| (0..n).map(|k| s * k as f64).collect::<Vec<f64>>();
        let c = ContactsByAngle {
            from_strain: 2.0,
            samples: 10,
            density: ramp(1.0),
            engaged_fraction: ramp(0.01),
            normal_force: ramp(-2.0),
            tangential_force: ramp(3.0),
        };
        let m = mirrored(&c);
        for k in 0..n {
            assert_eq!(m.density[k], c.density[n - 1 - k]);
            assert_eq!(m.engaged_fraction[k], c.engaged_fraction[n - 1 - k]);
            assert_eq!(m.normal_force[k], c.normal_force[n - 1 - k]);
            assert_eq!(m.tangential_force[k], -c.tangential_force[n - 1 - k]);
        }
        assert_eq!(mirrored(&m).tangential_force, c.tangential_force);
    }
}
