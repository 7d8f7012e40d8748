//! The simulation of one scene, generic over the cell (`B`) and the friction law (`F`), so
//! that the choices made once per scene cost nothing per step: smooth particles carry no
//! tangential state, the ratchet rule is compiled only into ratchet scenes, and the
//! Kraynik–Reinelt cell never does Lees–Edwards bookkeeping.
//!
//! One Euler step (docs/physics.md §3, §6): assemble R = drag + Σ pair blocks (lubrication,
//! or the frozen dashpot for contacts), the right side G̃:E∞ + spring forces, factorise and
//! solve for the velocities relative to the flow, move the particles, integrate the
//! tangential stretches, advance the cell, update contact states, and rebuild the neighbour
//! list (and the matrix pattern with its symbolic analysis) only when a particle may have
//! moved half the skin or the cell basis was recombined.
//!
//! The rooms, each owning the fields it writes:
//! - [`step`]: the step driver (the order of the phases) and the solution it passes on;
//! - [`control`]: the step controls by the pair rates (numerics revision 3), by the
//!   step's error (revision 4) and by the stress's error (revision 5, the default), and
//!   what they carry from step to step (`last_speed`, `control`);
//! - [`neighbours`]: the pair list, when to rebuild it, the cell and the clock (`pairs`,
//!   `cell`, `strain`, `steps`, `drift`, `affine_since`);
//! - [`assembly`]: the pair terms, the spring linearisation, the matrix pattern, assembly
//!   and the solve (`solver`), whose result is a [`Solution`] the step passes on;
//! - [`decision`]: when ratchet teeth engage and let go, every event mode (lagged,
//!   consistent, refined), the hold on the switching surface with its box problem, and
//!   the unload release (`hold`; the teeth of each contact; the engagement episodes and
//!   the hold's counts);
//! - [`transitions`]: contact formation and breaking, and the contact list carried over a
//!   rebuild (`contacts` as a list, `old_contacts`, the window's steps);
//! - [`integrate`]: moving particles (`positions`, also wrapped into the cell when the
//!   list is rebuilt), advancing stretches, the midpoint corrector (`midpoint`,
//!   `saved_stretch`; the stretch of each contact and the slip counts);
//! - [`observe`]: stress samples (`sampler`), contact lists and other read-only views;
//! - [`stats`]: engagement statistics and the phase profile;
//! - [`counters`]: the counts and timers, one part per stage, off unless profiled.
//!
//! A contact's state has three writers, each its own part of it: the decision its teeth
//! (`stuck`, the episode), the integration its spring (`stretch`, `last_slip`), the
//! transitions whether it exists and the Coulomb cap at its new gap; a switch sets the
//! stretch the contact keeps (see [`transitions`]).

mod assembly;
mod control;
mod counters;
mod decision;
mod integrate;
mod neighbours;
mod observe;
mod stats;
mod step;
mod transitions;

pub(crate) use assembly::Solution;
pub(crate) use decision::HOLD_BLOCK;
pub(crate) use stats::thread_cpu_seconds;
pub use stats::{BenchFlags, Engagement, Profile};

use crate::sampling::Sampler;
use crate::scene::{Integrator, Rule, Scene};
use control::ControlMemory;
use decision::HoldBuffers;
use oddflow_boundary::{Boundary, NeighbourGrid, PairImage};
use oddflow_contact::{ContactParams, ContactState, FrictionLaw, dashpot_coefficients};
use oddflow_geometry::{Mat2, Mat2Ext, PairGeometry, Vec2};
use oddflow_sparse::{DOF, Solver};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;

/// The imposed flow as one step reads it: the velocity gradient Γ (u∞ = Γ x) and the
/// background spin Ω∞ of the cell, read once when the step starts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Background {
    pub(crate) gamma: Mat2,
    pub(crate) spin: f64,
}

impl Background {
    /// The flow the cell imposes now.
    #[inline]
    pub(crate) fn of<B: Boundary>(cell: &B) -> Self {
        Background {
            gamma: cell.velocity_gradient(),
            spin: cell.background_spin(),
        }
    }
}

/// Overlap −h (in a) beyond which a run is declared diverged.
pub(crate) const OVERLAP_BOUND: f64 = 0.5;

/// Everything that evolves, as saved in a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct State<B> {
    pub(crate) cell: B,
    pub(crate) positions: Vec<Vec2>,
    pub(crate) pairs: Vec<PairImage>,
    pub(crate) contacts: Vec<ContactState>,
    pub(crate) strain: f64,
    pub(crate) steps: u64,
    pub(crate) drift: Vec<f64>,
    pub(crate) affine_since: f64,
    pub(crate) last_speed: f64,
    pub(crate) sampler: Sampler,
    pub(crate) next_checkpoint: f64,
    pub(crate) next_snapshot: usize,
    /// Frames of the trajectory written so far ([`crate::trajectory`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub(crate) next_frame: u64,
    /// Statistics of frictional contacts over the averaging window ([`Engagement`]).
    #[serde(default)]
    pub(crate) engagement: Engagement,
    /// What the error step control carries from one step to the next ([`control`]).
    #[serde(default, skip_serializing_if = "ControlMemory::is_empty")]
    pub(crate) control: ControlMemory,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl<B> State<B> {
    /// The state at strain 0 of particles at `positions` in `cell`, sampled every
    /// `sample_every` strain with averages from `average_from` (pairs and contacts are
    /// built when the engine starts).
    pub(crate) fn fresh(
        cell: B,
        positions: Vec<Vec2>,
        sample_every: f64,
        average_from: Option<f64>,
    ) -> Self {
        State {
            cell,
            positions,
            pairs: Vec::new(),
            contacts: Vec::new(),
            strain: 0.0,
            steps: 0,
            drift: Vec::new(),
            affine_since: 0.0,
            last_speed: 1.0,
            sampler: Sampler::new(sample_every, average_from),
            next_checkpoint: 0.0,
            next_snapshot: 0,
            next_frame: 0,
            engagement: Engagement::default(),
            control: ControlMemory::default(),
        }
    }
}

/// One scene in memory.
pub(crate) struct Engine<B: Boundary, F: FrictionLaw> {
    pub(crate) scene: Scene,
    pub(crate) radii: Vec<f64>,
    pub(crate) area: f64,
    pub(crate) st: State<B>,
    /// The pair list and contact states before the last rebuild (reused buffers;
    /// [`neighbours`]).
    old_pairs: Vec<PairImage>,
    old_contacts: Vec<ContactState>,
    /// The last solve's result. A step takes it out, solves into it and passes it on to
    /// every phase that reads velocities or the pair geometry, then puts it back; between
    /// steps only its velocities are read (snapshots), its geometry being that of the
    /// positions before the step moved them.
    pub(crate) sol: Solution,
    /// Midpoint positions and stretches at the start of a predictor–corrector step (reused
    /// buffers; [`integrate`]).
    midpoint: Vec<Vec2>,
    saved_stretch: Vec<f64>,
    /// Work space of the consistent decision ([`decision`]).
    hold: HoldBuffers,
    solver: Solver,
    grid: NeighbourGrid,
    contact: ContactParams,
    /// Friction coefficients of engaged (sticking) and free contacts (∞ gear-like, 0
    /// frictionless), and the ratchets' engagement rule.
    mu_lock: f64,
    mu_free: f64,
    rule: Rule,
    dashpot: (f64, f64),
    max_range: f64,
    /// Counts and timers of every stage ([`counters`]).
    pub(crate) counters: counters::Counters,
    pub(crate) flags: BenchFlags,
    _friction: PhantomData<F>,
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// A new engine from an initial state (pairs are rebuilt when the state has none).
    #[cfg(test)]
    pub(crate) fn new(
        scene: &Scene,
        radii: Vec<f64>,
        area: f64,
        st: State<B>,
    ) -> Result<Self, String> {
        Self::with_threads(scene, radii, area, st, 1)
    }

    /// [`Engine::new`] with the numeric factorisation on `threads` rayon tasks.
    pub(crate) fn with_threads(
        scene: &Scene,
        radii: Vec<f64>,
        area: f64,
        mut st: State<B>,
        threads: usize,
    ) -> Result<Self, String> {
        let (kn, kt) = scene.stiffness();
        let (mu_lock, mu_free) = scene.friction_coefficients();
        let n = radii.len();
        let num = &scene.numerics;
        let amax = radii.iter().cloned().fold(0.0, f64::max);
        if st.drift.len() != n {
            st.drift = vec![0.0; n];
        }
        let mut e = Engine {
            scene: scene.clone(),
            area,
            old_pairs: Vec::new(),
            old_contacts: Vec::new(),
            sol: Solution::new(DOF * n),
            midpoint: Vec::new(),
            saved_stretch: Vec::new(),
            hold: HoldBuffers::default(),
            solver: Solver::with_threads(n, threads),
            grid: NeighbourGrid::new(),
            contact: ContactParams { kn, kt },
            mu_lock,
            mu_free,
            rule: scene.rule,
            dashpot: dashpot_coefficients(kn, num.tau_n, num.delta),
            max_range: 2.0 * amax * (1.0 + 0.5 * num.h_max) + num.skin,
            counters: counters::Counters::default(),
            flags: BenchFlags::default(),
            radii,
            st,
            _friction: PhantomData,
        };
        if e.st.pairs.is_empty() && e.st.steps == 0 {
            e.rebuild()?;
            e.with_solution(|e, sol| e.update_contacts(&sol.vel));
        } else {
            e.analyse()?;
        }
        Ok(e)
    }

    /// Runs `f` with the engine's solution taken out, so that `f` can pass it on as a
    /// value while it changes the engine, and puts it back.
    pub(crate) fn with_solution<R>(&mut self, f: impl FnOnce(&mut Self, &mut Solution) -> R) -> R {
        let mut sol = std::mem::take(&mut self.sol);
        let r = f(self, &mut sol);
        self.sol = sol;
        r
    }

    /// The flow the cell imposes now ([`Background`]).
    #[inline]
    pub(crate) fn background(&self) -> Background {
        Background::of(&self.st.cell)
    }

    /// Geometry of pair `p` at the current positions.
    #[inline]
    fn geometry(&self, h: Mat2, p: &PairImage) -> PairGeometry {
        let (i, j) = (p.i as usize, p.j as usize);
        let shift = h.mul_vec(Vec2::new(p.shift[0] as f64, p.shift[1] as f64));
        PairGeometry::new(
            self.radii[i],
            self.radii[j],
            self.st.positions[j] + shift - self.st.positions[i],
        )
    }

    /// Whether stretches advance linearly implicitly in their own pair's resistance.
    #[inline]
    fn implicit_stretch(&self) -> bool {
        self.scene.numerics.integrator == Integrator::ImplicitStretch
    }

    /// Whether the tangential springs of stuck contacts are implicit in the solve.
    #[inline]
    fn implicit_tangential(&self) -> bool {
        self.scene.numerics.integrator == Integrator::ImplicitContacts
    }

    /// Whether the saved state alone determines the rest of the run from here: always,
    /// except within a block of revision 3's hold, whose kept responses are not saved
    /// ([`HOLD_BLOCK`]).
    pub(crate) fn resumable_here(&self) -> bool {
        !F::SWITCHING
            || self.scene.numerics.events != crate::scene::Events::Refined
            || self.st.steps % HOLD_BLOCK == 0
    }

    /// Whether an active contact carries a tangential spring: gear-like and Coulomb
    /// contacts always, ratchet contacts while engaged, and free ones too when μ_free > 0.
    #[inline]
    fn spring_on(&self, c: &ContactState) -> bool {
        F::TANGENTIAL && (c.stuck || self.mu_free > 0.0)
    }

    /// Stretch a ratchet contact keeps when its teeth let go: none without free friction,
    /// else the part of ξ inside the free teeth's Coulomb cone at the gap `gap`.
    #[inline]
    fn free_stretch(&self, k: usize, gap: f64) -> f64 {
        let c = &self.st.contacts[k];
        if self.mu_free == 0.0 {
            return 0.0;
        }
        let cap = self.mu_free * self.contact.kn * (-gap).max(0.0) / self.contact.kt;
        c.stretch.clamp(-cap, cap)
    }

    /// Whether the strain reached lies inside the averaging window.
    #[inline]
    fn in_window(&self) -> bool {
        self.st.strain >= self.scene.engagement_from()
    }
}
