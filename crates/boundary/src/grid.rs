//! O(N) neighbour search in a deforming periodic cell.
//!
//! Particles are binned by their fractional coordinates s = H⁻¹x in the current basis,
//! n_k bins along each lattice direction with n_k = ⌊height_k / range⌋, where height_k is
//! the distance between the lattice lines parallel to the other basis vector. A pair
//! closer than `range` then differs by at most 1/n_k in s_k, so the 3×3 neighbouring bins
//! hold every partner, whatever the skew of the cell. Cells with fewer than 3 bins along a
//! direction fall back to an all-pairs search over images.

use oddflow_geometry::Mat2Ext;
use oddflow_geometry::{Mat2, Vec2};

/// One pair (i < j) and the lattice image of j that interacts with i:
/// r_ij = x_j + H·shift − x_i.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct PairImage {
    /// Index of the first particle.
    pub i: u32,
    /// Index of the second particle (j > i).
    pub j: u32,
    /// Integer lattice shift of j's image, in the basis the search used.
    pub shift: [i32; 2],
}

/// Reusable buffers of the neighbour search (no allocation once warmed up).
#[derive(Clone, Debug, Default)]
pub struct NeighbourGrid {
    bin_of: Vec<u32>,
    start: Vec<u32>,
    fill: Vec<u32>,
    items: Vec<u32>,
}

/// Heights of the cell: distance between lattice lines along each basis direction.
pub(crate) fn heights(h: Mat2) -> (f64, f64) {
    let area = h.det().abs();
    (area / h.col1().norm(), area / h.col0().norm())
}

impl NeighbourGrid {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Collects every pair whose centres are closer than `range(a_i, a_j)` into `out`,
    /// sorted by (i, j). Positions must lie in the primary cell of `h` (as [`crate::wrap`] leaves them); `max_range` bounds
    /// `range` from above. Each pair appears once, with the image that interacts (the cell
    /// is assumed large enough for that image to be unique).
    pub fn pairs(
        &mut self,
        h: Mat2,
        positions: &[Vec2],
        radii: &[f64],
        max_range: f64,
        range: impl Fn(f64, f64) -> f64,
        out: &mut Vec<PairImage>,
    ) {
        out.clear();
        let (h1, h2) = heights(h);
        let n1 = (h1 / max_range).floor() as i64;
        let n2 = (h2 / max_range).floor() as i64;
        if n1 < 3 || n2 < 3 {
            all_pairs(h, positions, radii, &range, out);
        } else {
            self.binned(h, positions, radii, (n1, n2), &range, out);
        }
        out.sort_unstable();
    }

    fn binned(
        &mut self,
        h: Mat2,
        positions: &[Vec2],
        radii: &[f64],
        (n1, n2): (i64, i64),
        range: &impl Fn(f64, f64) -> f64,
        out: &mut Vec<PairImage>,
    ) {
        let hinv = h.inv();
        let nbins = (n1 * n2) as usize;
        let bin_coords = |x: Vec2| {
            let s = hinv.mul_vec(x);
            let b1 = (((s.x + 0.5) * n1 as f64).floor() as i64).clamp(0, n1 - 1);
            let b2 = (((s.y + 0.5) * n2 as f64).floor() as i64).clamp(0, n2 - 1);
            (b1, b2)
        };
        self.bin_of.clear();
        self.start.clear();
        self.start.resize(nbins + 1, 0);
        for &x in positions {
            let (b1, b2) = bin_coords(x);
            let b = (b1 * n2 + b2) as u32;
            self.bin_of.push(b);
            self.start[b as usize + 1] += 1;
        }
        for b in 0..nbins {
            self.start[b + 1] += self.start[b];
        }
        self.items.clear();
        self.items.resize(positions.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start);
        for (p, &b) in self.bin_of.iter().enumerate() {
            self.items[self.fill[b as usize] as usize] = p as u32;
            self.fill[b as usize] += 1;
        }
        for (i, &xi) in positions.iter().enumerate() {
            let b = self.bin_of[i] as i64;
            let (b1, b2) = (b / n2, b % n2);
            for d1 in -1..=1 {
                let (c1, w1) = wrap_bin(b1 + d1, n1);
                for d2 in -1..=1 {
                    let (c2, w2) = wrap_bin(b2 + d2, n2);
                    let c = (c1 * n2 + c2) as usize;
                    let offset = h.mul_vec(Vec2::new(w1 as f64, w2 as f64));
                    for &j in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                        let j = j as usize;
                        if j <= i {
                            continue;
                        }
                        let r = positions[j] + offset - xi;
                        let rc = range(radii[i], radii[j]);
                        if r.norm_squared() < rc * rc {
                            out.push(PairImage {
                                i: i as u32,
                                j: j as u32,
                                shift: [w1 as i32, w2 as i32],
                            });
                        }
                    }
                }
            }
        }
    }
}

#[inline]
fn wrap_bin(c: i64, n: i64) -> (i64, i64) {
    if c < 0 {
        (c + n, -1)
    } else if c >= n {
        (c - n, 1)
    } else {
        (c, 0)
    }
}

fn all_pairs(
    h: Mat2,
    positions: &[Vec2],
    radii: &[f64],
    range: &impl Fn(f64, f64) -> f64,
    out: &mut Vec<PairImage>,
) {
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let rc = range(radii[i], radii[j]);
            let mut best: Option<(f64, [i32; 2])> = None;
            for k1 in -2..=2 {
                for k2 in -2..=2 {
                    let r =
                        positions[j] + h.mul_vec(Vec2::new(k1 as f64, k2 as f64)) - positions[i];
                    let d2 = r.norm_squared();
                    if d2 < rc * rc && best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, [k1, k2]));
                    }
                }
            }
            if let Some((_, shift)) = best {
                out.push(PairImage {
                    i: i as u32,
                    j: j as u32,
                    shift,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Boundary, KraynikReinelt, LeesEdwards, wrap};
    use oddflow_geometry::SplitMix64;

    fn check_against_all_pairs<B: Boundary>(mut cell: B, l: f64, seed: u64) {
        let mut rng = SplitMix64::new(seed);
        let n = 400;
        let mut x: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(l * rng.uniform(), l * rng.uniform()))
            .collect();
        let radii: Vec<f64> = (0..n).map(|k| if k % 3 == 0 { 1.4 } else { 1.0 }).collect();
        let range = |a: f64, b: f64| 1.25 * (a + b) + 0.4;
        let mut grid = NeighbourGrid::new();
        let (mut fast, mut slow) = (Vec::new(), Vec::new());
        for step in 0..60 {
            cell.advance(0.05);
            let h = cell.basis();
            let hinv = h.inv();
            for p in x.iter_mut() {
                *p = wrap(h, hinv, *p);
            }
            grid.pairs(h, &x, &radii, 3.9, range, &mut fast);
            slow.clear();
            all_pairs(h, &x, &radii, &range, &mut slow);
            slow.sort_unstable();
            assert_eq!(fast, slow, "step {step}");
            assert!(!fast.is_empty());
        }
    }

    #[test]
    fn grid_matches_all_pairs_in_sheared_cell() {
        check_against_all_pairs(LeesEdwards::new(40.0, 40.0, 1.0), 40.0, 1);
        check_against_all_pairs(LeesEdwards::new(40.0, 40.0, -1.0), 40.0, 2);
    }

    #[test]
    fn grid_matches_all_pairs_in_kraynik_reinelt_cell() {
        check_against_all_pairs(KraynikReinelt::new(40.0, 1.0, false), 40.0, 3);
        check_against_all_pairs(KraynikReinelt::new(40.0, -1.0, true), 40.0, 4);
    }
}
