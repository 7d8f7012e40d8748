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

mod kernel;
mod panels;
mod plan;
mod schedule;
mod solve;
#[cfg(test)]
pub(crate) mod tests;
#[cfg(test)]
mod throughput;

pub(crate) use plan::TreePlan;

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
/// Supernodes and descendants up to this width (the default of a plan's `small`) run
/// their dense work in the plain loops of `kernel::panel_cholesky` and
/// `kernel::small_update`, which beat the general kernels on blocks this narrow; wider
/// ones take faer's.
pub(crate) const SMALL: usize = 16;
/// The widest `small` a plan may take (the loops' fixed buffers).
pub(crate) const SMALL_MAX: usize = 64;
