//! The box complementarity problem of the hold, as pure functions of its small dense
//! matrices: find β ∈ [0, 1]^m with d = d₁ + D β ≥ 0 where β_k = 0, ≤ 0 where β_k = 1,
//! and = 0 in between (docs/physics.md §3.2). Nothing here reads the engine.

/// Tolerance on the decision variable χ·w (in a|ṡ|) of a contact held on the switching
/// surface.
pub(in crate::engine) const HOLD_TOLERANCE: f64 = 1e-9;
/// Largest number of projected Gauss–Seidel sweeps on one box problem.
const PGS_SWEEPS: usize = 500;
/// The sweeps stop once no β_k moves by this much or more in a sweep.
const PGS_TOLERANCE: f64 = 1e-13;

/// Projected Gauss–Seidel on the box complementarity problem of the m×m matrix `dm`
/// (row-major) and vector `d1`: β ∈ [0, 1]^m with d = d₁ + D β ≥ 0 where β_k = 0, ≤ 0 where
/// β_k = 1, and = 0 in between. `beta` holds the starting point and receives the result;
/// a non-positive diagonal sets β_k = 1. Returns the sweeps taken (at most
/// [`PGS_SWEEPS`]).
pub(in crate::engine) fn projected_gauss_seidel(dm: &[f64], d1: &[f64], beta: &mut [f64]) -> u64 {
    let m = d1.len();
    let mut sweeps = 0;
    for _ in 0..PGS_SWEEPS {
        sweeps += 1;
        let mut change: f64 = 0.0;
        for r in 0..m {
            let diag = dm[r * m + r];
            let mut d = d1[r];
            for l in 0..m {
                d += dm[r * m + l] * beta[l];
            }
            let new = if diag > 0.0 {
                (beta[r] - d / diag).clamp(0.0, 1.0)
            } else {
                1.0
            };
            change = change.max((new - beta[r]).abs());
            beta[r] = new;
        }
        if change < PGS_TOLERANCE {
            break;
        }
    }
    sweeps
}

/// How far β and d are from complementary: |d| where 0 < β < 1, how negative d is at
/// β = 0 and how positive at β = 1, except for a contact whose diagonal of the m×m
/// response matrix `dm` is not positive (removing its spring does not raise its own
/// decision variable), which [`projected_gauss_seidel`] lets go, β = 1.
pub(in crate::engine) fn complementarity_gap(beta: &[f64], d: &[f64], dm: &[f64]) -> f64 {
    let m = beta.len();
    let mut worst: f64 = 0.0;
    for (r, (&b, &x)) in beta.iter().zip(d).enumerate() {
        let gap = if b >= 1.0 && dm[r * m + r] <= 0.0 {
            0.0
        } else if b <= 0.0 {
            (-x).max(0.0)
        } else if b >= 1.0 {
            x.max(0.0)
        } else {
            x.abs()
        };
        worst = worst.max(gap);
    }
    worst
}

/// Broyden's update of the m×m response matrix `dm` (row-major) from one round: β went
/// from `beta0` to `beta1` and the exact decision variables from `d0` to `d1`, so that
/// the updated matrix maps the step in β onto the change of d exactly (C. G. Broyden, "A
/// class of methods for solving nonlinear simultaneous equations", Math. Comp. 19, 1965).
pub(in crate::engine) fn broyden(
    dm: &mut [f64],
    beta0: &[f64],
    beta1: &[f64],
    d0: &[f64],
    d1: &[f64],
) {
    let m = beta0.len();
    let s: Vec<f64> = beta1.iter().zip(beta0).map(|(a, b)| a - b).collect();
    let ss: f64 = s.iter().map(|x| x * x).sum();
    if ss == 0.0 {
        return;
    }
    for r in 0..m {
        let predicted: f64 = (0..m).map(|l| dm[r * m + l] * s[l]).sum();
        let u = (d1[r] - d0[r] - predicted) / ss;
        for l in 0..m {
            dm[r * m + l] += u * s[l];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{complementarity_gap, projected_gauss_seidel};

    #[test]
    fn projected_gauss_seidel_solves_an_interior_and_a_bound_problem() {
        // D = [[2, 1], [1, 2]], d₁ = (−1, −1): interior solution D β = −d₁, β = (1/3, 1/3)
        let dm = [2.0, 1.0, 1.0, 2.0];
        let mut beta = [0.0; 2];
        projected_gauss_seidel(&dm, &[-1.0, -1.0], &mut beta);
        for b in beta {
            assert!((b - 1.0 / 3.0).abs() < 1e-12, "{b}");
        }
        // d₁ = (−5, 1): the unconstrained solution (11/3, −7/3) leaves the box; the
        // complementarity solution is β = (1, 0): d = (−3, 2), d₀ ≤ 0 at β₀ = 1 and
        // d₁ ≥ 0 at β₁ = 0
        let mut beta = [0.0; 2];
        projected_gauss_seidel(&dm, &[-5.0, 1.0], &mut beta);
        assert_eq!(beta, [1.0, 0.0]);
    }

    #[test]
    fn the_complementarity_gap_reads_each_bound_and_the_interior() {
        // β = 0 wants d ≥ 0, β = 1 wants d ≤ 0, 0 < β < 1 wants d = 0
        let eye3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let (beta, d) = ([0.0, 1.0, 0.5], [0.3, -0.2, 0.0]);
        assert_eq!(complementarity_gap(&beta, &d, &eye3), 0.0);
        assert_eq!(complementarity_gap(&[0.0], &[-0.25], &[1.0]), 0.25);
        assert_eq!(complementarity_gap(&[1.0], &[0.5], &[1.0]), 0.5);
        let eye2 = [1.0, 0.0, 0.0, 1.0];
        assert_eq!(
            complementarity_gap(&[0.5, 0.0], &[-0.125, 1.0], &eye2),
            0.125
        );
        // a contact with a non-positive diagonal is let go whatever its d
        assert_eq!(complementarity_gap(&[1.0], &[0.5], &[-1.0]), 0.0);
    }
}
