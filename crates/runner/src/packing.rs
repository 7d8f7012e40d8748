//! Initial configurations: bidisperse disks (radii 1 and 1.4, equal areal fractions) placed
//! at random in the cell from a seed, then grown in stages to the target φ with overlap
//! relaxation (steepest descent on the harmonic overlap energy) until no overlap exceeds
//! the tolerance. Random insertion alone cannot reach φ ≥ 0.55 in 2D (docs/physics.md §6).

use oddflow_boundary::{NeighbourGrid, PairImage, wrap};
use oddflow_geometry::Mat2Ext;
use oddflow_geometry::{Mat2, SplitMix64, Vec2};

/// Radius of the large particles (the small ones have radius 1).
pub const LARGE_RADIUS: f64 = 1.4;
/// Largest overlap −h left in an initial configuration, in a.
pub const PACKING_TOLERANCE: f64 = 1e-3;

/// Numbers of (small, large) particles for N, with the areal fractions as equal as N allows.
pub fn species(n: usize) -> (usize, usize) {
    let r2 = LARGE_RADIUS * LARGE_RADIUS;
    let guess = (n as f64 / (1.0 + r2)).floor() as usize;
    let err = |nl: usize| ((n - nl) as f64 - r2 * nl as f64).abs();
    let nl = [guess.saturating_sub(1), guess, guess + 1]
        .into_iter()
        .filter(|&nl| nl >= 1 && nl < n)
        .min_by(|&a, &b| err(a).total_cmp(&err(b)))
        .unwrap_or(1);
    (n - nl, nl)
}

/// Radii in index order: the large particles are interleaved evenly with the small ones.
pub fn radii(n: usize) -> Vec<f64> {
    let (_, nl) = species(n);
    (0..n)
        .map(|k| if (k * nl) % n < nl { LARGE_RADIUS } else { 1.0 })
        .collect()
}

/// Cell area A = Σ π a² / φ.
pub fn cell_area(radii: &[f64], phi: f64) -> f64 {
    radii
        .iter()
        .map(|a| std::f64::consts::PI * a * a)
        .sum::<f64>()
        / phi
}

/// Random positions in the cell of basis `h` (primary cell), relaxed at the target size.
pub fn pack(h: Mat2, radii: &[f64], phi: f64, seed: u64) -> Result<Vec<Vec2>, String> {
    let mut rng = SplitMix64::new(seed);
    let mut x: Vec<Vec2> = (0..radii.len())
        .map(|_| h.mul_vec(Vec2::new(rng.uniform() - 0.5, rng.uniform() - 0.5)))
        .collect();
    let mut grid = NeighbourGrid::new();
    let mut pairs = Vec::new();
    // grow the radii so that φ rises in steps of 0.05, relaxing after each one
    let mut stage_phi = (0.3f64).min(phi);
    loop {
        let scale = (stage_phi / phi).sqrt();
        let scaled: Vec<f64> = radii.iter().map(|a| a * scale).collect();
        let last = stage_phi >= phi;
        let tol = if last { 0.5 * PACKING_TOLERANCE } else { 1e-2 };
        relax(h, &mut x, &scaled, tol, &mut grid, &mut pairs)
            .map_err(|m| format!("could not pack phi = {phi} (stage phi = {stage_phi:.3}): {m}"))?;
        if last {
            return Ok(x);
        }
        stage_phi = (stage_phi + 0.05).min(phi);
    }
}

fn relax(
    h: Mat2,
    x: &mut [Vec2],
    radii: &[f64],
    tol: f64,
    grid: &mut NeighbourGrid,
    pairs: &mut Vec<PairImage>,
) -> Result<(), String> {
    let hinv = h.inv();
    let amax = radii.iter().cloned().fold(0.0, f64::max);
    let mut push = vec![Vec2::zeros(); x.len()];
    for iter in 0..200_000 {
        for p in x.iter_mut() {
            *p = wrap(h, hinv, *p);
        }
        grid.pairs(h, x, radii, 2.0 * amax, |a, b| a + b, pairs);
        push.iter_mut().for_each(|p| *p = Vec2::zeros());
        let mut worst: f64 = 0.0;
        for pr in pairs.iter() {
            let (i, j) = (pr.i as usize, pr.j as usize);
            let r = x[j] + h.mul_vec(Vec2::new(pr.shift[0] as f64, pr.shift[1] as f64)) - x[i];
            let d = r.norm();
            let overlap = radii[i] + radii[j] - d;
            if overlap <= 0.0 {
                continue;
            }
            worst = worst.max(overlap);
            let n = if d > 0.0 {
                r * (1.0 / d)
            } else {
                Vec2::new(1.0, 0.0)
            };
            // move each particle by a share of the overlap, the smaller one more
            let wi = radii[j] / (radii[i] + radii[j]);
            push[i] -= n * (0.55 * overlap * wi);
            push[j] += n * (0.55 * overlap * (1.0 - wi));
        }
        if worst < tol {
            return Ok(());
        }
        for (p, d) in x.iter_mut().zip(&push) {
            *p += *d;
        }
        if iter == 199_999 {
            return Err(format!(
                "overlap relaxation did not converge (max overlap {worst:.2e})"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn species_split_keeps_areal_fractions_equal() {
        assert_eq!(species(3000), (1986, 1014));
        for n in [10, 100, 500, 777] {
            let (ns, nl) = species(n);
            assert_eq!(ns + nl, n);
            assert!((ns as f64 - 1.96 * nl as f64).abs() <= 1.96);
            let r = radii(n);
            assert_eq!(r.iter().filter(|&&a| a > 1.0).count(), nl);
        }
    }

    #[test]
    fn packs_dense_without_overlap() {
        let r = radii(300);
        let phi = 0.78;
        let l = cell_area(&r, phi).sqrt();
        let h = Mat2::new(l, 0.0, 0.0, l);
        let x = pack(h, &r, phi, 7).expect("pack");
        let hinv = h.inv();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let d = oddflow_boundary::minimal_image(h, hinv, x[j] - x[i]).norm();
                assert!(
                    d > r[i] + r[j] - PACKING_TOLERANCE,
                    "overlap {} between {i} and {j}",
                    r[i] + r[j] - d
                );
            }
        }
    }
}
