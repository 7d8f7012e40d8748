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

/// Largest number of principal pivoting iterations on one box problem before projected
/// Gauss–Seidel takes over.
const PIVOT_ITERATIONS: usize = 64;
/// Iterations without fewer infeasible variables after which block pivoting falls back to
/// single pivots (Júdice and Pires' backup count).
const PIVOT_BACKUP: usize = 3;
/// How far outside its bounds β, or d on the wrong side of zero, counts as infeasible in
/// the pivoting (the linear solves leave rounding of about 1e-16 of the scale).
const PIVOT_SLACK: f64 = 1e-13;

/// Where a variable of the box problem sits: at β = 0, at β = 1, or free between them with
/// d = 0.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Place {
    Lower,
    Upper,
    Free,
}

/// The box complementarity problem of [`projected_gauss_seidel`], solved by block principal
/// pivoting (J. J. Júdice and F. M. Pires, "A block principal pivoting algorithm for
/// large-scale strictly monotone linear complementarity problems", Comput. Oper. Res. 21,
/// 587–596, 1994, for bounds on both sides): guess which variables sit at 0, at 1 or
/// between, solve D_FF β_F = −(d₁ + D_FU 1)_F for the free ones exactly (dense Gaussian
/// elimination with partial pivoting), and move every variable that breaks its
/// condition to the other side; when the count of such variables stops falling for
/// [`PIVOT_BACKUP`] iterations only the last one moves (Murty's rule), which ends for any
/// P-matrix. The starting guess is `beta`'s; a non-positive diagonal fixes β_k = 1, as
/// in projected Gauss–Seidel. Where the pivoting does not end in [`PIVOT_ITERATIONS`]
/// (or meets a singular D_FF), projected Gauss–Seidel solves the problem from the start
/// `beta` held. Returns the work, in sweeps of m² multiplications (a pivoting iteration
/// counts as one, a Gauss–Seidel sweep as one).
pub(in crate::engine) fn solve_box(dm: &[f64], d1: &[f64], beta: &mut [f64]) -> u64 {
    let m = d1.len();
    let start: Vec<f64> = beta.to_vec();
    let mut place: Vec<Place> = (0..m)
        .map(|r| {
            if dm[r * m + r] <= 0.0 || beta[r] >= 1.0 {
                Place::Upper
            } else if beta[r] <= 0.0 {
                Place::Lower
            } else {
                Place::Free
            }
        })
        .collect();
    let fixed: Vec<bool> = (0..m).map(|r| dm[r * m + r] <= 0.0).collect();
    let (mut best, mut backup) = (usize::MAX, PIVOT_BACKUP);
    let mut scratch = (Vec::new(), Vec::new(), Vec::new());
    for iteration in 0..PIVOT_ITERATIONS {
        if !solve_free(dm, d1, &place, beta, &mut scratch) {
            break;
        }
        let mut wrong = broken(dm, d1, &place, &fixed, beta);
        if wrong.is_empty() {
            for b in beta.iter_mut() {
                *b = b.clamp(0.0, 1.0);
            }
            return iteration as u64 + 1;
        }
        if wrong.len() < best {
            best = wrong.len();
            backup = PIVOT_BACKUP;
        } else if backup > 0 {
            backup -= 1;
        } else {
            let last = *wrong.last().expect("not empty");
            wrong.clear();
            wrong.push(last);
        }
        for &r in &wrong {
            place[r] = match place[r] {
                Place::Free if beta[r] < 0.0 => Place::Lower,
                Place::Free => Place::Upper,
                _ => Place::Free,
            };
        }
    }
    beta.copy_from_slice(&start);
    PIVOT_ITERATIONS as u64 + projected_gauss_seidel(dm, d1, beta)
}

/// One pivoting iteration's solve: β = 0 or 1 where `place` says so, and the free β from
/// their rows of D β = −d₁, solved exactly. False if D_FF is singular.
fn solve_free(
    dm: &[f64],
    d1: &[f64],
    place: &[Place],
    beta: &mut [f64],
    (free, a, rhs): &mut (Vec<usize>, Vec<f64>, Vec<f64>),
) -> bool {
    let m = d1.len();
    free.clear();
    free.extend((0..m).filter(|&r| place[r] == Place::Free));
    for (r, b) in beta.iter_mut().enumerate() {
        *b = match place[r] {
            Place::Upper => 1.0,
            _ => 0.0,
        };
    }
    let nf = free.len();
    a.clear();
    rhs.clear();
    for &r in free.iter() {
        a.extend(free.iter().map(|&l| dm[r * m + l]));
        let mut v = -d1[r];
        for (l, &b) in beta.iter().enumerate() {
            if b != 0.0 {
                v -= dm[r * m + l];
            }
        }
        rhs.push(v);
    }
    if !dense_solve(a, rhs, nf) {
        return false;
    }
    for (&r, &x) in free.iter().zip(rhs.iter()) {
        beta[r] = x;
    }
    true
}

/// The variables that break their condition under `beta`: a free β outside [0, 1], d < 0
/// at β = 0 or d > 0 at β = 1 (by more than [`PIVOT_SLACK`]), in increasing order.
fn broken(dm: &[f64], d1: &[f64], place: &[Place], fixed: &[bool], beta: &[f64]) -> Vec<usize> {
    let m = d1.len();
    let mut wrong = Vec::new();
    for r in 0..m {
        if fixed[r] {
            continue;
        }
        let bad = match place[r] {
            Place::Free => beta[r] < -PIVOT_SLACK || beta[r] > 1.0 + PIVOT_SLACK,
            Place::Lower | Place::Upper => {
                let mut d = d1[r];
                for (l, &b) in beta.iter().enumerate() {
                    d += dm[r * m + l] * b;
                }
                if place[r] == Place::Lower {
                    d < -PIVOT_SLACK
                } else {
                    d > PIVOT_SLACK
                }
            }
        };
        if bad {
            wrong.push(r);
        }
    }
    wrong
}

/// Solves the n×n system `a` x = `b` (row-major, overwritten) in place by Gaussian
/// elimination with partial pivoting; x replaces `b`. False if a pivot vanishes.
fn dense_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x * n + c].abs().total_cmp(&a[y * n + c].abs()))
            .unwrap_or(c);
        if a[p * n + c] == 0.0 || !a[p * n + c].is_finite() {
            return false;
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
            }
            b.swap(p, c);
        }
        let pivot = a[c * n + c];
        for r in c + 1..n {
            let f = a[r * n + c] / pivot;
            if f != 0.0 {
                for k in c..n {
                    a[r * n + k] -= f * a[c * n + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    for c in (0..n).rev() {
        let mut x = b[c];
        for k in c + 1..n {
            x -= a[c * n + k] * b[k];
        }
        b[c] = x / a[c * n + c];
    }
    true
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
    use super::{complementarity_gap, projected_gauss_seidel, solve_box};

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

    /// A random m×m problem: D = I·(m/4 + 1) + a random matrix with entries in [−½, ½]
    /// (not symmetric; its symmetric part is positive definite, the random part's spectrum
    /// being about ±√(m/3)/2 wide, so D is a P-matrix), d₁ within ±¾(m + 4).
    fn problem(m: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut dm: Vec<f64> = (0..m * m).map(|_| next()).collect();
        for r in 0..m {
            dm[r * m + r] += m as f64 / 4.0 + 1.0;
        }
        let d1 = (0..m).map(|_| next() * 1.5 * (m as f64 + 4.0)).collect();
        (dm, d1)
    }

    #[test]
    fn block_pivoting_solves_what_gauss_seidel_solves() {
        // the two problems of the Gauss–Seidel test
        let dm = [2.0, 1.0, 1.0, 2.0];
        let mut beta = [0.0; 2];
        solve_box(&dm, &[-1.0, -1.0], &mut beta);
        for b in beta {
            assert!((b - 1.0 / 3.0).abs() < 1e-15, "{b}");
        }
        let mut beta = [0.0; 2];
        solve_box(&dm, &[-5.0, 1.0], &mut beta);
        assert_eq!(beta, [1.0, 0.0]);
        // random problems with variables at both bounds and between, from a cold and a
        // warm start: complementary to rounding, and Gauss–Seidel's answer
        let mut places = [0usize; 3];
        for (m, seed) in [(3, 1), (10, 2), (40, 3), (120, 4), (120, 5)] {
            let (dm, d1) = problem(m, seed);
            let mut pivoted = vec![0.0; m];
            let work = solve_box(&dm, &d1, &mut pivoted);
            assert!(
                work <= super::PIVOT_ITERATIONS as u64,
                "m {m}: handed over ({work})"
            );
            let d: Vec<f64> = (0..m)
                .map(|r| d1[r] + (0..m).map(|l| dm[r * m + l] * pivoted[l]).sum::<f64>())
                .collect();
            let gap = complementarity_gap(&pivoted, &d, &dm);
            assert!(gap < 1e-12, "m {m}: gap {gap:e}");
            let mut swept = vec![0.0; m];
            projected_gauss_seidel(&dm, &d1, &mut swept);
            for (a, b) in pivoted.iter().zip(&swept) {
                assert!((a - b).abs() < 1e-10, "m {m}: {a} against {b}");
            }
            let mut warm: Vec<f64> = pivoted.iter().map(|b| 0.5 * b + 0.25).collect();
            solve_box(&dm, &d1, &mut warm);
            assert!(
                warm.iter()
                    .zip(&pivoted)
                    .all(|(a, b)| (a - b).abs() < 1e-12)
            );
            for &b in &pivoted {
                places[if b == 0.0 {
                    0
                } else if b == 1.0 {
                    1
                } else {
                    2
                }] += 1;
            }
        }
        assert!(places.iter().all(|&c| c > 10), "{places:?}");
    }

    #[test]
    fn a_non_positive_diagonal_lets_go_in_both_solvers() {
        let dm = [-1.0, 0.5, 0.5, 2.0];
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        solve_box(&dm, &[0.3, -1.0], &mut a);
        projected_gauss_seidel(&dm, &[0.3, -1.0], &mut b);
        assert_eq!(a[0], 1.0);
        assert!((a[1] - b[1]).abs() < 1e-12, "{a:?} {b:?}");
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
