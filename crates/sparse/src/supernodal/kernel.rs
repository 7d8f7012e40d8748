//! The sequential work of one supernode: its stored entries, the updates of its
//! descendants (in increasing order), then the dense factorisation of its diagonal block
//! and the solve for the rows below it; and the dense kernels that the panel path shares.

use std::cell::RefCell;
use std::sync::atomic::Ordering;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltError, LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::matmul::triangular::{BlockStructure, matmul};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::*;
use faer::{Accum, MatMut, MatRef, Par};

use super::SMALL_MAX;
use super::plan::TreePlan;
use super::schedule::Ctx;

/// Per-thread buffers of the supernode work.
struct Scratch {
    /// Row map of the current supernode's pattern (`usize::MAX` off it).
    local: Vec<usize>,
    /// One descendant's update.
    update: Vec<f64>,
    /// The places of a descendant's rows in the current supernode's block.
    rel: Vec<usize>,
    /// Four columns of a narrow descendant's update.
    block: Vec<f64>,
    /// The dense Cholesky's scratch, and the widest block it serves.
    stack: MemBuffer,
    stack_width: usize,
}

thread_local! {
    static SCRATCH: RefCell<Option<Scratch>> = const { RefCell::new(None) };
}

/// Runs `f` with this thread's scratch, grown to what `p` needs. The scratch leaves its
/// thread-local slot while in use, so that nothing borrowed is held across a parallel call.
fn with_scratch<R>(p: &TreePlan, f: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut scratch = SCRATCH
        .with(|cell| cell.borrow_mut().take())
        .unwrap_or_default();
    scratch.reserve(p);
    let out = f(&mut scratch);
    SCRATCH.with(|cell| *cell.borrow_mut() = Some(scratch));
    out
}

impl Scratch {
    /// Grows the buffers to what the plan's supernodes need.
    fn reserve(&mut self, p: &TreePlan) {
        if self.local.len() < p.n {
            self.local.resize(p.n, usize::MAX);
        }
        if self.block.len() < 4 * p.n {
            self.block.resize(4 * p.n, 0.0);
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
            block: Vec::new(),
            stack: MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            stack_width: 0,
        }
    }
}

/// Rows of one block of the plain loops: accumulators for `ROWS` rows (× 4 columns in the
/// update) stay in registers while the sum runs over the columns of the descendant.
const ROWS: usize = 8;

/// The Cholesky factorisation in place of a supernode's whole block: `a` holds `w`
/// (≤ [`SMALL_MAX`]) columns of `h` rows (column-major), the lower triangle of the diagonal
/// block on top and the rows below it under it. Column by column (left-looking): every
/// entry of column j from row j down takes Σ_{k<j} L_ik L_jk, summed in increasing k, then
/// the column is divided by the square root of its pivot. The error is the index of a
/// non-positive (or NaN) pivot.
#[inline(always)]
pub(super) fn panel_cholesky(a: &mut [f64], h: usize, w: usize) -> Result<(), usize> {
    let mut coef = [0.0f64; SMALL_MAX];
    for j in 0..w {
        let (left, right) = a.split_at_mut(j * h);
        let cj = &mut right[j..h];
        let n = h - j;
        for (k, c) in coef[..j].iter_mut().enumerate() {
            *c = left[k * h + j];
        }
        let mut i = 0;
        while i + ROWS <= n {
            let mut acc = [0.0f64; ROWS];
            for (k, &c) in coef[..j].iter().enumerate() {
                let y = &left[k * h + j + i..k * h + j + i + ROWS];
                for r in 0..ROWS {
                    acc[r] += y[r] * c;
                }
            }
            for r in 0..ROWS {
                cj[i + r] -= acc[r];
            }
            i += ROWS;
        }
        while i < n {
            let mut acc = 0.0;
            for (k, &c) in coef[..j].iter().enumerate() {
                acc += left[k * h + j + i] * c;
            }
            cj[i] -= acc;
            i += 1;
        }
        let d = cj[0];
        if !(d > 0.0) {
            return Err(j);
        }
        let d = d.sqrt();
        cj[0] = d;
        let inv = 1.0 / d;
        for x in &mut cj[1..] {
            *x *= inv;
        }
    }
    Ok(())
}

/// Subtracts a narrow descendant's update from supernode block `ls` (`height` rows),
/// straight through the row map `rel`: `ld` holds the descendant's final block, `dw`
/// (≤ [`SMALL_MAX`]) columns of `ldh` rows, whose rows from `first` on (`rel.len()` of them)
/// meet the supernode, the first `mid` of them in its columns. Four columns at a time,
/// entry (i, jj) of the update is Σ_k ld[first + i, k]·ld[first + jj, k], summed in
/// increasing k into `tmp` (at least 4 × `rel.len()` long), then scattered.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn small_update(
    ld: &[f64],
    ldh: usize,
    dw: usize,
    first: usize,
    mid: usize,
    rel: &[usize],
    ls: &mut [f64],
    height: usize,
    tmp: &mut [f64],
) {
    let below = rel.len();
    let mut a = [[0.0f64; 4]; SMALL_MAX];
    let mut jb = 0;
    while jb < mid {
        let nc = (mid - jb).min(4);
        let rows = below - jb;
        for (k, ak) in a[..dw].iter_mut().enumerate() {
            for (c, x) in ak.iter_mut().enumerate() {
                *x = if c < nc {
                    ld[k * ldh + first + jb + c]
                } else {
                    0.0
                };
            }
        }
        let t = &mut tmp[..4 * rows];
        let top = first + jb;
        let mut i = 0;
        while i + ROWS <= rows {
            let mut acc = [[0.0f64; ROWS]; 4];
            for (k, ak) in a[..dw].iter().enumerate() {
                let y = &ld[k * ldh + top + i..k * ldh + top + i + ROWS];
                for c in 0..4 {
                    for r in 0..ROWS {
                        acc[c][r] += y[r] * ak[c];
                    }
                }
            }
            for (c, accc) in acc.iter().enumerate() {
                t[c * rows + i..c * rows + i + ROWS].copy_from_slice(accc);
            }
            i += ROWS;
        }
        while i < rows {
            let mut acc = [0.0f64; 4];
            for (k, ak) in a[..dw].iter().enumerate() {
                let y = ld[k * ldh + top + i];
                for c in 0..4 {
                    acc[c] += y * ak[c];
                }
            }
            for (c, &v) in acc.iter().enumerate() {
                t[c * rows + i] = v;
            }
            i += 1;
        }
        for c in 0..nc {
            let col = &mut ls[rel[jb + c] * height..(rel[jb + c] + 1) * height];
            let tc = &t[c * rows + c..(c + 1) * rows];
            for (&row, &v) in rel[jb + c..].iter().zip(tc) {
                col[row] -= v;
            }
        }
        jb += 4;
    }
}

/// `dst ← accum(dst, alpha · src · topᵀ)`, where `top` is the first `dst.ncols()` rows of
/// `src`: the lower triangle of the square top of `dst`, then the rows below it.
pub(super) fn lower_product(dst: MatMut<'_, f64>, src: MatRef<'_, f64>, accum: Accum, alpha: f64) {
    let (m, w) = (dst.nrows(), dst.ncols());
    let top = src.subrows(0, w);
    let (dtop, dbot) = dst.split_at_row_mut(w);
    matmul(
        dtop,
        BlockStructure::TriangularLower,
        accum,
        top,
        BlockStructure::Rectangular,
        top.transpose(),
        BlockStructure::Rectangular,
        alpha,
        Par::Seq,
    );
    if m > w {
        matmul(
            dbot,
            BlockStructure::Rectangular,
            accum,
            src.subrows(w, m - w),
            BlockStructure::Rectangular,
            top.transpose(),
            BlockStructure::Rectangular,
            alpha,
            Par::Seq,
        );
    }
}

/// The dense Cholesky factorisation, in place, of the lower triangle of `diag` with this
/// thread's scratch; the error is the index of a non-positive pivot.
pub(super) fn dense_cholesky(p: &TreePlan, diag: MatMut<'_, f64>) -> Result<(), usize> {
    with_scratch(p, |sc| {
        cholesky_in_place(
            diag,
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut sc.stack),
            Default::default(),
        )
    })
    .map(|_| ())
    .map_err(|LltError::NonPositivePivot { index }| index)
}

/// Solves `x · Lᵀ = below` in place, L the lower triangle of a factorised diagonal block
/// `diag` and `below` the rows under it.
pub(super) fn solve_below(diag: MatRef<'_, f64>, below: MatMut<'_, f64>) {
    solve_lower_triangular_in_place(diag, below.transpose_mut(), Par::Seq);
}

impl Ctx<'_> {
    /// The left-looking work of supernode s.
    /// `parts` holds the blocks of a run of the postorder, from place `base`, that includes
    /// s and all its descendants.
    pub(super) fn supernode(&self, s: usize, parts: &mut [&mut [f64]], base: usize) {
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
        let height = w + p.row_ptr[s + 1] - p.row_ptr[s];
        let v0 = p.val_ptr[s];
        let (head, tail) = parts.split_at_mut(p.post_pos[s] - base);
        let ls = &mut *tail[0];
        ls.fill(0.0);
        for &(dst, src) in &p.init[p.init_ptr[s]..p.init_ptr[s + 1]] {
            ls[dst - v0] = self.values[src];
        }
        let big = p.own_flops[s] >= p.big_flops && w >= 2 * p.panel;
        // the plain loops of narrow blocks, compiled for the widest vector unit the
        // processor has (no fused multiply-add: the same bits on any x86-64)
        let arch = pulp::Arch::new();
        if !big && w <= p.small {
            let failed = arch.dispatch(|| {
                with_scratch(p, |sc| p.gather(s, ls, head, base, sc));
                panel_cholesky(ls, height, w)
            });
            if let Err(index) = failed {
                self.fail(s, b + index);
            }
            return;
        }
        arch.dispatch(|| with_scratch(p, |sc| p.gather(s, ls, head, base, sc)));
        if big {
            self.panels(s, ls);
            return;
        }
        let lsm = MatMut::from_column_major_slice_mut(&mut *ls, height, w);
        let (mut top, bot) = lsm.split_at_row_mut(w);
        match dense_cholesky(p, top.rb_mut()) {
            Ok(()) => solve_below(top.rb(), bot),
            Err(index) => self.fail(s, b + index),
        }
    }
}

impl TreePlan {
    /// Subtracts from s's block `ls` the updates of the descendants whose rows meet s's
    /// columns, in increasing order. `done` holds the blocks of the run of the postorder
    /// before s, from place `base`, which includes s's descendants.
    #[inline(always)]
    fn gather(&self, s: usize, ls: &mut [f64], done: &[&mut [f64]], base: usize, sc: &mut Scratch) {
        let w = self.end[s] - self.begin[s];
        let pattern = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
        for (i, &r) in pattern.iter().enumerate() {
            sc.local[r] = w + i;
        }
        for &d in &self.updaters[self.upd_ptr[s]..self.upd_ptr[s + 1]] {
            // d is a descendant of s: its values are final and precede s's
            self.update(s, d, &done[self.post_pos[d] - base], ls, sc);
        }
        for &r in pattern {
            sc.local[r] = usize::MAX;
        }
    }

    /// Subtracts descendant d's update, from its final block `ld`, from s's block `ls`,
    /// through the row map of s's pattern in `sc.local`.
    #[inline(always)]
    fn update(&self, s: usize, d: usize, ld: &[f64], ls: &mut [f64], sc: &mut Scratch) {
        let (b, e) = (self.begin[s], self.end[s]);
        let height = e - b + self.row_ptr[s + 1] - self.row_ptr[s];
        let dw = self.end[d] - self.begin[d];
        let dpat = &self.rows[self.row_ptr[d]..self.row_ptr[d + 1]];
        let raw = ld;
        let ld = MatRef::from_column_major_slice(ld, dw + dpat.len(), dw);
        let start = dpat.partition_point(|&r| r < b);
        let mid = dpat[start..].partition_point(|&r| r < e);
        let below = dpat.len() - start;
        let dst = &dpat[start..];
        let rel = &mut sc.rel;
        rel.clear();
        rel.extend(dst.iter().map(|&r| if r < e { r - b } else { sc.local[r] }));
        if dw <= self.small {
            let first = dw + start;
            small_update(
                raw,
                dw + dpat.len(),
                dw,
                first,
                mid,
                rel,
                ls,
                height,
                &mut sc.block,
            );
            return;
        }
        let bot = ld.subrows(dw + start, below);
        let upd = &mut sc.update[..below * mid];
        lower_product(
            MatMut::from_column_major_slice_mut(&mut *upd, below, mid),
            bot,
            Accum::Replace,
            1.0,
        );
        for jj in 0..mid {
            let c = rel[jj];
            let col = &mut ls[c * height..(c + 1) * height];
            let u = &upd[jj * below..(jj + 1) * below];
            for (&row, &v) in rel[jj..].iter().zip(&u[jj..]) {
                col[row] -= v;
            }
        }
    }
}
