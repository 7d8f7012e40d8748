//! A benchmark, ignored by default: the factorisation's throughput by supernode width, for
//! the ordering and supernode relaxation of the solver against alternatives, on a random
//! network of `TREE_N` discs (default 3000):
//! `cargo test --release -p oddflow-sparse --lib print_throughput -- --ignored --nocapture`.

use std::time::Instant;

use faer::Side;
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};

use super::plan::TreePlan;
use super::tests::{fill, periodic_pairs};
use crate::solver::{Solver, column_counts};
use oddflow_geometry::SplitMix64;

/// Upper ends of the width classes.
const CLASSES: [usize; 8] = [3, 6, 12, 24, 48, 96, 192, usize::MAX];

/// Σ c² over the factor's columns (c stored entries each), the count of
/// [`Solver::factor_flops`], and the stored entries.
fn column_flops(symbolic: &SymbolicCholesky<usize>) -> (f64, usize) {
    let flops = column_counts(symbolic)
        .iter()
        .map(|&c| (c * c) as f64)
        .sum();
    (flops, symbolic.len_val())
}

fn study(
    name: &str,
    s: &Solver,
    relax: Option<&[(usize, f64)]>,
    small: usize,
    order: Option<&[usize]>,
    base: &mut Option<(f64, f64)>,
) {
    let n = s.col_ptr().len() - 1;
    let sym = SymbolicSparseColMatRef::new_checked(n, n, s.col_ptr(), None, s.row_idx());
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        supernodal_params: SymbolicSupernodalParams { relax },
        ..Default::default()
    };
    let inv: Vec<usize>;
    let ordering = match order {
        Some(fwd) => {
            let mut v = vec![0; fwd.len()];
            for (new, &old) in fwd.iter().enumerate() {
                v[old] = new;
            }
            inv = v;
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(fwd, &inv, fwd.len()))
        }
        None => SymmetricOrdering::Amd,
    };
    let symbolic =
        factorize_symbolic_cholesky(sym, Side::Upper, ordering, params).expect("symbolic");
    let mut plan = TreePlan::new(&symbolic, s.col_ptr(), s.row_idx()).expect("plan");
    plan.small = small.min(super::SMALL_MAX);
    let (flops, entries) = column_flops(&symbolic);
    let mut l = vec![0.0; symbolic.len_val()];
    let mut best = f64::MAX;
    for _ in 0..20 {
        let t = Instant::now();
        plan.factorise(&s.values, &mut l, 1).expect("factor");
        best = best.min(t.elapsed().as_secs_f64());
    }
    // per-supernode times: the smallest of several timed passes
    let mut sec = plan.factorise_timed(&s.values, &mut l);
    for _ in 0..9 {
        let again = plan.factorise_timed(&s.values, &mut l);
        sec.iter_mut().zip(again).for_each(|(a, b)| *a = a.min(b));
    }
    let (b0, f0) = *base.get_or_insert((best, flops));
    println!(
        "{name}: {} supernodes, {entries} entries, {:.2} MFLOP (×{:.3}), {:.2} ms, \
         {:.2} GFLOP/s, speed ×{:.3}",
        plan.begin.len(),
        flops * 1e-6,
        flops / f0,
        best * 1e3,
        flops / best * 1e-9,
        b0 / best
    );
    print_classes(&plan, &sec);
}

/// The pairs of a suspension's matrix: `n` discs of radii 1 and 1.4 (two small to one
/// large, as a run's mixture) at random in a periodic square at area fraction 0.7, every
/// pair within the runner's [`range`].
fn suspension(n: usize, seed: u64) -> Vec<(usize, usize)> {
    let mut rng = SplitMix64::new(seed);
    let r: Vec<f64> = (0..n).map(|i| if i % 3 == 2 { 1.4 } else { 1.0 }).collect();
    let area: f64 = r.iter().map(|a| std::f64::consts::PI * a * a).sum();
    let side = (area / 0.7).sqrt();
    let x: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.uniform() * side, rng.uniform() * side])
        .collect();
    periodic_pairs(&x, side, |i, j| range(r[i], r[j]))
}

/// The runner's pair range (a + b)(1 + ĥ_max/2) + skin at ĥ_max = 0.5, skin 0.1.
fn range(a: f64, b: f64) -> f64 {
    (a + b) * 1.25 + 0.1
}

/// The pairs of a run's snapshot at strain 0 (square cell; oddflow's extended XYZ with
/// Lattice=, pos and radius), by the runner's [`range`].
fn snapshot_pairs(path: &str) -> (usize, Vec<(usize, usize)>, Vec<[f64; 2]>) {
    let text = std::fs::read_to_string(path).expect("snapshot");
    let mut lines = text.lines();
    let n: usize = lines
        .next()
        .and_then(|l| l.trim().parse().ok())
        .expect("count");
    let head = lines.next().expect("header");
    let lattice = head.split("Lattice=\"").nth(1).expect("Lattice=");
    let side: f64 = lattice
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .expect("side");
    let discs: Vec<[f64; 3]> = lines
        .take(n)
        .map(|l| {
            let f: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect();
            [f[0], f[1], f[3]]
        })
        .collect();
    let x: Vec<[f64; 2]> = discs.iter().map(|d| [d[0], d[1]]).collect();
    let pairs = periodic_pairs(&x, side, |i, j| range(discs[i][2], discs[j][2]));
    let coords = discs
        .iter()
        .map(|d| [(d[0] / side).rem_euclid(1.0), (d[1] / side).rem_euclid(1.0)])
        .collect();
    (n, pairs, coords)
}

/// A nested-dissection order of the particles (then their three unknowns each): the set is
/// split at the median of one lattice coordinate (alternating), the particles of the lower
/// half with a partner in the upper half form the separator, numbered after both halves,
/// which are ordered the same way down to `leaf` particles.
fn dissection(n: usize, pairs: &[(usize, usize)], coords: &[[f64; 2]], leaf: usize) -> Vec<usize> {
    let mut adj = vec![Vec::new(); n];
    for &(i, j) in pairs {
        adj[i].push(j);
        adj[j].push(i);
    }
    let mut side = vec![0u8; n];
    let mut order = Vec::with_capacity(n);
    // explicit stack: (set, axis, separator to emit after it)
    fn rec(
        set: Vec<usize>,
        axis: usize,
        adj: &[Vec<usize>],
        coords: &[[f64; 2]],
        side: &mut [u8],
        leaf: usize,
        order: &mut Vec<usize>,
    ) {
        if set.len() <= leaf {
            order.extend(set);
            return;
        }
        let mut sorted = set.clone();
        sorted.sort_by(|&a, &b| coords[a][axis].total_cmp(&coords[b][axis]).then(a.cmp(&b)));
        let half = sorted.len() / 2;
        for &p in &sorted[..half] {
            side[p] = 1;
        }
        for &p in &sorted[half..] {
            side[p] = 2;
        }
        let mut lower = Vec::new();
        let mut sep = Vec::new();
        for &p in &sorted[..half] {
            if adj[p].iter().any(|&q| side[q] == 2) {
                sep.push(p)
            } else {
                lower.push(p)
            }
        }
        let upper: Vec<usize> = sorted[half..].to_vec();
        for &p in &sorted {
            side[p] = 0;
        }
        rec(lower, 1 - axis, adj, coords, side, leaf, order);
        rec(upper, 1 - axis, adj, coords, side, leaf, order);
        order.extend(sep);
    }
    rec(
        (0..n).collect(),
        0,
        &adj,
        coords,
        &mut side,
        leaf,
        &mut order,
    );
    order
        .iter()
        .flat_map(|&p| (0..3).map(move |d| 3 * p + d))
        .collect()
}

/// The share of the operations and of the time, and the throughput, of each width class.
fn print_classes(plan: &TreePlan, sec: &[f64]) {
    let mut lo = 1;
    for hi in CLASSES {
        let ks: Vec<usize> = (0..plan.begin.len())
            .filter(|&k| (lo..=hi).contains(&(plan.end[k] - plan.begin[k])))
            .collect();
        if !ks.is_empty() {
            let f: f64 = ks.iter().map(|&k| plan.own_flops[k]).sum();
            let t: f64 = ks.iter().map(|&k| sec[k]).sum();
            println!(
                "  width {lo:>3}–{}: {:>5} supernodes, {:5.1} % of the operations, {:5.1} % of \
                 the time, {:5.2} GFLOP/s",
                if hi == usize::MAX {
                    "∞".into()
                } else {
                    hi.to_string()
                },
                ks.len(),
                100.0 * f / plan.flops(),
                100.0 * t / sec.iter().sum::<f64>(),
                f / t * 1e-9
            );
        }
        lo = hi + 1;
    }
}

/// One right side: faer's supernodal solve against this crate's, on the same factor.
fn time_solves(s: &mut Solver) {
    s.factorise().expect("factor");
    let rhs: Vec<f64> = (0..s.col_ptr().len() - 1)
        .map(|k| (k % 7) as f64 - 3.0)
        .collect();
    let (mut mine, mut faers) = (f64::MAX, f64::MAX);
    for _ in 0..50 {
        let mut x = rhs.clone();
        let t = Instant::now();
        s.faer_solve_in_place(&mut x);
        faers = faers.min(t.elapsed().as_secs_f64());
        let mut x = rhs.clone();
        let t = Instant::now();
        s.solve_in_place(&mut x);
        mine = mine.min(t.elapsed().as_secs_f64());
    }
    println!(
        "one right side, fastest of 50: faer {:.3} ms, supernodal loops {:.3} ms (×{:.2}), \
         {} factor entries",
        faers * 1e3,
        mine * 1e3,
        faers / mine,
        s.factor_len()
    );
}

#[test]
#[ignore]
fn print_throughput() {
    let n: usize = std::env::var("TREE_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000);
    let (n, pairs, coords) = match std::env::var("TREE_XYZ") {
        Ok(path) => snapshot_pairs(&path),
        Err(_) => (n, suspension(n, 3), Vec::new()),
    };
    println!("{n} discs, {} pairs", pairs.len());
    let mut s = Solver::with_threads(n, 1);
    s.set_pattern(pairs.iter().copied()).expect("pattern");
    fill(&mut s, n, &pairs, 11);
    time_solves(&mut s);
    let mut base = None;
    let relaxations: [(&str, Option<&[(usize, f64)]>); 6] = [
        (
            "faer's relaxation",
            Some(&[(4, 1.0), (16, 0.8), (48, 0.1), (usize::MAX, 0.05)]),
        ),
        ("no relaxation", None),
        (
            "relax 8/32/96",
            Some(&[(8, 1.0), (32, 0.8), (96, 0.3), (usize::MAX, 0.1)]),
        ),
        (
            "relax 16/48/128",
            Some(&[(16, 1.0), (48, 0.8), (128, 0.4), (usize::MAX, 0.2)]),
        ),
        (
            "relax 24/64/256",
            Some(&[(24, 1.0), (64, 0.9), (256, 0.5), (usize::MAX, 0.3)]),
        ),
        (
            "relax 32/96/384",
            Some(&[(32, 1.0), (96, 0.9), (384, 0.6), (usize::MAX, 0.4)]),
        ),
    ];
    let (faers, rest) = relaxations.split_at(1);
    // faer's relaxation with faer's dense kernels throughout, then the plain loops up to
    // width 8, 16, 32 and 64; then the other relaxations with the default loops
    study("faer's kernels", &s, faers[0].1, 0, None, &mut base);
    for small in [8, 16, 32] {
        study(
            &format!("plain loops to width {small}"),
            &s,
            faers[0].1,
            small,
            None,
            &mut base,
        );
    }
    if !coords.is_empty() {
        for leaf in [2, 4, 8, 16] {
            let order = dissection(n, &pairs, &coords, leaf);
            for (name, relax) in relaxations {
                study(
                    &format!("dissection to {leaf}, {name}"),
                    &s,
                    relax,
                    super::SMALL,
                    Some(&order),
                    &mut base,
                );
            }
        }
    }
    for (name, relax) in rest {
        study(name, &s, *relax, super::SMALL, None, &mut base);
    }
}
