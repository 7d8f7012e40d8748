//! Contacts resolved by the angle of their normal (docs/physics.md §4.2): at every stress
//! sample each contact is filed in one of [`ANGLE_BINS`] bins over the half circle, and
//! the bins are summed in blocks of one strain unit, so that the production window, known
//! only when the run ends, can be summed from whole blocks.
//!
//! A normal n and −n are the same contact; n is folded into the upper half plane and its
//! angle θ = atan2(n_y, n_x) ∈ [0, π) to the x axis picks the bin. The fold and the bin
//! are taken so that a reflection maps bin k onto bin 35 − k exactly: the angle is taken
//! from |n_x|, and the side of the y axis chooses the half.

use oddflow_geometry::{PairGeometry, Vec2};
use serde::{Deserialize, Serialize};

/// Bins over the half circle (5° each).
pub const ANGLE_BINS: usize = 36;

/// Strain covered by one block.
const BLOCK: f64 = 1.0;

/// The bin of a contact normal `n`.
pub(crate) fn bin_of(n: Vec2) -> usize {
    // fold into the upper half plane: n and −n are one contact
    let n = if n.y < 0.0 || (n.y == 0.0 && n.x < 0.0) {
        -n
    } else {
        n
    };
    let half = ANGLE_BINS / 2;
    let width = std::f64::consts::FRAC_PI_2 / half as f64;
    // angle from the nearer end of the x axis, in [0, π/2]
    let k = ((n.y.atan2(n.x.abs()) / width) as usize).min(half - 1);
    // by the sign bit, so that x → −x moves an exactly vertical normal too
    if n.x.is_sign_positive() {
        k
    } else {
        ANGLE_BINS - 1 - k
    }
}

/// Sums over the contacts of one sample, or of a block of samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct AngleSums {
    /// Samples summed.
    pub(crate) samples: u64,
    /// Contacts per bin.
    pub(crate) count: Vec<f64>,
    /// Engaged (stuck) contacts per bin.
    pub(crate) stuck: Vec<f64>,
    /// Sum of the normal spring force F·n per bin (negative: repulsive, as in §3.2.1).
    pub(crate) normal: Vec<f64>,
    /// Sum of the tangential force F·t per bin.
    pub(crate) tangential: Vec<f64>,
}

impl Default for AngleSums {
    fn default() -> Self {
        AngleSums {
            samples: 0,
            count: vec![0.0; ANGLE_BINS],
            stuck: vec![0.0; ANGLE_BINS],
            normal: vec![0.0; ANGLE_BINS],
            tangential: vec![0.0; ANGLE_BINS],
        }
    }
}

impl AngleSums {
    /// Files one contact of geometry `g` and spring force `force` on i (its tangential
    /// part only when the law has `tangential` forces).
    #[inline]
    pub(crate) fn add_contact(
        &mut self,
        g: &PairGeometry,
        force: Vec2,
        stuck: bool,
        tangential: bool,
    ) {
        let k = bin_of(g.normal);
        self.count[k] += 1.0;
        self.stuck[k] += f64::from(u8::from(stuck));
        self.normal[k] += force.dot(&g.normal);
        if tangential {
            self.tangential[k] += force.dot(&g.tangent());
        }
    }

    fn add(&mut self, o: &AngleSums) {
        self.samples += o.samples;
        for k in 0..ANGLE_BINS {
            self.count[k] += o.count[k];
            self.stuck[k] += o.stuck[k];
            self.normal[k] += o.normal[k];
            self.tangential[k] += o.tangential[k];
        }
    }
}

/// The blocks of a run so far (saved in checkpoints).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct AngleBlocks {
    /// Block k sums the samples at strains in [k, k + 1).
    pub(crate) blocks: Vec<AngleSums>,
}

impl AngleBlocks {
    /// Adds the sums of one sample taken at `strain`.
    pub(crate) fn record(&mut self, strain: f64, one: &AngleSums) {
        let k = (strain / BLOCK + 1e-9).floor().max(0.0) as usize;
        if self.blocks.len() <= k {
            self.blocks.resize_with(k + 1, AngleSums::default);
        }
        self.blocks[k].add(one);
        self.blocks[k].samples += 1;
    }

    /// The window's distribution from the first whole block at or after `from` (the last
    /// block when none starts there) for `particles` particles; `None` without samples.
    pub(crate) fn summary(&self, from: f64, particles: usize) -> Option<ContactsByAngle> {
        let first = ((from / BLOCK) - 1e-9).ceil().max(0.0) as usize;
        let first = first.min(self.blocks.len().checked_sub(1)?);
        let mut sum = AngleSums::default();
        for b in &self.blocks[first..] {
            sum.add(b);
        }
        if sum.samples == 0 {
            return None;
        }
        let width = std::f64::consts::PI / ANGLE_BINS as f64;
        let per = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter()
                .zip(b)
                .map(|(x, n)| if *n > 0.0 { x / n } else { 0.0 })
                .collect()
        };
        let norm = sum.samples as f64 * particles as f64 * width;
        Some(ContactsByAngle {
            from_strain: first as f64 * BLOCK,
            samples: sum.samples,
            density: sum.count.iter().map(|c| c / norm).collect(),
            engaged_fraction: per(&sum.stuck, &sum.count),
            normal_force: per(&sum.normal, &sum.count),
            tangential_force: per(&sum.tangential, &sum.count),
        })
    }
}

/// Contacts by the angle θ ∈ [0, π) of their normal to the x axis, over the production
/// window (`contacts_by_angle` in the summary): bin k covers [k, k + 1) × 5°.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactsByAngle {
    /// Strain of the first sample summed (a whole strain at or after the window's start).
    pub from_strain: f64,
    /// Samples summed.
    pub samples: u64,
    /// Contacts per particle per radian of θ: Σ_k density_k × (π/36) = Z/2.
    pub density: Vec<f64>,
    /// Fraction of the bin's contacts that are engaged (stuck).
    pub engaged_fraction: Vec<f64>,
    /// Mean normal spring force F·n of the bin's contacts (negative: repulsive).
    pub normal_force: Vec<f64>,
    /// Mean tangential force F·t of the bin's contacts.
    pub tangential_force: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_normal_and_its_opposite_share_a_bin_and_reflections_reverse_the_bins() {
        let mut rng = oddflow_geometry::SplitMix64::new(5);
        for _ in 0..10_000 {
            let a = rng.uniform() * 2.0 * std::f64::consts::PI;
            let n = Vec2::new(a.cos(), a.sin());
            let k = bin_of(n);
            assert!(k < ANGLE_BINS);
            assert_eq!(k, bin_of(-n), "{n:?}");
            assert_eq!(bin_of(Vec2::new(-n.x, n.y)), ANGLE_BINS - 1 - k, "{n:?}");
            assert_eq!(bin_of(Vec2::new(n.x, -n.y)), ANGLE_BINS - 1 - k, "{n:?}");
            // the bin holds the normal's angle to the x axis
            let theta = n.y.atan2(n.x).rem_euclid(std::f64::consts::PI);
            let centre = (k as f64 + 0.5) * std::f64::consts::PI / ANGLE_BINS as f64;
            assert!((theta - centre).abs() <= 0.5 * std::f64::consts::PI / 36.0 + 1e-12);
        }
        assert_eq!(bin_of(Vec2::new(1.0, 0.0)), 0);
        assert_eq!(bin_of(Vec2::new(-1.0, 0.0)), 0);
        assert_eq!(bin_of(Vec2::new(0.0, 1.0)), 17);
    }
}
