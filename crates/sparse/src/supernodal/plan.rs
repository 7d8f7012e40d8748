//! The plan of a factorisation, built once per symbolic analysis: faer's supernodes, their
//! elimination tree and its postorder, the descendants that update each supernode, where
//! every stored entry of the matrix lands in the factor, and the operation counts that
//! decide how the work is cut into tasks.

use std::fmt;

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

use super::{BIG_FLOPS, PANEL, TASK_FLOPS};

/// The elimination tree of a supernodal factor, the order of the updates, and where every
/// stored entry of the matrix lands in the factor.
pub(crate) struct TreePlan {
    pub(super) n: usize,
    pub(super) begin: Vec<usize>,
    pub(super) end: Vec<usize>,
    /// Offsets of each supernode's below-diagonal row pattern in `rows`.
    pub(super) row_ptr: Vec<usize>,
    pub(super) rows: Vec<usize>,
    /// Offsets of each supernode's dense column-major block in the factor's values.
    pub(super) val_ptr: Vec<usize>,
    /// Children of each supernode (CSR), and the roots.
    pub(super) child_ptr: Vec<usize>,
    pub(super) children: Vec<usize>,
    pub(super) roots: Vec<usize>,
    /// Descendants updating each supernode, in increasing order (CSR).
    pub(super) upd_ptr: Vec<usize>,
    pub(super) updaters: Vec<usize>,
    /// Per supernode (CSR): (position in the factor's values, index in the matrix values).
    pub(super) init_ptr: Vec<usize>,
    pub(super) init: Vec<(usize, usize)>,
    /// Supernodes in postorder, each one's place in it, and where each subtree's
    /// (consecutive) range in it starts.
    pub(super) post: Vec<usize>,
    pub(super) post_pos: Vec<usize>,
    pub(super) first: Vec<usize>,
    /// Operations of each supernode's own work and of its whole subtree.
    pub(super) own_flops: Vec<f64>,
    pub(super) subtree_flops: Vec<f64>,
    pub(super) widest: usize,
    pub(super) max_update: usize,
    /// The granularity: [`TASK_FLOPS`], [`BIG_FLOPS`] and [`PANEL`] (smaller in tests, so
    /// that small systems take every path).
    pub(super) task_flops: f64,
    pub(super) big_flops: f64,
    pub(super) panel: usize,
    /// Widths up to which the dense work takes the plain loops ([`super::SMALL`];
    /// at most [`super::SMALL_MAX`]).
    pub(crate) small: usize,
}

/// Why a symbolic factor and a matrix admit no plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum PlanError {
    /// The symbolic factor is simplicial: it has no supernodes to factorise.
    NotSupernodal,
    /// The stored entry of the matrix at (`row`, `col`) (upper triangle, unpermuted) has no
    /// place in the factor's pattern.
    OutsidePattern { row: usize, col: usize },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::NotSupernodal => write!(
                f,
                "symbolic analysis: the factor's structure is simplicial, not supernodal; \
                 the tree factorisation needs supernodes"
            ),
            PlanError::OutsidePattern { row, col } => write!(
                f,
                "symbolic analysis: the stored entry at row {row}, column {col} of the matrix \
                 lies outside the factor's pattern"
            ),
        }
    }
}

impl std::error::Error for PlanError {}

impl TreePlan {
    /// The plan of faer's supernodal symbolic factor `symbolic` of the matrix whose upper
    /// triangle is stored column by column in `col_ptr`/`row_idx` (as given to faer).
    /// Fails if the factor is not supernodal, or if a stored entry has no place in it.
    pub(crate) fn new(
        symbolic: &SymbolicCholesky<usize>,
        col_ptr: &[usize],
        row_idx: &[usize],
    ) -> Result<TreePlan, PlanError> {
        let SymbolicCholeskyRaw::Supernodal(s) = symbolic.raw() else {
            return Err(PlanError::NotSupernodal);
        };
        let n = symbolic.nrows();
        let sn = Supernodes::of(s);
        let ns = sn.begin.len();
        let owner = sn.owners(n);
        let parent = sn.parents(&owner);
        let (child_ptr, children, roots) = tree(&parent);
        let (upd_ptr, updaters) = sn.updaters(&owner);
        let at = sn.group_entries(symbolic, &owner, col_ptr, row_idx);
        let (init_ptr, init) = sn.place_entries(n, &at, col_ptr, row_idx)?;
        let (post, post_pos, first) = postorder(ns, &roots, &child_ptr, &children);
        let (own_flops, max_update) = sn.flops(&owner);
        let subtree_flops = subtree_sums(&own_flops, &post, &parent);
        let widest = (0..ns).map(|k| sn.end[k] - sn.begin[k]).max().unwrap_or(0);
        let Supernodes {
            begin,
            end,
            row_ptr,
            rows,
            val_ptr,
        } = sn;
        Ok(TreePlan {
            n,
            begin,
            end,
            row_ptr,
            rows,
            val_ptr,
            child_ptr,
            children,
            roots,
            upd_ptr,
            updaters,
            init_ptr,
            init,
            post,
            post_pos,
            first,
            own_flops,
            subtree_flops,
            widest,
            max_update,
            task_flops: TASK_FLOPS,
            big_flops: BIG_FLOPS,
            panel: PANEL,
            small: super::SMALL,
        })
    }

    /// The same plan with finer tasks and panels.
    #[cfg(test)]
    pub(crate) fn fine(self, task_flops: f64, big_flops: f64, panel: usize) -> Self {
        TreePlan {
            task_flops,
            big_flops,
            panel,
            ..self
        }
    }

    /// Operations of one factorisation, as this plan counts them (the supernodes' dense
    /// work and the descendants' updates).
    #[cfg(test)]
    pub(crate) fn flops(&self) -> f64 {
        self.own_flops.iter().sum()
    }

    /// The longest chain of dependent work, in operations: the time of the factorisation
    /// on unboundedly many threads, without parallelism inside a supernode.
    #[cfg(test)]
    pub(crate) fn critical_flops(&self) -> f64 {
        let mut longest = vec![0.0f64; self.own_flops.len()];
        for &k in &self.post {
            let below = self.kids(k).iter().map(|&c| longest[c]).fold(0.0, f64::max);
            longest[k] = below + self.own_flops[k];
        }
        self.roots.iter().map(|&r| longest[r]).fold(0.0, f64::max)
    }

    /// The children of supernode k, in increasing order.
    pub(super) fn kids(&self, k: usize) -> &[usize] {
        &self.children[self.child_ptr[k]..self.child_ptr[k + 1]]
    }
}

/// The supernodes of the symbolic factor: the columns `begin[k]..end[k]` of each, its row
/// pattern below the diagonal block (`rows[row_ptr[k]..row_ptr[k + 1]]`, increasing), and
/// the offset of its dense column-major block in the factor's values.
struct Supernodes {
    begin: Vec<usize>,
    end: Vec<usize>,
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
    val_ptr: Vec<usize>,
}

/// A stored entry of the matrix: the supernode that holds it, and its row and column in
/// the permuted matrix (row ≥ column).
type Entry = (u32, u32, u32);

impl Supernodes {
    /// Step 1: the columns, row patterns and value offsets of faer's supernodes.
    fn of(s: &SymbolicSupernodalCholesky<usize>) -> Supernodes {
        let ns = s.n_supernodes();
        let mut row_ptr = vec![0usize];
        let mut rows = Vec::new();
        for k in 0..ns {
            rows.extend_from_slice(s.supernode(k).pattern());
            row_ptr.push(rows.len());
        }
        Supernodes {
            begin: s.supernode_begin().to_vec(),
            end: s.supernode_end().to_vec(),
            row_ptr,
            rows,
            val_ptr: s.col_ptr_for_val()[..=ns].to_vec(),
        }
    }

    /// Step 2a: the supernode that owns each of the `n` columns.
    fn owners(&self, n: usize) -> Vec<usize> {
        let mut owner = vec![0usize; n];
        for k in 0..self.begin.len() {
            owner[self.begin[k]..self.end[k]].fill(k);
        }
        owner
    }

    /// Step 2b: the parent of each supernode in the elimination tree, the supernode of its
    /// first row below the diagonal block (none for a root).
    fn parents(&self, owner: &[usize]) -> Vec<Option<usize>> {
        let (rows, row_ptr) = (&self.rows, &self.row_ptr);
        (0..self.begin.len())
            .map(|k| (row_ptr[k] < row_ptr[k + 1]).then(|| owner[rows[row_ptr[k]]]))
            .collect()
    }

    /// Step 3: the updaters of each supernode t (CSR): every d whose pattern has a row in
    /// t's columns, in increasing d.
    fn updaters(&self, owner: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let ns = self.begin.len();
        let (rows, row_ptr) = (&self.rows, &self.row_ptr);
        csr(
            ns,
            (0..ns).flat_map(|d| {
                let mut last = usize::MAX;
                rows[row_ptr[d]..row_ptr[d + 1]]
                    .iter()
                    .filter_map(move |&r| {
                        let t = owner[r];
                        (t != last).then(|| {
                            last = t;
                            (t, d)
                        })
                    })
            }),
        )
    }

    /// Step 4a: every stored entry, in the order of the matrix values, with the supernode
    /// that holds it. A[r, c] (r ≤ c) is entry (max, min) of the permuted matrix P A Pᵀ,
    /// whose row p is row fwd[p] of A, and belongs to the supernode of its column.
    fn group_entries(
        &self,
        symbolic: &SymbolicCholesky<usize>,
        owner: &[usize],
        col_ptr: &[usize],
        row_idx: &[usize],
    ) -> Vec<Entry> {
        let n = owner.len();
        let inv: Vec<usize> = match symbolic.perm() {
            Some(p) => p.arrays().1.to_vec(),
            None => (0..n).collect(),
        };
        let mut at: Vec<Entry> = Vec::with_capacity(row_idx.len());
        for c in 0..n {
            let pc = inv[c];
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                let pr = inv[r];
                let (i, j) = (pr.max(pc), pr.min(pc));
                at.push((owner[j] as u32, i as u32, j as u32));
            }
        }
        at
    }

    /// Step 4b: where each stored entry lands in the factor's values, grouped by supernode
    /// (a counting sort, in the order of the matrix values within a supernode), each group
    /// placed through a row map of its supernode's pattern. Fails on an entry whose row is
    /// not in the pattern of the supernode of its column.
    #[allow(clippy::type_complexity)]
    fn place_entries(
        &self,
        n: usize,
        at: &[Entry],
        col_ptr: &[usize],
        row_idx: &[usize],
    ) -> Result<(Vec<usize>, Vec<(usize, usize)>), PlanError> {
        let ns = self.begin.len();
        let (begin, end) = (&self.begin, &self.end);
        let (init_ptr, mut init) = csr(
            ns,
            at.iter().enumerate().map(|(k, e)| (e.0 as usize, (0, k))),
        );
        let mut local = vec![usize::MAX; n];
        for t in 0..ns {
            let (w, pat) = (
                end[t] - begin[t],
                &self.rows[self.row_ptr[t]..self.row_ptr[t + 1]],
            );
            for (q, &r) in pat.iter().enumerate() {
                local[r] = w + q;
            }
            let height = w + pat.len();
            for e in &mut init[init_ptr[t]..init_ptr[t + 1]] {
                let (_, i, j) = at[e.1];
                let (i, j) = (i as usize, j as usize);
                let row = if i < end[t] { i - begin[t] } else { local[i] };
                if row == usize::MAX {
                    return Err(PlanError::OutsidePattern {
                        row: row_idx[e.1],
                        col: col_ptr.partition_point(|&p| p <= e.1) - 1,
                    });
                }
                e.0 = self.val_ptr[t] + (j - begin[t]) * height + row;
            }
            for &r in pat {
                local[r] = usize::MAX;
            }
        }
        Ok((init_ptr, init))
    }

    /// Step 6a: the operations of each supernode's own work (its dense factorisation, and
    /// the updates it receives), and the largest update buffer one needs.
    fn flops(&self, owner: &[usize]) -> (Vec<f64>, usize) {
        let (begin, end, row_ptr) = (&self.begin, &self.end, &self.row_ptr);
        let ns = begin.len();
        let mut own_flops = vec![0.0; ns];
        let mut max_update = 0;
        for k in 0..ns {
            let w = (end[k] - begin[k]) as f64;
            let m = (row_ptr[k + 1] - row_ptr[k]) as f64;
            own_flops[k] += w * w * w / 3.0 + m * w * w;
            // d's update of its ancestors: every pair of its rows below the diagonal
            // block, once (split over the ancestors it meets)
            let pat = &self.rows[row_ptr[k]..row_ptr[k + 1]];
            let mut a = 0;
            while a < pat.len() {
                let t = owner[pat[a]];
                let mid = pat[a..].partition_point(|&r| r < end[t]);
                let below = pat.len() - a;
                max_update = max_update.max(below * mid);
                own_flops[t] += 2.0 * w * (below * mid) as f64;
                a += mid;
            }
        }
        (own_flops, max_update)
    }
}

/// Step 2c: the children of each supernode (CSR, increasing) and the roots, from the
/// parents.
fn tree(parent: &[Option<usize>]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let ns = parent.len();
    let (child_ptr, children) = csr(ns, (0..ns).filter_map(|k| parent[k].map(|p| (p, k))));
    let roots: Vec<usize> = (0..ns).filter(|&k| parent[k].is_none()).collect();
    (child_ptr, children, roots)
}

/// Step 5: the postorder of the tree, without recursion and children in increasing order;
/// each supernode's place in it; and the place where each subtree's (consecutive) range
/// starts.
fn postorder(
    ns: usize,
    roots: &[usize],
    child_ptr: &[usize],
    children: &[usize],
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut post = Vec::with_capacity(ns);
    let mut first = vec![0usize; ns];
    let mut stack: Vec<(usize, usize)> = roots.iter().rev().map(|&r| (r, 0)).collect();
    while let Some((k, next)) = stack.pop() {
        if next == 0 {
            first[k] = post.len();
        }
        let kids = &children[child_ptr[k]..child_ptr[k + 1]];
        if next < kids.len() {
            stack.push((k, next + 1));
            stack.push((kids[next], 0));
        } else {
            post.push(k);
        }
    }
    let mut post_pos = vec![0usize; ns];
    for (i, &k) in post.iter().enumerate() {
        post_pos[k] = i;
    }
    (post, post_pos, first)
}

/// Step 6b: the operations of each supernode's whole subtree, summed up the tree in
/// postorder.
fn subtree_sums(own_flops: &[f64], post: &[usize], parent: &[Option<usize>]) -> Vec<f64> {
    let mut subtree_flops = own_flops.to_vec();
    for &k in post {
        if let Some(p) = parent[k] {
            subtree_flops[p] += subtree_flops[k];
        }
    }
    subtree_flops
}

/// A CSR list of `rows` rows from (row, value) pairs, values kept in the order given.
fn csr<T: Copy + Default>(
    rows: usize,
    pairs: impl Iterator<Item = (usize, T)> + Clone,
) -> (Vec<usize>, Vec<T>) {
    let mut ptr = vec![0usize; rows + 1];
    for (r, _) in pairs.clone() {
        ptr[r + 1] += 1;
    }
    for r in 0..rows {
        ptr[r + 1] += ptr[r];
    }
    let mut fill = ptr.clone();
    let mut out = vec![T::default(); ptr[rows]];
    for (r, v) in pairs {
        out[fill[r]] = v;
        fill[r] += 1;
    }
    (ptr, out)
}
