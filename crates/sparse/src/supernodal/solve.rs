//! The triangular solves with one right side, L y = b then Lᵀ x = y, over the supernodes
//! of the factor in faer's layout: the forward pass in increasing column order (a child's
//! columns precede its parent's), the backward pass in decreasing order. Each supernode's
//! diagonal block is substituted column by column; the rows below it are one dense
//! product, scattered into (forward) or gathered from (backward) the right side. The
//! plain loops run on the widest vector unit the processor has, without fused
//! multiply-add, so the bits are the same on any x86-64; the order of every sum is fixed,
//! so they do not depend on anything else either.

use super::plan::TreePlan;

impl TreePlan {
    /// Solves L Lᵀ x = b in place (`x` holds b on entry, in the factor's order), with the
    /// factor `l` in faer's supernodal layout; `scratch` holds at least as many values as
    /// the longest row pattern below a supernode.
    pub(crate) fn solve_in_place(&self, l: &[f64], x: &mut [f64], scratch: &mut Vec<f64>) {
        let longest = (0..self.begin.len())
            .map(|s| self.row_ptr[s + 1] - self.row_ptr[s])
            .max()
            .unwrap_or(0);
        if scratch.len() < longest {
            scratch.resize(longest, 0.0);
        }
        pulp::Arch::new().dispatch(|| {
            self.forward(l, x, scratch);
            self.backward(l, x, scratch);
        });
    }

    /// L y = b.
    #[inline(always)]
    fn forward(&self, l: &[f64], x: &mut [f64], t: &mut [f64]) {
        for s in 0..self.begin.len() {
            let (b, e) = (self.begin[s], self.end[s]);
            let w = e - b;
            let rows = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
            let h = w + rows.len();
            let blk = &l[self.val_ptr[s]..self.val_ptr[s + 1]];
            for c in 0..w {
                let col = &blk[c * h..(c + 1) * h];
                let xc = x[b + c] / col[c];
                x[b + c] = xc;
                for (r, &v) in col[c + 1..w].iter().enumerate() {
                    x[b + c + 1 + r] -= v * xc;
                }
            }
            let t = &mut t[..rows.len()];
            t.fill(0.0);
            for c in 0..w {
                let xc = x[b + c];
                for (ti, &v) in t.iter_mut().zip(&blk[c * h + w..(c + 1) * h]) {
                    *ti += v * xc;
                }
            }
            for (&row, &v) in rows.iter().zip(t.iter()) {
                x[row] -= v;
            }
        }
    }

    /// Lᵀ x = y.
    #[inline(always)]
    fn backward(&self, l: &[f64], x: &mut [f64], t: &mut [f64]) {
        for s in (0..self.begin.len()).rev() {
            let (b, e) = (self.begin[s], self.end[s]);
            let w = e - b;
            let rows = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
            let h = w + rows.len();
            let blk = &l[self.val_ptr[s]..self.val_ptr[s + 1]];
            let t = &mut t[..rows.len()];
            for (ti, &row) in t.iter_mut().zip(rows) {
                *ti = x[row];
            }
            for c in (0..w).rev() {
                let col = &blk[c * h..(c + 1) * h];
                let mut sum = 0.0;
                for (&v, &ti) in col[w..].iter().zip(t.iter()) {
                    sum += v * ti;
                }
                for (r, &v) in col[c + 1..w].iter().enumerate() {
                    sum += v * x[b + c + 1 + r];
                }
                x[b + c] = (x[b + c] - sum) / col[c];
            }
        }
    }
}
