//! The dense factorisation of a wide supernode, once its descendants' updates are in:
//! right-looking and blocked over column panels, each step's row-block solves and
//! later-panel updates in parallel. The panels and row blocks are fixed by the plan, so
//! every entry sees the same operations in the same order on any number of threads.

use faer::reborrow::*;
use faer::{Accum, MatMut, MatRef};
use rayon::prelude::*;

use super::ROW_BLOCK;
use super::kernel::{dense_cholesky, lower_product, solve_below};
use super::schedule::Ctx;

/// A panel: its first column in the supernode, and its columns' values (column-major,
/// the supernode's full height).
type Panel<'a> = (usize, &'a mut [f64]);

impl Ctx<'_> {
    /// Factorises supernode s, whose block `ls` holds its descendants' updates, panel by
    /// panel.
    pub(super) fn panels(&self, s: usize, ls: &mut [f64]) {
        let p = self.plan;
        let w = p.end[s] - p.begin[s];
        let height = w + p.row_ptr[s + 1] - p.row_ptr[s];
        let mut panels = column_panels(ls, height, w, p.panel);
        // right-looking over the panels
        for j in 0..panels.len() {
            let (done, todo) = panels.split_at_mut(j + 1);
            let (c0, panel) = &mut done[j];
            let c0 = *c0;
            if let Err(index) = self.factor_panel(c0, panel, height) {
                self.fail(s, p.begin[s] + c0 + index);
                return;
            }
            let lj = MatRef::from_column_major_slice(&**panel, height, panel.len() / height);
            self.update_later(lj, todo, height);
        }
    }

    /// Factorises the diagonal block of the panel whose first column is `c0`, then solves
    /// for the rows below it in fixed row blocks; the error is the index, in the panel, of
    /// a non-positive pivot.
    fn factor_panel(&self, c0: usize, panel: &mut [f64], height: usize) -> Result<(), usize> {
        let pw = panel.len() / height;
        let pm = MatMut::from_column_major_slice_mut(panel, height, pw);
        let (_, pm) = pm.split_at_row_mut(c0);
        let (mut diag, below) = pm.split_at_row_mut(pw);
        dense_cholesky(self.plan, diag.rb_mut())?;
        let diag = diag.rb();
        let solve = |blk: MatMut<'_, f64>| solve_below(diag, blk);
        if self.threads > 1 {
            row_blocks(below).into_par_iter().for_each(solve);
        } else {
            row_blocks(below).into_iter().for_each(solve);
        }
        Ok(())
    }

    /// Updates the later panels `todo` with the factorised panel `lj`.
    fn update_later(&self, lj: MatRef<'_, f64>, todo: &mut [Panel<'_>], height: usize) {
        let update = |(k0, later): &mut Panel<'_>| {
            let k0 = *k0;
            let kw = later.len() / height;
            let dst = MatMut::from_column_major_slice_mut(&mut **later, height, kw);
            let (_, dst) = dst.split_at_row_mut(k0);
            lower_product(dst, lj.subrows(k0, height - k0), Accum::Add, -1.0);
        };
        if self.threads > 1 {
            todo.par_iter_mut().for_each(update);
        } else {
            todo.iter_mut().for_each(update);
        }
    }
}

/// The panels of `panel` columns (the last one narrower) of a supernode of width `w`
/// whose values are `ls`, column-major with `height` rows.
fn column_panels(ls: &mut [f64], height: usize, w: usize, panel: usize) -> Vec<Panel<'_>> {
    let mut panels = Vec::new();
    let mut rest = ls;
    let mut c0 = 0;
    while c0 < w {
        let c1 = (c0 + panel).min(w);
        let (mine, tail) = std::mem::take(&mut rest).split_at_mut((c1 - c0) * height);
        panels.push((c0, mine));
        rest = tail;
        c0 = c1;
    }
    panels
}

/// `below` cut into blocks of [`ROW_BLOCK`] rows (the last one shorter).
fn row_blocks(below: MatMut<'_, f64>) -> Vec<MatMut<'_, f64>> {
    let mut blocks = Vec::new();
    let mut rest = below;
    while rest.nrows() > 0 {
        let r = rest.nrows().min(ROW_BLOCK);
        let (mine, tail) = rest.split_at_row_mut(r);
        blocks.push(mine);
        rest = tail;
    }
    blocks
}
