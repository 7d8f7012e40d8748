//! The schedule of a factorisation over the elimination tree: every supernode's block is
//! cut out of the factor's values in postorder, so that each subtree owns a consecutive
//! run of them; independent subtrees run as rayon tasks, small ones whole on one thread;
//! the first failed pivot is reported the same on any thread count.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::plan::TreePlan;

/// What the supernodes of one factorisation share.
pub(super) struct Ctx<'a> {
    pub(super) plan: &'a TreePlan,
    pub(super) values: &'a [f64],
    failed: &'a Mutex<Option<usize>>,
    /// Supernodes that failed or lie above one that did (skipped): which ones does not
    /// depend on the thread count, so neither does the column an error names.
    pub(super) bad: Vec<AtomicBool>,
    pub(super) threads: usize,
}

impl TreePlan {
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
        let ctx = Ctx::new(self, values, &failed, threads);
        let mut parts = self.blocks_in_postorder(l);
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

    /// The sequential factorisation of [`TreePlan::factorise`] with each supernode's work
    /// timed: seconds per supernode (benchmarks of the dense kernels' throughput).
    #[cfg(test)]
    pub(crate) fn factorise_timed(&self, values: &[f64], l: &mut [f64]) -> Vec<f64> {
        let failed: Mutex<Option<usize>> = Mutex::new(None);
        let ctx = Ctx::new(self, values, &failed, 1);
        let mut parts = self.blocks_in_postorder(l);
        let mut seconds = vec![0.0; self.begin.len()];
        for &k in &self.post {
            let t = std::time::Instant::now();
            ctx.supernode(k, &mut parts, 0);
            seconds[k] = t.elapsed().as_secs_f64();
        }
        seconds
    }

    /// Every supernode's block of the factor's values `l`, in postorder: each subtree is
    /// then a consecutive run.
    fn blocks_in_postorder<'v>(&self, l: &'v mut [f64]) -> Vec<&'v mut [f64]> {
        let mut blocks: Vec<Option<&mut [f64]>> = Vec::with_capacity(self.begin.len());
        let mut rest = l;
        for k in 0..self.begin.len() {
            let (mine, tail) = rest.split_at_mut(self.val_ptr[k + 1] - self.val_ptr[k]);
            blocks.push(Some(mine));
            rest = tail;
        }
        self.post
            .iter()
            .map(|&k| blocks[k].take().expect("each supernode once"))
            .collect()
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

impl<'a> Ctx<'a> {
    /// The context of one factorisation of `values` by `plan` on `threads` threads, with
    /// no supernode failed yet.
    fn new(
        plan: &'a TreePlan,
        values: &'a [f64],
        failed: &'a Mutex<Option<usize>>,
        threads: usize,
    ) -> Self {
        Ctx {
            plan,
            values,
            failed,
            bad: (0..plan.begin.len())
                .map(|_| AtomicBool::new(false))
                .collect(),
            threads,
        }
    }

    /// Records a non-positive pivot of supernode s at column `col` (the smallest one, if
    /// several).
    pub(super) fn fail(&self, s: usize, col: usize) {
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
}
