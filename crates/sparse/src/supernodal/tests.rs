//! Tests of the tree factorisation: faer's factor to rounding and the same bits on any
//! thread count and plan, the solves, the refusal of an indefinite matrix, the plan's
//! errors; and, ignored, a timing harness and a printer of the factor's bits.

use super::plan::PlanError;
use super::*;
use crate::solver::{DOF, Solver};
use faer::Side;
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use oddflow_geometry::SplitMix64;

/// A contact network like a dense suspension's: `n` discs at random in a periodic
/// square at area fraction ~0.7, every pair closer than 1.45 diameters listed (about six partners each).
pub(crate) fn network(n: usize, seed: u64) -> Vec<(usize, usize)> {
    let mut rng = SplitMix64::new(seed);
    let side = (n as f64 * std::f64::consts::PI / 0.7).sqrt();
    let x: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.uniform() * side, rng.uniform() * side])
        .collect();
    periodic_pairs(&x, side, |_, _| 2.9)
}

/// Every pair (i, j), i < j, of the points `x` in a periodic square of side `side` (each
/// coordinate within one side of the others) closer than `range(i, j)`.
pub(crate) fn periodic_pairs(
    x: &[[f64; 2]],
    side: f64,
    range: impl Fn(usize, usize) -> f64,
) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let mut d2 = 0.0;
            for a in 0..2 {
                let mut d = (x[i][a] - x[j][a]).abs();
                d = d.min(side - d);
                d2 += d * d;
            }
            let r = range(i, j);
            if d2 < r * r {
                pairs.push((i, j));
            }
        }
    }
    pairs
}

/// A rayon pool of `threads` threads.
pub(crate) fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
}

/// Fills `s` with drag on the diagonal and a random positive semi-definite block per pair.
pub(crate) fn fill(s: &mut Solver, n: usize, pairs: &[(usize, usize)], seed: u64) {
    let mut rng = SplitMix64::new(seed);
    s.clear();
    for p in 0..n {
        for d in 0..DOF {
            s.add_diagonal(p, d, 0.1 + rng.uniform());
        }
    }
    for (k, pr) in pairs.iter().enumerate() {
        let b: Vec<f64> = (0..36).map(|_| rng.uniform() - 0.5).collect();
        let mut m = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in 0..6 {
                m[r][c] = (0..6).map(|q| b[6 * r + q] * b[6 * c + q]).sum();
            }
        }
        s.add_pair(k, pr.0, pr.1, &m);
    }
}

/// The factor of the tree factorisation on `threads` threads, and faer's own, of the
/// same matrix; `fine` makes tasks and panels small enough that every supernode of
/// some width takes the panel path.
fn factors(
    n: usize,
    pairs: &[(usize, usize)],
    threads: usize,
    fine: bool,
) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let pool = pool(threads);
    pool.install(|| {
        let mut s = Solver::with_threads(n, 1);
        s.set_pattern(pairs.iter().copied()).expect("pattern");
        fill(&mut s, n, pairs, 11);
        s.faer_factorise().expect("faer");
        let faer = s.factor_values().to_vec();
        let mut plan = TreePlan::new(s.symbolic().expect("analysed"), s.col_ptr(), s.row_idx())
            .expect("supernodal");
        if fine {
            plan = plan.fine(2e3, 1e3, 4);
            assert!(
                (0..plan.begin.len())
                    .filter(|&k| plan.own_flops[k] >= 1e3 && plan.end[k] - plan.begin[k] >= 8)
                    .count()
                    > 10,
                "few supernodes take the panel path"
            );
        }
        let mut tree = vec![f64::NAN; faer.len()];
        plan.factorise(&s.values, &mut tree, threads).expect("tree");
        // which stored values are entries of L: row ≥ column within each supernode
        let mut lower = vec![false; tree.len()];
        for k in 0..plan.begin.len() {
            let w = plan.end[k] - plan.begin[k];
            let h = w + plan.row_ptr[k + 1] - plan.row_ptr[k];
            for i in 0..plan.val_ptr[k + 1] - plan.val_ptr[k] {
                lower[plan.val_ptr[k] + i] = i % h >= i / h;
            }
        }
        (tree, faer, lower)
    })
}

#[test]
fn the_tree_factor_is_faers_factor_and_the_same_bits_on_any_thread_count() {
    let n = 1500;
    let pairs = network(n, 3);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for fine in [false, true] {
        let (one, faer, lower) = factors(n, &pairs, 1, fine);
        // the same factor as faer's, entry by entry, to rounding (the entries of the
        // factor: the strict upper triangles of the diagonal blocks are scratch, which
        // neither the solves nor the factorisation read)
        let scale = faer.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = (0..one.len())
            .filter(|&i| lower[i])
            .map(|i| (one[i] - faer[i]).abs())
            .fold(0.0f64, f64::max);
        assert!(
            worst <= 1e-12 * scale,
            "fine {fine}: largest difference {worst:e} of {scale:e}"
        );
        for threads in [2, 3, 4] {
            let (t, _, _) = factors(n, &pairs, threads, fine);
            assert_eq!(
                bits(&t),
                bits(&one),
                "fine {fine}: {threads} threads against one"
            );
        }
    }
}

#[test]
fn the_tree_factor_solves_the_system() {
    let n = 800;
    let pairs = network(n, 5);
    let mut s = Solver::with_threads(n, 2);
    let pool = pool(2);
    pool.install(|| {
        s.set_pattern(pairs.iter().copied()).expect("pattern");
        fill(&mut s, n, &pairs, 2);
        s.factorise().expect("factor");
    });
    let dense = s.dense();
    let rhs: Vec<f64> = (0..DOF * n).map(|k| (k % 7) as f64 - 3.0).collect();
    let mut x = rhs.clone();
    s.solve_in_place(&mut x);
    for (r, row) in dense.iter().enumerate() {
        let ax: f64 = row.iter().zip(&x).map(|(a, b)| a * b).sum();
        assert!(
            (ax - rhs[r]).abs() < 1e-9,
            "row {r}: {ax} against {}",
            rhs[r]
        );
    }
}

#[test]
fn a_matrix_that_is_not_positive_definite_is_refused_alike_on_any_thread_count() {
    let n = 1500;
    let pairs = network(n, 7);
    let refusal = |threads: usize, fine: bool| {
        let pool = pool(threads);
        pool.install(|| {
            let mut s = Solver::with_threads(n, 1);
            s.set_pattern(pairs.iter().copied()).expect("pattern");
            fill(&mut s, n, &pairs, 3);
            // two bad pivots in different subtrees
            s.add_diagonal(n / 3, 1, -1e6);
            s.add_diagonal(2 * n / 3, 0, -1e6);
            let mut plan = TreePlan::new(s.symbolic().expect("analysed"), s.col_ptr(), s.row_idx())
                .expect("supernodal");
            if fine {
                plan = plan.fine(2e3, 1e3, 4);
            }
            let mut l = vec![0.0; s.factor_values().len()];
            plan.factorise(&s.values, &mut l, threads)
                .expect_err("indefinite")
        })
    };
    for fine in [false, true] {
        let one = refusal(1, fine);
        assert!(one.contains("not positive definite"), "{one}");
        for threads in [2, 3] {
            assert_eq!(
                refusal(threads, fine),
                one,
                "fine {fine}, {threads} threads"
            );
        }
    }
}

#[test]
fn a_stored_entry_outside_the_factors_pattern_is_named_by_its_row_and_column() {
    // two separate pairs: the factor of their pattern couples neither 1 with 2 nor 0 with 3
    // (the solver cannot produce this: it analyses the pattern it stores)
    let mut apart = Solver::new(4);
    apart.set_pattern([(0, 1), (2, 3)]).expect("pattern");
    let mut joined = Solver::new(4);
    joined
        .set_pattern([(0, 1), (1, 2), (2, 3)])
        .expect("pattern");
    let (col_ptr, row_idx) = (joined.col_ptr(), joined.row_idx());
    let err = TreePlan::new(apart.symbolic().expect("analysed"), col_ptr, row_idx)
        .err()
        .expect("an entry outside the pattern");
    let PlanError::OutsidePattern { row, col } = err else {
        panic!("{err}")
    };
    // an entry the matrix stores, in the block that couples particles 1 and 2
    assert!(
        row_idx[col_ptr[col]..col_ptr[col + 1]].contains(&row),
        "{err}"
    );
    assert!(
        (DOF..2 * DOF).contains(&row) && (2 * DOF..3 * DOF).contains(&col),
        "{err}"
    );
    let text = err.to_string();
    assert!(
        text.contains(&format!("row {row}, column {col}"))
            && text.contains("outside the factor's pattern"),
        "{text}"
    );
    // the matrix and its own analysis have a plan
    TreePlan::new(joined.symbolic().expect("analysed"), col_ptr, row_idx).expect("plan");
}

#[test]
fn a_symbolic_factor_that_is_not_supernodal_is_refused_as_such() {
    let mut s = Solver::new(4);
    s.set_pattern([(0, 1), (1, 2), (2, 3)]).expect("pattern");
    let (col_ptr, row_idx) = (s.col_ptr(), s.row_idx());
    let n = col_ptr.len() - 1;
    let sym = SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx);
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
        ..Default::default()
    };
    let simplicial = factorize_symbolic_cholesky(sym, Side::Upper, SymmetricOrdering::Amd, params)
        .expect("symbolic");
    assert!(matches!(
        simplicial.raw(),
        SymbolicCholeskyRaw::Simplicial(_)
    ));
    let err = TreePlan::new(&simplicial, col_ptr, row_idx)
        .err()
        .expect("not supernodal");
    assert_eq!(err, PlanError::NotSupernodal);
    let text = err.to_string();
    assert!(text.contains("not supernodal"), "{text}");
    assert!(!text.contains("outside"), "{text}");
}

#[test]
fn the_supernodal_solve_is_faers_solve_to_rounding_and_the_same_bits_for_any_thread_count() {
    for (n, seed) in [(1500, 3), (400, 5)] {
        let pairs = network(n, seed);
        let mut rng = SplitMix64::new(seed + 10);
        let rhs: Vec<f64> = (0..n * DOF).map(|_| rng.uniform() - 0.5).collect();
        let mut answers = Vec::new();
        for threads in [1, 2] {
            pool(threads).install(|| {
                let mut s = Solver::with_threads(n, threads);
                s.set_pattern(pairs.iter().copied()).expect("pattern");
                fill(&mut s, n, &pairs, 11);
                s.factorise().expect("factor");
                let mut mine = rhs.clone();
                s.solve_in_place(&mut mine);
                let mut faers = rhs.clone();
                s.faer_solve_in_place(&mut faers);
                let scale = faers.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let worst = mine
                    .iter()
                    .zip(&faers)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0f64, f64::max);
                assert!(worst <= 1e-12 * scale, "n {n}: {worst:e} of {scale:e}");
                // the residual of R x = b, from the stored upper triangle
                let mut r = rhs.clone();
                for c in 0..n * DOF {
                    for k in s.col_ptr()[c]..s.col_ptr()[c + 1] {
                        let row = s.row_idx()[k];
                        r[row] -= s.values[k] * mine[c];
                        if row != c {
                            r[c] -= s.values[k] * mine[row];
                        }
                    }
                }
                let res = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(res < 1e-10, "n {n}: residual {res:e}");
                answers.push(mine.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
            });
        }
        assert_eq!(answers[0], answers[1], "n {n}: two threads against one");
    }
}

mod timing {
    use super::*;
    use crate::solver::Solver;
    use std::time::Instant;

    /// Times faer's sequential factorisation against this one on 1 and 2 threads, on a
    /// random network of `TREE_N` discs (default 10 000): `cargo test --release -p
    /// oddflow-sparse --lib print_tree_timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_tree_timing() {
        let n: usize = std::env::var("TREE_N")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(10_000);
        let pairs = network(n, 3);
        let mut s = Solver::with_threads(n, 1);
        s.set_pattern(pairs.iter().copied()).expect("pattern");
        fill(&mut s, n, &pairs, 11);
        let t = Instant::now();
        let plan = TreePlan::new(s.symbolic().unwrap(), s.col_ptr(), s.row_idx()).unwrap();
        eprintln!("plan {:.2} ms", t.elapsed().as_secs_f64() * 1e3);
        eprintln!(
            "supernodes {}, operations {:.3e}, longest chain {:.3e} (serial supernodes)",
            plan.begin.len(),
            plan.flops(),
            plan.critical_flops()
        );
        let mut l = vec![0.0; s.factor_values().len()];
        let pool = pool(2);
        let mut best = [f64::MAX; 3];
        for _ in 0..30 {
            let t = Instant::now();
            s.faer_factorise().unwrap();
            best[0] = best[0].min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            plan.factorise(&s.values, &mut l, 1).unwrap();
            best[1] = best[1].min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            pool.install(|| plan.factorise(&s.values, &mut l, 2))
                .unwrap();
            best[2] = best[2].min(t.elapsed().as_secs_f64());
        }
        eprintln!(
            "fastest of 30: faer {:.2} ms, tree on 1 thread {:.2} ms, on 2 threads {:.2} ms ({:.2}×)",
            best[0] * 1e3,
            best[1] * 1e3,
            best[2] * 1e3,
            best[1] / best[2]
        );
    }
}

mod bits {
    use super::*;
    use crate::solver::Solver;

    /// FNV-1a over the bits of every stored value.
    fn hash(v: &[f64]) -> u64 {
        v.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, x| {
            x.to_bits().to_le_bytes().iter().fold(h, |h, &b| {
                (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
            })
        })
    }

    /// Prints a hash of the factor's bits for two random networks, on 1, 2 and 3 threads,
    /// with the default and the fine plan: `cargo test --release -p oddflow-sparse --lib
    /// print_factor_hashes -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_factor_hashes() {
        for (n, seed, fill_seed) in [(3000, 3, 11), (500, 7, 3), (10_000, 3, 11)] {
            let pairs = network(n, seed);
            // the default plan, a medium one and the fine one of the tests
            for grain in [None, Some((1e5, 1e5, 16)), Some((2e3, 1e3, 4))] {
                for threads in [1, 2, 3] {
                    let pool = pool(threads);
                    let h = pool.install(|| {
                        let mut s = Solver::with_threads(n, 1);
                        s.set_pattern(pairs.iter().copied()).expect("pattern");
                        fill(&mut s, n, &pairs, fill_seed);
                        let mut plan =
                            TreePlan::new(s.symbolic().expect("analysed"), s.col_ptr(), s.row_idx())
                                .expect("plan");
                        if let Some((task, big, panel)) = grain {
                            plan = plan.fine(task, big, panel);
                        }
                        let wide = (0..plan.begin.len())
                            .filter(|&k| {
                                plan.own_flops[k] >= plan.big_flops
                                    && plan.end[k] - plan.begin[k] >= 2 * plan.panel
                            })
                            .count();
                        println!("network({n}, {seed}) plan {grain:?}: {wide} supernodes on the panel path");
                        let mut l = vec![f64::NAN; s.factor_values().len()];
                        plan.factorise(&s.values, &mut l, threads).expect("factor");
                        hash(&l)
                    });
                    println!(
                        "network({n}, {seed}) fill {fill_seed} plan {grain:?} threads {threads}: {h:016x}"
                    );
                }
            }
        }
    }
}
