//! The release of the rules whose teeth hold until their spring unloads
//! ([`Rule::releases_on_unload`]): engaged teeth let go once the spring has unloaded,
//! χ·ξ < 0, and the surfaces move with them, χ·slip ≤ 0. Taken as each stretch advances,
//! never by the hold.
//!
//! [`Rule::releases_on_unload`]: crate::scene::Rule::releases_on_unload

use super::super::Engine;
use super::switch::{Clock, release};
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw};

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Whether engaged teeth let go when their spring unloads (switching laws under the
    /// rules that hold until then).
    #[inline]
    pub(in crate::engine) fn releases_on_unload(&self) -> bool {
        F::SWITCHING && self.rule.releases_on_unload()
    }

    /// Lets go of engaged contact `c`, whose stretch has just advanced with `slip`, when
    /// its spring has unloaded; free teeth keep what their own friction holds (capped at
    /// the new gap when contacts are updated).
    #[inline]
    pub(in crate::engine) fn release_if_unloaded(
        &mut self,
        c: &mut ContactState,
        slip: f64,
        clock: Clock,
    ) {
        if c.stuck && F::decision(c.stretch) < 0.0 && F::decision(slip) <= 0.0 {
            let keep = self.switch_stretch(c);
            release(c, keep, clock, &mut self.st.engagement.episodes);
        }
    }
}
