//! The global resistance matrix: its block sparsity pattern (one 3×3 block per particle and
//! per listed pair, upper triangle, CSC), value assembly without allocation, and the sparse
//! Cholesky factorisation (faer's symbolic analysis: AMD ordering, supernodes; the numeric
//! factorisation of [`crate::supernodal`], parallel over the elimination tree; faer's
//! triangular solves). The symbolic analysis is done once per pattern, i.e. once per
//! neighbour-list rebuild, and reused for every step until the next one.

use crate::supernodal::TreePlan;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Par, Side};

/// Unknowns per particle: U_x, U_y, Ω_z.
pub const DOF: usize = 3;

/// Pattern, values and factor of R.
pub struct Solver {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    pub(crate) values: Vec<f64>,
    /// Per pair: value offset of the (i, j) block's first row in each of j's three columns.
    pair_offset: Vec<[usize; 3]>,
    /// Per particle: value offset of the diagonal block's first row in each of its columns.
    diag_offset: Vec<[usize; 3]>,
    symbolic: Option<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    stack: MemBuffer,
    /// Scratch of multi-column solves, and how many columns it holds.
    many_stack: MemBuffer,
    many_cols: usize,
    /// Threads of the numeric factorisation (the rayon pool the run is installed on).
    threads: usize,
    /// The elimination tree of the current pattern: the numeric factorisation runs its
    /// independent subtrees in parallel ([`TreePlan`]), with the same bits on any number
    /// of threads. The triangular solves are sequential: the single right side in the
    /// tree's own supernodal loops, several at once in faer's (whose parallel solves
    /// change the last bits with the thread count at N = 10 000).
    tree: Option<TreePlan>,
    /// The fill-reducing permutation (x_perm[i] = x[fwd[i]], x[i] = x_perm[inv[i]]), and
    /// the buffers of the single-right-side solve.
    fwd: Vec<usize>,
    inv: Vec<usize>,
    permuted: Vec<f64>,
    solve_scratch: Vec<f64>,
    /// Scratch of faer's own factorisation (tests only), for the current pattern.
    #[cfg(test)]
    faer_stack: Option<MemBuffer>,
    /// Symbolic analyses done so far.
    pub analyses: u64,
    /// Numeric factorisations done so far.
    pub factorisations: u64,
}

impl Solver {
    #[cfg(test)]
    pub(crate) fn new(particles: usize) -> Self {
        Solver::with_threads(particles, 1)
    }

    /// A solver whose numeric factorisation uses `threads` rayon tasks (1: sequential).
    pub fn with_threads(particles: usize, threads: usize) -> Self {
        Solver {
            threads: threads.max(1),
            tree: None,
            fwd: Vec::new(),
            inv: Vec::new(),
            permuted: Vec::new(),
            solve_scratch: Vec::new(),
            #[cfg(test)]
            faer_stack: None,
            n: particles * DOF,
            col_ptr: Vec::new(),
            row_idx: Vec::new(),
            values: Vec::new(),
            pair_offset: Vec::new(),
            diag_offset: Vec::new(),
            symbolic: None,
            l_values: Vec::new(),
            stack: MemBuffer::new(StackReq::EMPTY),
            many_stack: MemBuffer::new(StackReq::EMPTY),
            many_cols: 0,
            analyses: 0,
            factorisations: 0,
        }
    }

    /// Rebuilds the pattern for a new list of coupled block pairs (i, j), i < j, sorted
    /// by (i, j), and redoes the symbolic analysis. Pair number k of the list is the `k`
    /// of [`Solver::add_pair`].
    pub fn set_pattern<I>(&mut self, pairs: I) -> Result<(), String>
    where
        I: IntoIterator<Item = (usize, usize)>,
        I::IntoIter: Clone + ExactSizeIterator,
    {
        let pairs = pairs.into_iter();
        let np = self.n / DOF;
        // partners q < p of each particle p, in increasing q (pairs are sorted by (i, j))
        let mut count = vec![0usize; np + 1];
        for (_, j) in pairs.clone() {
            count[j + 1] += 1;
        }
        for k in 0..np {
            count[k + 1] += count[k];
        }
        let mut partner = vec![0usize; pairs.len()];
        let mut slot = vec![0usize; pairs.len()];
        let mut fill = count.clone();
        for (k, (i, j)) in pairs.clone().enumerate() {
            partner[fill[j]] = i;
            slot[k] = fill[j] - count[j];
            fill[j] += 1;
        }
        self.col_ptr.clear();
        self.row_idx.clear();
        self.diag_offset.clear();
        self.col_ptr.push(0);
        for p in 0..np {
            let mut diag = [0; 3];
            for d in 0..DOF {
                for &q in &partner[count[p]..count[p + 1]] {
                    self.row_idx.extend((0..DOF).map(|r| DOF * q + r));
                }
                diag[d] = self.row_idx.len();
                self.row_idx.extend((0..=d).map(|r| DOF * p + r));
                self.col_ptr.push(self.row_idx.len());
            }
            self.diag_offset.push(diag);
        }
        self.pair_offset.clear();
        for (k, (_, j)) in pairs.enumerate() {
            let mut off = [0; 3];
            for (d, o) in off.iter_mut().enumerate() {
                *o = self.col_ptr[DOF * j + d] + DOF * slot[k];
            }
            self.pair_offset.push(off);
        }
        self.values.clear();
        self.values.resize(self.row_idx.len(), 0.0);
        self.analyse_pattern()
    }

    /// The symbolic analysis of the stored pattern.
    fn analyse_pattern(&mut self) -> Result<(), String> {
        let sym = pattern(self.n, &self.col_ptr, &self.row_idx);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Upper, SymmetricOrdering::Amd, params)
                .map_err(|e| format!("symbolic analysis failed: {e:?}"))?;
        self.stack = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        #[cfg(test)]
        {
            self.faer_stack = None;
        }
        self.many_cols = 0;
        self.l_values.clear();
        self.l_values.resize(symbolic.len_val(), 0.0);
        self.tree = Some(
            TreePlan::new(&symbolic, &self.col_ptr, &self.row_idx).map_err(|e| e.to_string())?,
        );
        match symbolic.perm() {
            Some(p) => {
                let (fwd, inv) = p.arrays();
                self.fwd = fwd.to_vec();
                self.inv = inv.to_vec();
            }
            None => {
                self.fwd = (0..self.n).collect();
                self.inv = (0..self.n).collect();
            }
        }
        self.symbolic = Some(symbolic);
        self.analyses += 1;
        Ok(())
    }

    /// faer's symbolic analysis of the current pattern.
    #[cfg(test)]
    pub(crate) fn symbolic(&self) -> Option<&SymbolicCholesky<usize>> {
        self.symbolic.as_ref()
    }

    /// The values of the last factor, in faer's supernodal layout.
    #[cfg(test)]
    pub(crate) fn factor_values(&self) -> &[f64] {
        &self.l_values
    }

    /// The stored upper triangle's column pointers and row indices.
    #[cfg(test)]
    pub(crate) fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    #[cfg(test)]
    pub(crate) fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// Stored entries of the Cholesky factor of the current pattern.
    pub fn factor_len(&self) -> usize {
        self.symbolic.as_ref().map_or(0, |s| s.len_val())
    }

    /// Stored entries of each column of the current Cholesky factor ([`column_counts`]).
    fn factor_column_counts(&self) -> Vec<usize> {
        self.symbolic.as_ref().map_or_else(Vec::new, column_counts)
    }

    /// Floating-point operations of one numeric factorisation of the current pattern,
    /// Σ_j c_j² over the factor's columns j with c_j stored entries each: the usual count
    /// of a Cholesky factorisation (one multiply and one add per update entry).
    pub fn factor_flops(&self) -> f64 {
        self.factor_column_counts()
            .iter()
            .map(|&c| (c * c) as f64)
            .sum()
    }

    /// Whether a pattern has been analysed.
    pub fn has_pattern(&self) -> bool {
        self.symbolic.is_some()
    }

    /// Zeroes the values.
    pub fn clear(&mut self) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Adds a diagonal value to particle p's dof d.
    #[inline]
    pub fn add_diagonal(&mut self, p: usize, d: usize, v: f64) {
        self.values[self.diag_offset[p][d] + d] += v;
    }

    /// Adds a 6×6 pair matrix (order i's three dofs, then j's) of pair number `k`.
    #[inline]
    pub fn add_pair(&mut self, k: usize, i: usize, j: usize, m: &[[f64; 6]; 6]) {
        let (di, dj, off) = (
            self.diag_offset[i],
            self.diag_offset[j],
            self.pair_offset[k],
        );
        for c in 0..DOF {
            for r in 0..=c {
                self.values[di[c] + r] += m[r][c];
                self.values[dj[c] + r] += m[DOF + r][DOF + c];
            }
            for r in 0..DOF {
                self.values[off[c] + r] += m[r][DOF + c];
            }
        }
    }

    /// Factorises the current values (numeric phase only; the symbolic one is reused).
    pub fn factorise(&mut self) -> Result<(), String> {
        let tree = self.tree.as_ref().ok_or("no pattern")?;
        tree.factorise(&self.values, &mut self.l_values, self.threads)?;
        self.factorisations += 1;
        Ok(())
    }

    /// faer's own sequential numeric factorisation of the current values into the factor
    /// (tests: the reference the tree factorisation is checked against).
    #[cfg(test)]
    pub(crate) fn faer_factorise(&mut self) -> Result<(), String> {
        let symbolic = self.symbolic.as_ref().ok_or("no pattern")?;
        let sym = pattern(self.n, &self.col_ptr, &self.row_idx);
        let a = faer::sparse::SparseColMatRef::new(sym, &self.values);
        // the scratch is kept, so that timing this against the tree counts no allocation
        let buf = self.faer_stack.get_or_insert_with(|| {
            MemBuffer::new(
                symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            )
        });
        symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Upper,
                faer::linalg::cholesky::llt::factor::LltRegularization::default(),
                Par::Seq,
                MemStack::new(buf),
                Default::default(),
            )
            .map_err(|e| format!("sparse Cholesky failed (matrix not positive definite): {e:?}"))?;
        Ok(())
    }

    /// Solves R x = rhs in place with the last factorisation (the supernodal solves of
    /// [`crate::supernodal`], sequential: the same bits on any thread count).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        let Some(tree) = self.tree.as_ref() else {
            return;
        };
        self.permuted.clear();
        self.permuted.extend(self.fwd.iter().map(|&f| rhs[f]));
        tree.solve_in_place(&self.l_values, &mut self.permuted, &mut self.solve_scratch);
        for (x, &i) in rhs.iter_mut().zip(&self.inv) {
            *x = self.permuted[i];
        }
    }

    /// faer's solve of R x = rhs in place with the last factorisation (tests: the
    /// reference of [`Solver::solve_in_place`]).
    #[cfg(test)]
    pub(crate) fn faer_solve_in_place(&mut self, rhs: &mut [f64]) {
        let Some(symbolic) = self.symbolic.as_ref() else {
            return;
        };
        let llt = LltRef::<'_, usize, f64>::new(symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.stack);
        let x = MatMut::from_column_major_slice_mut(rhs, self.n, 1);
        llt.solve_in_place_with_conj(Conj::No, x, Par::Seq, stack);
    }

    /// Solves R X = B in place for `cols` right sides stored one after the other
    /// (column-major), reading the factor once for all of them.
    pub fn solve_many_in_place(&mut self, rhs: &mut [f64], cols: usize) {
        let Some(symbolic) = self.symbolic.as_ref() else {
            return;
        };
        if cols == 0 {
            return;
        }
        if self.many_cols < cols {
            self.many_stack =
                MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(cols, Par::Seq));
            self.many_cols = cols;
        }
        let llt = LltRef::<'_, usize, f64>::new(symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.many_stack);
        let x = MatMut::from_column_major_slice_mut(rhs, self.n, cols);
        llt.solve_in_place_with_conj(Conj::No, x, Par::Seq, stack);
    }

    /// Dense copy of R (tests only: small systems).
    #[cfg(test)]
    pub(crate) fn dense(&self) -> Vec<Vec<f64>> {
        let mut m = vec![vec![0.0; self.n]; self.n];
        for c in 0..self.n {
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[k];
                m[r][c] += self.values[k];
                if r != c {
                    m[c][r] += self.values[k];
                }
            }
        }
        m
    }
}

/// Stored entries of each column of the supernodal factor `symbolic` (diagonal included):
/// column c of a supernode of width w has w − c entries in the supernode's diagonal block
/// and one per row below it (empty for a simplicial factor).
pub(crate) fn column_counts(symbolic: &SymbolicCholesky<usize>) -> Vec<usize> {
    let SymbolicCholeskyRaw::Supernodal(s) = symbolic.raw() else {
        return Vec::new();
    };
    let rows = s.col_ptr_for_row_idx();
    let mut counts = Vec::with_capacity(symbolic.nrows());
    for (k, (&b, &e)) in s
        .supernode_begin()
        .iter()
        .zip(s.supernode_end())
        .enumerate()
    {
        let below = rows[k + 1] - rows[k];
        counts.extend((0..e - b).map(|c| e - b - c + below));
    }
    counts
}

/// The structure of an n × n upper triangle stored column by column, as faer reads it.
fn pattern<'a>(
    n: usize,
    col_ptr: &'a [usize],
    row_idx: &'a [usize],
) -> SymbolicSparseColMatRef<'a, usize> {
    SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use oddflow_geometry::SplitMix64;

    #[test]
    fn sparse_assembly_matches_dense_and_solves() {
        let mut rng = SplitMix64::new(1);
        let pairs = [(0u32, 1u32), (0, 3), (1, 2), (2, 3)];
        let mut s = Solver::new(4);
        s.set_pattern(pairs.iter().map(|&(i, j)| (i as usize, j as usize)))
            .expect("pattern");
        let mut dense = vec![vec![0.0; 12]; 12];
        for p in 0..4 {
            for d in 0..DOF {
                s.add_diagonal(p, d, 2.0);
                dense[DOF * p + d][DOF * p + d] += 2.0;
            }
        }
        for (k, &(i, j)) in pairs.iter().enumerate() {
            // a random symmetric positive semi-definite 6×6 block: B Bᵀ
            let b: Vec<f64> = (0..36).map(|_| rng.uniform() - 0.5).collect();
            let mut m = [[0.0; 6]; 6];
            for r in 0..6 {
                for c in 0..6 {
                    m[r][c] = (0..6).map(|q| b[6 * r + q] * b[6 * c + q]).sum();
                }
            }
            s.add_pair(k, i as usize, j as usize, &m);
            let idx = |l: usize| {
                if l < 3 {
                    DOF * i as usize + l
                } else {
                    DOF * j as usize + l - 3
                }
            };
            for r in 0..6 {
                for c in 0..6 {
                    dense[idx(r)][idx(c)] += m[r][c];
                }
            }
        }
        let got = s.dense();
        for r in 0..12 {
            for c in 0..12 {
                assert!(
                    (got[r][c] - dense[r][c]).abs() < 1e-14,
                    "({r}, {c}): {} vs {}",
                    got[r][c],
                    dense[r][c]
                );
            }
        }
        let rhs: Vec<f64> = (0..12).map(|k| k as f64 - 5.0).collect();
        let mut x = rhs.clone();
        s.factorise().expect("factor");
        s.solve_in_place(&mut x);
        for r in 0..12 {
            let ax: f64 = (0..12).map(|c| dense[r][c] * x[c]).sum();
            assert!((ax - rhs[r]).abs() < 1e-10, "row {r}: {ax} vs {}", rhs[r]);
        }
    }

    fn blocks(pairs: &[(u32, u32)]) -> impl ExactSizeIterator<Item = (usize, usize)> + Clone {
        pairs.iter().map(|&(i, j)| (i as usize, j as usize))
    }

    /// Column counts of the Cholesky factor of the pattern in faer's order, by explicit
    /// elimination on a dense boolean copy (small patterns only).
    fn eliminated_counts(s: &Solver) -> Vec<usize> {
        let n = s.n;
        let mut a = vec![vec![false; n]; n];
        for c in 0..n {
            for k in s.col_ptr[c]..s.col_ptr[c + 1] {
                let r = s.row_idx[k];
                a[r][c] = true;
                a[c][r] = true;
            }
        }
        let fwd: Vec<usize> = match s.symbolic.as_ref().and_then(|x| x.perm()) {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        let mut b: Vec<Vec<bool>> = (0..n)
            .map(|i| (0..n).map(|k| a[fwd[i]][fwd[k]]).collect())
            .collect();
        let mut counts = Vec::new();
        for j in 0..n {
            let below: Vec<usize> = (j + 1..n).filter(|&i| b[i][j]).collect();
            for &r in &below {
                for &q in &below {
                    b[r][q] = true;
                }
            }
            counts.push(1 + below.len());
        }
        counts
    }

    #[test]
    fn factor_column_counts_match_an_explicit_elimination() {
        // all pairs of five particles: a dense 15 × 15 factor, whose columns hold
        // 15, 14, …, 1 entries, so Σ c² = 15·16·31/6
        let all: Vec<(u32, u32)> = (0..5u32)
            .flat_map(|i| (i + 1..5).map(move |j| (i, j)))
            .collect();
        let mut s = Solver::new(5);
        s.set_pattern(blocks(&all)).expect("pattern");
        assert_eq!(s.factor_flops(), (15 * 16 * 31 / 6) as f64);
        assert_eq!(s.factor_column_counts(), eliminated_counts(&s));
        // a ring and a grid: faer's supernodes hold at least the entries the elimination
        // creates (relaxed supernodes may store and compute explicit zeros), column by column
        for np in [8u32, 16] {
            let mut pairs: Vec<(u32, u32)> = if np == 8 {
                (0..8u32)
                    .map(|i| (i.min((i + 1) % 8), i.max((i + 1) % 8)))
                    .collect()
            } else {
                let mut v = Vec::new();
                for i in 0..16u32 {
                    if i % 4 < 3 {
                        v.push((i, i + 1));
                    }
                    if i < 12 {
                        v.push((i, i + 4));
                    }
                }
                v
            };
            pairs.sort();
            let mut s = Solver::new(np as usize);
            s.set_pattern(blocks(&pairs)).expect("pattern");
            let (got, exact) = (s.factor_column_counts(), eliminated_counts(&s));
            assert_eq!(got.len(), exact.len());
            assert!(
                got.iter().zip(&exact).all(|(g, e)| g >= e),
                "{got:?} against {exact:?}"
            );
            // and the supernode shapes they were read from are the ones faer stores:
            // a dense block of width × (width + rows below) per supernode
            let Some(SymbolicCholeskyRaw::Supernodal(sn)) = s.symbolic.as_ref().map(|x| x.raw())
            else {
                panic!("forced supernodal")
            };
            let stored: usize = (0..sn.n_supernodes())
                .map(|k| {
                    let w = sn.supernode_end()[k] - sn.supernode_begin()[k];
                    w * got[sn.supernode_begin()[k]]
                })
                .sum();
            assert_eq!(stored, s.factor_len());
        }
    }
}
