//! Geometry of one pair: the minimum-image separation, gap and normal.

use crate::math::{Vec2, Vec2Ext};

/// Geometry of a pair (i, j). `normal` points from i to j; `gap` h = r − a_i − a_j
/// (negative when the particles overlap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairGeometry {
    /// Radius a_i.
    pub radius_i: f64,
    /// Radius a_j.
    pub radius_j: f64,
    /// Separation vector r_ij = x_j − x_i (minimum image).
    pub separation: Vec2,
    /// Centre distance r = |r_ij|.
    pub distance: f64,
    /// Unit vector n from i to j.
    pub normal: Vec2,
    /// Surface gap h = r − a_i − a_j.
    pub gap: f64,
}

impl PairGeometry {
    /// Builds the geometry from radii and the separation x_j − x_i.
    #[inline]
    pub fn new(radius_i: f64, radius_j: f64, separation: Vec2) -> Self {
        let distance = separation.norm();
        let normal = separation * (1.0 / distance);
        PairGeometry {
            radius_i,
            radius_j,
            separation,
            distance,
            normal,
            gap: distance - radius_i - radius_j,
        }
    }

    /// Reduced gap ĥ = 2h/(a_i + a_j).
    #[inline]
    pub fn reduced_gap(&self) -> f64 {
        2.0 * self.gap / (self.radius_i + self.radius_j)
    }

    /// Mean radius ā = (a_i + a_j)/2.
    #[inline]
    pub fn mean_radius(&self) -> f64 {
        0.5 * (self.radius_i + self.radius_j)
    }

    /// The same pair seen from j (i ↔ j).
    #[inline]
    pub fn swapped(&self) -> Self {
        PairGeometry::new(self.radius_j, self.radius_i, -self.separation)
    }

    /// t = e_z × n, the in-plane tangent.
    #[inline]
    pub fn tangent(&self) -> Vec2 {
        self.normal.rot90()
    }
}
