//! Contact transitions: formation and breaking at the new positions, where the lagged
//! decision of revision 1 is taken ([`decision`](super::decision)), and the clock and the
//! stretch kept that every switch uses.
//!
//! What a released contact keeps of its stretch depends on the path, and each caller says
//! it: a contact the hold lets go keeps the part inside its free teeth's Coulomb cone now
//! ([`Engine::free_stretch`]); one that switches by its decision or unloads keeps its whole
//! stretch with free friction and none without ([`Engine::switch_stretch`]), capped at the
//! new gap by [`Engine::update_contacts`].

use super::Engine;
use super::decision::{Clock, release};
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw, coulomb_cap};

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The clock of a transition at the current step.
    #[inline]
    pub(super) fn clock(&self) -> Clock {
        Clock {
            step: self.st.steps,
            strain: self.st.strain,
            in_window: self.in_window(),
            episodes: F::SWITCHING,
        }
    }

    /// Stretch a contact keeps when its teeth switch by decision or unload: all of it with
    /// free friction (the Coulomb cap at the new gap then bounds it), none without.
    #[inline]
    pub(super) fn switch_stretch(&self, c: &ContactState) -> f64 {
        if self.mu_free == 0.0 { 0.0 } else { c.stretch }
    }

    /// The contact states of the pair list just rebuilt: each listed pair keeps the state it
    /// had in the old list (by pair identity; both lists are sorted by (i, j)), a new pair
    /// starts apart.
    pub(super) fn carry_contacts(&mut self) {
        std::mem::swap(&mut self.old_contacts, &mut self.st.contacts);
        let (old_pairs, old_states) = (&self.old_pairs, &self.old_contacts);
        self.st.contacts.clear();
        let mut k = 0;
        for p in &self.st.pairs {
            while k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) < (p.i, p.j) {
                k += 1;
            }
            let carried = k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) == (p.i, p.j);
            self.st.contacts.push(if carried {
                old_states[k]
            } else {
                ContactState::default()
            });
        }
    }

    /// Contact formation and breaking at the new positions. With [`Events::Lagged`](crate::scene::Events::Lagged) the
    /// ratchet rule is applied here with the velocities of the step just taken (`vel`,
    /// solved at the start of the step); with the consistent decisions a new contact starts
    /// free and the next step's solve decides.
    pub(super) fn update_contacts(&mut self, vel: &[f64]) {
        let h = self.st.cell.basis();
        self.counters.transitions.resume();
        // the cell has advanced: the flow it imposes now
        let bg = self.background();
        let consistent = self.scene.numerics.events.consistent();
        let clock = self.clock();
        if F::TANGENTIAL && clock.in_window {
            self.st.engagement.window_steps += 1;
        }
        for k in 0..self.st.pairs.len() {
            let pr = self.st.pairs[k];
            let g = self.geometry(h, &pr);
            let mut c = self.st.contacts[k];
            if g.gap > 0.0 {
                if c.active && c.stuck {
                    release(&mut c, 0.0, clock, &mut self.st.engagement.episodes);
                }
                c = ContactState::default();
            } else if F::SWITCHING && consistent {
                if !c.active {
                    c = ContactState {
                        active: true,
                        ..ContactState::default()
                    };
                }
            } else if F::TANGENTIAL {
                self.decide_lagged(&mut c, &g, pr, vel, bg, clock);
            } else {
                c.active = true;
            }
            if F::TANGENTIAL && c.active {
                let mu = if c.stuck { self.mu_lock } else { self.mu_free };
                coulomb_cap(&mut c, mu, g.gap, &self.contact);
            }
            self.st.contacts[k] = c;
        }
        self.counters.transitions.pause();
    }
}
