//! A numeric supernodal Cholesky factorisation that runs independent subtrees of the
//! elimination tree on separate threads.
//!
//! faer's symbolic analysis (AMD ordering, relaxed supernodes) decides the structure and
//! the storage of the factor; this module only computes the values, into the same layout,
//! so that faer's supernodal triangular solves read them unchanged. The method is the
//! left-looking supernodal one (Ng & Peyton, "Block sparse Cholesky algorithms on advanced
//! uniprocessor computers", SIAM J. Sci. Comput. 14, 1034–1056, 1993): supernode s gathers
//! the updates of every descendant whose rows meet its columns, then factorises its
//! diagonal block and solves for the rows below it. A supernode depends only on its
//! descendants, so the subtrees below any node are independent (Liu, "The role of
//! elimination trees in sparse factorization", SIAM J. Matrix Anal. Appl. 11, 134–172,
//! 1990, §6).
//!
//! **Bits.** Each supernode's values come from the same operations in the same order
//! whichever thread runs it: the descendants' updates are applied in increasing
//! supernode order, and the dense kernels run on fixed shapes. The factor is therefore
//! bit-identical for every thread count, including one.

use std::cell::RefCell;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::matmul::triangular::{BlockStructure, matmul};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::*;
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Subtrees whose factorisation takes fewer operations than this run as one task: below
/// it, splitting costs more in scheduling than it gains.
const TASK_FLOPS: f64 = 1.0e6;

/// Supernodes with at least this much work of their own, and at least two column
/// panels, split it into panels of `PANEL` columns that run in parallel (the root of a
/// dense suspension's tree holds half the work of the factorisation).
const BIG_FLOPS: f64 = 4.0e6;
const PANEL: usize = 64;
/// Rows of the panel solves that run as one task.
const ROW_BLOCK: usize = 128;

/// The elimination tree of a supernodal factor, the order of the updates, and where every
/// stored entry of the matrix lands in the factor.
pub(crate) struct TreePlan {
    n: usize,
    begin: Vec<usize>,
    end: Vec<usize>,
    /// Offsets of each supernode's below-diagonal row pattern in `rows`.
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// Offsets of each supernode's dense column-major block in the factor's values.
    val_ptr: Vec<usize>,
    /// Children of each supernode (CSR), and the roots.
    child_ptr: Vec<usize>,
    children: Vec<usize>,
    roots: Vec<usize>,
    /// Descendants updating each supernode, in increasing order (CSR).
    upd_ptr: Vec<usize>,
    updaters: Vec<usize>,
    /// Per supernode (CSR): (position in the factor's values, index in the matrix values).
    init_ptr: Vec<usize>,
    init: Vec<(usize, usize)>,
    /// Supernodes in postorder, each one's place in it, and where each subtree's
    /// (consecutive) range in it starts.
    post: Vec<usize>,
    post_pos: Vec<usize>,
    first: Vec<usize>,
    /// Operations of each supernode's own work and of its whole subtree.
    own_flops: Vec<f64>,
    subtree_flops: Vec<f64>,
    widest: usize,
    max_update: usize,
    /// The granularity: [`TASK_FLOPS`], [`BIG_FLOPS`] and [`PANEL`] (smaller in tests, so
    /// that small systems take every path).
    task_flops: f64,
    big_flops: f64,
    panel: usize,
}

struct Scratch {
    local: Vec<usize>,
    update: Vec<f64>,
    rel: Vec<usize>,
    stack: MemBuffer,
    stack_width: usize,
}

thread_local! {
    static SCRATCH: RefCell<Option<Scratch>> = const { RefCell::new(None) };
}

impl TreePlan {
    /// The plan of faer's supernodal symbolic factor `symbolic` of the matrix whose upper
    /// triangle is stored column by column in `col_ptr`/`row_idx` (as given to faer).
    pub(crate) fn new(
        symbolic: &SymbolicCholesky<usize>,
        col_ptr: &[usize],
        row_idx: &[usize],
    ) -> Option<TreePlan> {
        let SymbolicCholeskyRaw::Supernodal(s) = symbolic.raw() else {
            return None;
        };
        let n = symbolic.nrows();
        let ns = s.n_supernodes();
        let begin = s.supernode_begin().to_vec();
        let end = s.supernode_end().to_vec();
        let mut row_ptr = vec![0usize];
        let mut rows = Vec::new();
        for k in 0..ns {
            rows.extend_from_slice(s.supernode(k).pattern());
            row_ptr.push(rows.len());
        }
        let val_ptr = s.col_ptr_for_val()[..=ns].to_vec();
        let mut owner = vec![0usize; n];
        for k in 0..ns {
            owner[begin[k]..end[k]].fill(k);
        }
        // parent: the supernode of the first row below the diagonal block
        let parent: Vec<Option<usize>> = (0..ns)
            .map(|k| (row_ptr[k] < row_ptr[k + 1]).then(|| owner[rows[row_ptr[k]]]))
            .collect();
        let (child_ptr, children) = csr(ns, (0..ns).filter_map(|k| parent[k].map(|p| (p, k))));
        let roots: Vec<usize> = (0..ns).filter(|&k| parent[k].is_none()).collect();
        // updaters of s: every d whose pattern has a row in s's columns, increasing d
        let (upd_ptr, updaters) = csr(
            ns,
            (0..ns).flat_map(|d| {
                let mut last = usize::MAX;
                let (rows, owner) = (&rows, &owner);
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
        );
        // where each stored entry lands: A[r, c] (r ≤ c) is entry (max, min) of the
        // permuted matrix P A Pᵀ, whose row p is row fwd[p] of A
        let inv: Vec<usize> = match symbolic.perm() {
            Some(p) => p.arrays().1.to_vec(),
            None => (0..n).collect(),
        };
        // group the entries by the supernode that holds them (a counting sort), then
        // place each group through a row map of that supernode's pattern
        let nnz = row_idx.len();
        let mut at: Vec<(u32, u32, u32)> = Vec::with_capacity(nnz);
        let mut init_ptr = vec![0usize; ns + 1];
        for c in 0..n {
            let pc = inv[c];
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                let pr = inv[r];
                let (i, j) = (pr.max(pc), pr.min(pc));
                let t = owner[j];
                init_ptr[t + 1] += 1;
                at.push((t as u32, i as u32, j as u32));
            }
        }
        for t in 0..ns {
            init_ptr[t + 1] += init_ptr[t];
        }
        let mut init = vec![(0usize, 0usize); nnz];
        let mut fill = init_ptr.clone();
        for (k, &(t, _, _)) in at.iter().enumerate() {
            init[fill[t as usize]].1 = k;
            fill[t as usize] += 1;
        }
        let mut local = vec![usize::MAX; n];
        for t in 0..ns {
            let (w, pat) = (end[t] - begin[t], &rows[row_ptr[t]..row_ptr[t + 1]]);
            for (q, &r) in pat.iter().enumerate() {
                local[r] = w + q;
            }
            let height = w + pat.len();
            for e in &mut init[init_ptr[t]..init_ptr[t + 1]] {
                let (_, i, j) = at[e.1];
                let (i, j) = (i as usize, j as usize);
                let row = if i < end[t] { i - begin[t] } else { local[i] };
                if row == usize::MAX {
                    return None;
                }
                e.0 = val_ptr[t] + (j - begin[t]) * height + row;
            }
            for &r in pat {
                local[r] = usize::MAX;
            }
        }
        // postorder without recursion, children in increasing order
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
        let mut own_flops = vec![0.0; ns];
        let mut max_update = 0;
        for k in 0..ns {
            let w = (end[k] - begin[k]) as f64;
            let m = (row_ptr[k + 1] - row_ptr[k]) as f64;
            own_flops[k] += w * w * w / 3.0 + m * w * w;
            // d's update of its ancestors: every pair of its rows below the diagonal
            // block, once (split over the ancestors it meets)
            let pat = &rows[row_ptr[k]..row_ptr[k + 1]];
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
        let mut subtree_flops = own_flops.clone();
        for &k in &post {
            if let Some(p) = parent[k] {
                subtree_flops[p] += subtree_flops[k];
            }
        }
        let widest = (0..ns).map(|k| end[k] - begin[k]).max().unwrap_or(0);
        Some(TreePlan {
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

    fn kids(&self, k: usize) -> &[usize] {
        &self.children[self.child_ptr[k]..self.child_ptr[k + 1]]
    }

    /// Computes the factor of the matrix with stored values `values` into `l` (faer's
    /// supernodal layout), on the calling rayon pool. Fails on a non-positive pivot.
    pub(crate) fn factorise(
        &self,
        values: &[f64],
        l: &mut [f64],
        threads: usize,
    ) -> Result<(), String> {
        assert_eq!(l.len(), *self.val_ptr.last().unwrap_or(&0));
        let failed: Mutex<Option<usize>> = Mutex::new(None);
        let ctx = Ctx {
            plan: self,
            values,
            failed: &failed,
            bad: (0..self.begin.len())
                .map(|_| AtomicBool::new(false))
                .collect(),
            threads,
        };
        // every supernode's block, in postorder: each subtree is then a consecutive run
        let mut blocks: Vec<Option<&mut [f64]>> = Vec::with_capacity(self.begin.len());
        let mut rest = l;
        for k in 0..self.begin.len() {
            let (mine, tail) = rest.split_at_mut(self.val_ptr[k + 1] - self.val_ptr[k]);
            blocks.push(Some(mine));
            rest = tail;
        }
        let mut parts: Vec<&mut [f64]> = self
            .post
            .iter()
            .map(|&k| blocks[k].take().expect("each supernode once"))
            .collect();
        if threads > 1 {
            // the roots' subtrees tile the postorder in order
            self.split(&self.roots, &mut parts)
                .into_par_iter()
                .for_each(|(r, part)| ctx.subtree(r, part));
        } else {
            for &k in &self.post {
                ctx.supernode(k, &mut parts, 0);
            }
        }
        match failed.into_inner().unwrap_or(None) {
            None => Ok(()),
            Some(col) => Err(format!(
                "sparse Cholesky failed (matrix not positive definite): non-positive pivot at column {col}"
            )),
        }
    }

    /// Splits `parts`, the blocks of consecutive subtrees in postorder, into the blocks
    /// of the subtrees of `tops`, in order.
    fn split<'b, 'v>(
        &self,
        tops: &[usize],
        parts: &'b mut [&'v mut [f64]],
    ) -> Vec<(usize, &'b mut [&'v mut [f64]])> {
        let mut out = Vec::with_capacity(tops.len());
        let mut rest = parts;
        for &t in tops {
            let len = self.post_pos[t] + 1 - self.first[t];
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
            out.push((t, mine));
            rest = tail;
        }
        out
    }
}

struct Ctx<'a> {
    plan: &'a TreePlan,
    values: &'a [f64],
    failed: &'a Mutex<Option<usize>>,
    /// Supernodes that failed or lie above one that did (skipped): which ones does not
    /// depend on the thread count, so neither does the column an error names.
    bad: Vec<AtomicBool>,
    threads: usize,
}

impl Ctx<'_> {
    /// Records a non-positive pivot of supernode s at column `col` (the smallest one, if
    /// several).
    fn fail(&self, s: usize, col: usize) {
        self.bad[s].store(true, Ordering::Relaxed);
        if let Ok(mut f) = self.failed.lock() {
            *f = Some(f.map_or(col, |c| c.min(col)));
        }
    }

    /// Factorises the subtree of `k`, whose blocks are `parts` (in postorder, k's last):
    /// small subtrees in order on this thread, larger ones with their children's
    /// subtrees in parallel first.
    fn subtree(&self, k: usize, parts: &mut [&mut [f64]]) {
        let p = self.plan;
        let base = p.first[k];
        // walk down a chain of single children, so deep chains do not recurse
        let mut chain = vec![k];
        let mut bottom = k;
        while p.subtree_flops[bottom] >= p.task_flops && p.kids(bottom).len() == 1 {
            bottom = p.kids(bottom)[0];
            chain.push(bottom);
        }
        if p.subtree_flops[bottom] < p.task_flops || p.kids(bottom).is_empty() {
            chain.pop();
            for at in p.first[bottom]..=p.post_pos[bottom] {
                self.supernode(p.post[at], parts, base);
            }
        } else {
            let below = p.post_pos[bottom] - base;
            p.split(p.kids(bottom), &mut parts[..below])
                .into_par_iter()
                .for_each(|(c, part)| self.subtree(c, part));
        }
        for &s in chain.iter().rev() {
            self.supernode(s, parts, base);
        }
    }

    /// The left-looking work of supernode s.
    /// `parts` holds the blocks of a run of the postorder, from place `base`, that includes
    /// s and all its descendants.
    fn supernode(&self, s: usize, parts: &mut [&mut [f64]], base: usize) {
        let p = self.plan;
        // a supernode above a failed one is skipped: the badness climbs child by child
        if p.kids(s)
            .iter()
            .any(|&c| self.bad[c].load(Ordering::Relaxed))
        {
            self.bad[s].store(true, Ordering::Relaxed);
            return;
        }
        let (b, e) = (p.begin[s], p.end[s]);
        let w = e - b;
        let pattern = &p.rows[p.row_ptr[s]..p.row_ptr[s + 1]];
        let height = w + pattern.len();
        let v0 = p.val_ptr[s];
        let (head, tail) = parts.split_at_mut(p.post_pos[s] - base);
        let ls = &mut *tail[0];
        ls.fill(0.0);
        for &(dst, src) in &p.init[p.init_ptr[s]..p.init_ptr[s + 1]] {
            ls[dst - v0] = self.values[src];
        }
        let big = p.own_flops[s] >= p.big_flops && w >= 2 * p.panel;
        // the scratch leaves its thread-local slot while in use, so that nothing borrowed
        // is held across a parallel call
        let mut scratch = SCRATCH
            .with(|cell| cell.borrow_mut().take())
            .unwrap_or_default();
        let sc = &mut scratch;
        sc.reserve(p);
        for (i, &r) in pattern.iter().enumerate() {
            sc.local[r] = w + i;
        }
        for &d in &p.updaters[p.upd_ptr[s]..p.upd_ptr[s + 1]] {
            let (db, de) = (p.begin[d], p.end[d]);
            let dw = de - db;
            let dpat = &p.rows[p.row_ptr[d]..p.row_ptr[d + 1]];
            let dh = dw + dpat.len();
            // d is a descendant of s: its values are final and precede s's
            let ld = &*head[p.post_pos[d] - base];
            let ld = MatRef::from_column_major_slice(ld, dh, dw);
            let start = dpat.partition_point(|&r| r < b);
            let mid = dpat[start..].partition_point(|&r| r < e);
            let below = dpat.len() - start;
            let bot = ld.subrows(dw + start, below);
            let top = bot.subrows(0, mid);
            let dst = &dpat[start..];
            let upd = &mut sc.update[..below * mid];
            {
                let mut um = MatMut::from_column_major_slice_mut(&mut *upd, below, mid);
                // the square part (lower triangle), then the rows below it
                matmul(
                    um.rb_mut().subrows_mut(0, mid),
                    BlockStructure::TriangularLower,
                    Accum::Replace,
                    top,
                    BlockStructure::Rectangular,
                    top.transpose(),
                    BlockStructure::Rectangular,
                    1.0,
                    Par::Seq,
                );
                if below > mid {
                    matmul(
                        um.rb_mut().subrows_mut(mid, below - mid),
                        BlockStructure::Rectangular,
                        Accum::Replace,
                        bot.subrows(mid, below - mid),
                        BlockStructure::Rectangular,
                        top.transpose(),
                        BlockStructure::Rectangular,
                        1.0,
                        Par::Seq,
                    );
                }
            }
            let rel = &mut sc.rel;
            rel.clear();
            rel.extend(dst.iter().map(|&r| if r < e { r - b } else { sc.local[r] }));
            for jj in 0..mid {
                let c = rel[jj];
                let col = &mut ls[c * height..(c + 1) * height];
                let u = &upd[jj * below..(jj + 1) * below];
                for (&row, &v) in rel[jj..].iter().zip(&u[jj..]) {
                    col[row] -= v;
                }
            }
        }
        for &r in pattern {
            sc.local[r] = usize::MAX;
        }
        if !big {
            let lsm = MatMut::from_column_major_slice_mut(&mut *ls, height, w);
            let (mut top, bot) = lsm.split_at_row_mut(w);
            let stack = MemStack::new(&mut sc.stack);
            match cholesky_in_place(
                top.rb_mut(),
                LltRegularization::default(),
                Par::Seq,
                stack,
                Default::default(),
            ) {
                Ok(_) => {
                    solve_lower_triangular_in_place(top.rb(), bot.transpose_mut(), Par::Seq);
                }
                Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                    self.fail(s, b + index);
                }
            }
        }
        SCRATCH.with(|cell| *cell.borrow_mut() = Some(scratch));
        if big {
            self.panels(s, ls);
        }
    }
}

impl Ctx<'_> {
    /// The dense factorisation of a wide supernode s, whose descendants' updates are in:
    /// right-looking and blocked over column panels, each step's row-block solves and
    /// later-panel updates in parallel. The panels and row blocks are fixed by the plan,
    /// so every entry sees the same operations in the same order on any number of threads.
    fn panels(&self, s: usize, ls: &mut [f64]) {
        let p = self.plan;
        let (b, e) = (p.begin[s], p.end[s]);
        let w = e - b;
        let height = w + p.row_ptr[s + 1] - p.row_ptr[s];
        let mut panels: Vec<(usize, &mut [f64])> = Vec::new();
        {
            let mut rest = ls;
            let mut c0 = 0;
            while c0 < w {
                let c1 = (c0 + p.panel).min(w);
                let (mine, tail) = std::mem::take(&mut rest).split_at_mut((c1 - c0) * height);
                panels.push((c0, mine));
                rest = tail;
                c0 = c1;
            }
        }
        // right-looking over the panels
        for j in 0..panels.len() {
            let (done, todo) = panels.split_at_mut(j + 1);
            let (c0, panel) = &mut done[j];
            let c0 = *c0;
            let pw = panel.len() / height;
            let pm = MatMut::from_column_major_slice_mut(&mut **panel, height, pw);
            let (_, pm) = pm.split_at_row_mut(c0);
            let (mut diag, below) = pm.split_at_row_mut(pw);
            let ok = SCRATCH.with(|cell| {
                let mut cell = cell.borrow_mut();
                let sc = cell.get_or_insert_with(Scratch::default);
                sc.reserve(p);
                cholesky_in_place(
                    diag.rb_mut(),
                    LltRegularization::default(),
                    Par::Seq,
                    MemStack::new(&mut sc.stack),
                    Default::default(),
                )
                .map_err(
                    |faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }| {
                        index
                    },
                )
            });
            if let Err(index) = ok {
                self.fail(s, b + c0 + index);
                return;
            }
            let diag = diag.rb();
            // the rows below the panel's diagonal block, in fixed row blocks
            let mut blocks = Vec::new();
            let mut rest = below;
            while rest.nrows() > 0 {
                let r = rest.nrows().min(ROW_BLOCK);
                let (mine, tail) = rest.split_at_row_mut(r);
                blocks.push(mine);
                rest = tail;
            }
            let solve = |blk: MatMut<'_, f64>| {
                solve_lower_triangular_in_place(diag, blk.transpose_mut(), Par::Seq);
            };
            if self.threads > 1 {
                blocks.into_par_iter().for_each(solve);
            } else {
                blocks.into_iter().for_each(solve);
            }
            // update the later panels with this one
            let lj = MatRef::from_column_major_slice(&**panel, height, pw);
            let update_later = |(k0, later): &mut (usize, &mut [f64])| {
                let k0 = *k0;
                let kw = later.len() / height;
                let dst = MatMut::from_column_major_slice_mut(&mut **later, height, kw);
                let (_, dst) = dst.split_at_row_mut(k0);
                let (dtop, dbot) = dst.split_at_row_mut(kw);
                let lk = lj.subrows(k0, kw);
                matmul(
                    dtop,
                    BlockStructure::TriangularLower,
                    Accum::Add,
                    lk,
                    BlockStructure::Rectangular,
                    lk.transpose(),
                    BlockStructure::Rectangular,
                    -1.0,
                    Par::Seq,
                );
                if height > k0 + kw {
                    matmul(
                        dbot,
                        BlockStructure::Rectangular,
                        Accum::Add,
                        lj.subrows(k0 + kw, height - k0 - kw),
                        BlockStructure::Rectangular,
                        lk.transpose(),
                        BlockStructure::Rectangular,
                        -1.0,
                        Par::Seq,
                    );
                }
            };
            if self.threads > 1 {
                todo.par_iter_mut().for_each(update_later);
            } else {
                todo.iter_mut().for_each(update_later);
            }
        }
    }
}

impl Scratch {
    /// Grows the buffers to what the plan's supernodes need.
    fn reserve(&mut self, p: &TreePlan) {
        if self.local.len() < p.n {
            self.local.resize(p.n, usize::MAX);
        }
        if self.update.len() < p.max_update {
            self.update.resize(p.max_update, 0.0);
        }
        if self.stack_width < p.widest {
            self.stack = MemBuffer::new(cholesky_in_place_scratch::<f64>(
                p.widest,
                Par::Seq,
                Default::default(),
            ));
            self.stack_width = p.widest;
        }
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch {
            local: Vec::new(),
            update: Vec::new(),
            rel: Vec::new(),
            stack: MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            stack_width: 0,
        }
    }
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::solver::{DOF, Solver};
    use oddflow_geometry::SplitMix64;

    /// A contact network like a dense suspension's: `n` discs at random in a periodic
    /// square at area fraction ~0.7, every pair closer than 1.45 diameters listed (about six partners each).
    pub(crate) fn network(n: usize, seed: u64) -> Vec<(usize, usize)> {
        let mut rng = SplitMix64::new(seed);
        let side = (n as f64 * std::f64::consts::PI / 0.7).sqrt();
        let x: Vec<[f64; 2]> = (0..n)
            .map(|_| [rng.uniform() * side, rng.uniform() * side])
            .collect();
        let mut pairs = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let mut d2 = 0.0;
                for a in 0..2 {
                    let mut d = (x[i][a] - x[j][a]).abs();
                    d = d.min(side - d);
                    d2 += d * d;
                }
                if d2 < 2.9 * 2.9 {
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
                let mut plan =
                    TreePlan::new(s.symbolic().expect("analysed"), s.col_ptr(), s.row_idx())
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
}

#[cfg(test)]
mod timing {
    use super::tests::*;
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

#[cfg(test)]
mod bits {
    use super::tests::*;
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
