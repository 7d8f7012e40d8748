//! The decision of numerics revision 1 ([`Events::Lagged`]): taken where contacts form and
//! break, after the step, with the velocities the step was taken with, so an engaged
//! contact whose own spring reverses its motion lets go one step late (docs/physics.md
//! §6.2). Laws that do not switch pass here too, and always stick.
//!
//! [`Events::Lagged`]: crate::scene::Events::Lagged

use super::super::Background;
use super::super::Engine;
use super::super::assembly::relative_motion;
use super::switch::{Clock, engage, release};
use oddflow_boundary::{Boundary, PairImage};
use oddflow_contact::{ContactState, FrictionLaw};
use oddflow_geometry::PairGeometry;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Decides contact `c` of pair `pr` (geometry `g`, in contact) on the centres' motion
    /// under `vel`: a new contact forms free and unloaded, then its teeth engage or let go
    /// from zero stretch as the law says.
    #[allow(clippy::too_many_arguments)]
    pub(in crate::engine) fn decide_lagged(
        &mut self,
        c: &mut ContactState,
        g: &PairGeometry,
        pr: PairImage,
        vel: &[f64],
        bg: Background,
        clock: Clock,
    ) {
        let (_, w) = relative_motion(g, vel, pr.i as usize, pr.j as usize, bg);
        let was = c.active && c.stuck;
        let stuck = F::sticks(w, was);
        if !c.active {
            // formed: free and unloaded until its teeth engage
            c.active = true;
            c.stuck = false;
            c.stretch = 0.0;
        }
        if stuck && !was {
            engage(c, 0.0, clock);
        } else if was && !stuck {
            release(c, 0.0, clock, &mut self.st.engagement.episodes);
        }
    }
}
