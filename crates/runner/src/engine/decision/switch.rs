//! The one [`engage`] / [`release`] that every decision path uses when teeth engage or let
//! go (the lagged decision, the consistent decision and its hold, the unload of the rules
//! that hold until their spring unloads), with the bookkeeping of engagement episodes.

use super::super::stats::Episodes;
use oddflow_contact::ContactState;

/// When a transition happens: the step and strain reached, whether they lie in the
/// averaging window, and whether the law tracks engagement episodes (switching laws).
#[derive(Clone, Copy, Debug)]
pub(in crate::engine) struct Clock {
    pub(in crate::engine) step: u64,
    pub(in crate::engine) strain: f64,
    pub(in crate::engine) in_window: bool,
    pub(in crate::engine) episodes: bool,
}

/// The teeth of contact `c` engage with stretch `stretch`: a new engagement episode
/// starts at the clock's step.
#[inline]
pub(in crate::engine) fn engage(c: &mut ContactState, stretch: f64, at: Clock) {
    if at.episodes {
        c.engaged_step = at.step;
        c.engaged_strain = at.strain;
    }
    c.stuck = true;
    c.stretch = stretch;
}

/// The teeth of contact `c` let go, keeping `stretch`: its engagement episode ends and is
/// counted in `stats` when inside the averaging window.
#[inline]
pub(in crate::engine) fn release(
    c: &mut ContactState,
    stretch: f64,
    at: Clock,
    stats: &mut Episodes,
) {
    if at.episodes && at.in_window {
        stats.end(c, at.step, at.strain);
    }
    c.stuck = false;
    c.stretch = stretch;
}
