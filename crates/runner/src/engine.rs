//! The simulation of one scene, generic over the cell (`B`) and the friction law (`F`), so
//! that the choices made once per scene cost nothing per step: smooth particles carry no
//! tangential state, the ratchet rule is compiled only into ratchet scenes, and the
//! Kraynik–Reinelt cell never does Lees–Edwards bookkeeping.
//!
//! One Euler step (PHYSICS.md §3, §6): assemble R = drag + Σ pair blocks (lubrication, or
//! the frozen dashpot for contacts), the right side G̃:E∞ + spring forces, factorise and
//! solve for the velocities relative to the flow, move the particles, integrate the
//! tangential stretches, advance the cell, update contact states, and rebuild the neighbour
//! list (and the matrix pattern with its symbolic analysis) only when a particle may have
//! moved half the skin or the cell basis was recombined.

use crate::sampling::{Sample, Sampler};
use crate::scene::{Events, Integrator, Rule, Scene};
use oddflow_sparse::{DOF, Solver};
use oddflow_boundary::{Boundary, NeighbourGrid, PairImage, wrap};
use oddflow_contact::{
    ContactParams, ContactState, FrictionLaw, coulomb_cap, dashpot_coefficients, spring_force,
};
use oddflow_geometry::Mat2Ext;
use oddflow_geometry::Vec2Ext;
use oddflow_geometry::{Mat2, PairGeometry, Sym2, Vec2};
use oddflow_lubrication::{PairVelocity, coefficients, pair_resistance};
use oddflow_rheology::StressSource;
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;
use std::time::Instant;

/// One pair's contribution to the matrix and the right side.
#[derive(Clone, Copy, Debug)]
struct PairTerms {
    m: [[f64; 6]; 6],
    f_i: Vec2,
    t_i: f64,
    t_j: f64,
    /// Surface-slip mobility of an active contact's block (implicit stretches only).
    mobility: Option<f64>,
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
    /// Engagement episodes of ratchet contacts that ended inside the averaging window.
    #[serde(default)]
    pub(crate) engagement: Engagement,
}

/// Number of log₂ buckets of the engagement-lifetime histogram (1, 2–3, 4–7, … steps).
pub const LIFETIME_BUCKETS: usize = 16;

/// Statistics of engagement episodes (a ratchet contact from the step its teeth engage to
/// the step they let go, or the contact ends), counted when the episode ends at a strain
/// inside the averaging window.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Engagement {
    /// Episodes ended.
    pub episodes: u64,
    /// Sum of their lifetimes in steps.
    pub steps: u64,
    /// Sum of their lifetimes in strain.
    pub strain: f64,
    /// Episodes by lifetime in steps: bucket b holds lifetimes in [2^b, 2^(b+1)).
    pub histogram: [u64; LIFETIME_BUCKETS],
    /// Sum over steps of the number of contacts held on the switching surface.
    pub held_contacts: u64,
    /// Extra triangular solves taken to make the engaged set consistent.
    pub extra_solves: u64,
    /// Steps whose consistency iteration stopped at its cap before converging.
    pub unconverged_steps: u64,
    /// Steps taken inside the window.
    pub window_steps: u64,
    /// Steps of stuck contacts that were stuck the step before too.
    #[serde(default)]
    pub stuck_steps: u64,
    /// Projected Gauss–Seidel sweeps of the consistency pass (whole run).
    #[serde(default)]
    pub pgs_sweeps: u64,
    /// Of those, steps whose surface slip had the opposite sign the step before.
    #[serde(default)]
    pub slip_reversals: u64,
}

impl Engagement {
    /// The summary over a window of `strain` with `particles` particles.
    pub(crate) fn summary(&self, particles: usize, strain: f64) -> crate::EngagementSummary {
        let per = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        let episodes = self.episodes as f64;
        let steps = self.window_steps as f64;
        crate::EngagementSummary {
            episodes: self.episodes,
            lifetime_steps: per(self.steps as f64, episodes),
            lifetime_strain: per(self.strain, episodes),
            releases_per_particle_strain: per(episodes, particles as f64 * strain),
            short_fraction: per((self.histogram[0] + self.histogram[1]) as f64, episodes),
            held_per_step: per(self.held_contacts as f64, steps),
            extra_solves_per_step: per(self.extra_solves as f64, steps),
            unconverged_fraction: per(self.unconverged_steps as f64, steps),
            slip_reversal_fraction: per(self.slip_reversals as f64, self.stuck_steps as f64),
            pgs_sweeps_per_step: per(self.pgs_sweeps as f64, steps),
            histogram: self.histogram.to_vec(),
        }
    }

    /// Ends the engagement episode of contact state `c` at (`step`, `strain`).
    fn end(&mut self, c: &ContactState, step: u64, strain: f64) {
        self.record(step - c.engaged_step, strain - c.engaged_strain);
    }

    fn record(&mut self, steps: u64, strain: f64) {
        self.episodes += 1;
        self.steps += steps;
        self.strain += strain;
        let b = (63 - steps.max(1).leading_zeros() as usize).min(LIFETIME_BUCKETS - 1);
        self.histogram[b] += 1;
    }
}

/// Largest number of extra solves per step spent making the engaged set consistent.
const CONSISTENCY_SOLVES: usize = 64;
/// Tolerance on the decision variable χ·w (in a|ṡ|) of a contact held on the switching
/// surface.
const HOLD_TOLERANCE: f64 = 1e-9;

/// One engaged contact whose full spring would reverse its decision variable, with the
/// fraction α of its spring that is applied.
#[derive(Clone, Copy, Debug)]
struct Held {
    k: usize,
    alpha: f64,
}

/// Wall time per phase of the time loop and event counts, for the benchmark breakdown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Neighbour search (grid binning and pair list), seconds.
    pub neighbour: f64,
    /// Symbolic analysis (ordering and elimination structure), seconds.
    pub symbolic: f64,
    /// Assembly of R and the right side, seconds.
    pub assembly: f64,
    /// Numeric Cholesky factorisation, seconds.
    pub factorisation: f64,
    /// Triangular solves, seconds.
    pub solve: f64,
    /// Moving particles, stretches and contact states, seconds.
    pub contact_update: f64,
    /// Stress evaluation at samples, seconds.
    pub stress: f64,
    /// Initial configuration, seconds.
    pub packing: f64,
    /// Neighbour-list rebuilds (each with one symbolic analysis).
    pub rebuilds: u64,
    /// Symbolic analyses.
    pub analyses: u64,
    /// Numeric factorisations.
    pub factorisations: u64,
    /// Stored entries of the Cholesky factor at the end of the run (faer stores each
    /// supernode as a dense block, so the upper triangles of its diagonal blocks count).
    #[serde(default)]
    pub factor_entries: u64,
    /// Floating-point operations of one numeric factorisation at the end of the run.
    #[serde(default)]
    pub factor_flops: f64,
    /// Strain at which the timed window opened (0: the whole run is timed).
    #[serde(default)]
    pub window_from: f64,
    /// Wall seconds inside the timed window.
    #[serde(default)]
    pub window_seconds: f64,
    /// Time steps inside the timed window.
    #[serde(default)]
    pub window_steps: u64,
    /// CPU seconds of this thread inside the timed window (NaN where the platform does
    /// not report them).
    #[serde(default)]
    pub window_cpu_seconds: f64,
}

/// CPU time consumed so far by the calling thread, in seconds (Linux scheduler
/// statistics; None elsewhere). Benchmarks compare CPU time, which other processes on a
/// shared machine perturb far less than wall time.
pub(crate) fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

impl Profile {
    /// Seconds of the timed window: CPU seconds of the thread where the platform reports
    /// them, wall seconds otherwise.
    pub fn window_time(&self) -> f64 {
        if self.window_cpu_seconds.is_finite() {
            self.window_cpu_seconds
        } else {
            self.window_seconds
        }
    }

    /// Phase times and counts accumulated since `earlier` was taken.
    pub fn since(&self, earlier: &Profile) -> Profile {
        Profile {
            neighbour: self.neighbour - earlier.neighbour,
            symbolic: self.symbolic - earlier.symbolic,
            assembly: self.assembly - earlier.assembly,
            factorisation: self.factorisation - earlier.factorisation,
            solve: self.solve - earlier.solve,
            contact_update: self.contact_update - earlier.contact_update,
            stress: self.stress - earlier.stress,
            rebuilds: self.rebuilds - earlier.rebuilds,
            analyses: self.analyses - earlier.analyses,
            factorisations: self.factorisations - earlier.factorisations,
            ..*self
        }
    }
}

/// Switches that undo the work a scene can skip, so benchmarks can time the saving.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BenchFlags {
    /// Redo the symbolic analysis at every step, even when the pattern is unchanged.
    pub analyse_every_step: bool,
    /// Give smooth particles tangential stretch bookkeeping (a frictionless law that keeps
    /// the state anyway).
    pub tangential_for_smooth: bool,
    /// Open the timed window of the profile at this strain (0: time the whole run), so
    /// that runs of different sizes can be timed over the same strain window.
    pub time_from: f64,
}

/// One scene in memory.
pub(crate) struct Engine<B: Boundary, F: FrictionLaw> {
    pub(crate) scene: Scene,
    pub(crate) radii: Vec<f64>,
    pub(crate) area: f64,
    pub(crate) st: State<B>,
    /// The pair list and contact states before the last rebuild (reused buffers).
    old_pairs: Vec<PairImage>,
    old_contacts: Vec<ContactState>,
    geo: Vec<PairGeometry>,
    /// Midpoint positions of the predictor–corrector (reused buffer).
    midpoint: Vec<Vec2>,
    /// Stretches at the start of a predictor–corrector step (reused buffer).
    saved_stretch: Vec<f64>,
    vel: Vec<f64>,
    /// Contacts held on the switching surface in the current step, and which pairs they
    /// are (reused buffers).
    held: Vec<Held>,
    is_held: Vec<bool>,
    /// Velocities of the full-spring solve during the consistency pass (reused buffer).
    scratch: Vec<f64>,
    /// Responses to removing each held contact's spring, one column each (reused buffer).
    responses: Vec<f64>,
    /// Surface-slip mobility sᵀ M⁻¹ s of each active contact's pair block (implicit-stretch).
    mobility: Vec<f64>,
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
    pub(crate) profile: Profile,
    pub(crate) flags: BenchFlags,
    _friction: PhantomData<F>,
}

#[inline]
fn pair_range(h_max: f64) -> impl Fn(f64, f64) -> f64 {
    move |a, b| (a + b) * (1.0 + 0.5 * h_max)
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
        let mut e = Engine {
            scene: scene.clone(),
            area,
            old_pairs: Vec::new(),
            old_contacts: Vec::new(),
            geo: Vec::new(),
            midpoint: Vec::new(),
            saved_stretch: Vec::new(),
            vel: vec![0.0; DOF * n],
            held: Vec::new(),
            is_held: Vec::new(),
            scratch: Vec::new(),
            responses: Vec::new(),
            mobility: Vec::new(),
            solver: Solver::with_threads(n, threads),
            grid: NeighbourGrid::new(),
            contact: ContactParams { kn, kt },
            mu_lock,
            mu_free,
            rule: scene.rule,
            dashpot: dashpot_coefficients(kn, num.tau_n, num.delta),
            max_range: 2.0 * amax * (1.0 + 0.5 * num.h_max) + num.skin,
            profile: Profile::default(),
            flags: BenchFlags::default(),
            radii,
            st: {
                if st.drift.len() != n {
                    st.drift = vec![0.0; n];
                }
                st
            },
            _friction: PhantomData,
        };
        if e.st.pairs.is_empty() && e.st.steps == 0 {
            e.rebuild()?;
            e.update_contacts();
        } else {
            e.analyse()?;
        }
        Ok(e)
    }

    /// Wraps the particles into the primary cell and rebuilds the pair list and the matrix
    /// pattern, carrying contact states over by pair identity.
    fn rebuild(&mut self) -> Result<(), String> {
        let h = self.st.cell.basis();
        let hinv = h.inv();
        for p in self.st.positions.iter_mut() {
            *p = wrap(h, hinv, *p);
        }
        std::mem::swap(&mut self.old_pairs, &mut self.st.pairs);
        std::mem::swap(&mut self.old_contacts, &mut self.st.contacts);
        let skin = self.scene.numerics.skin;
        let range = pair_range(self.scene.numerics.h_max);
        let t0 = Instant::now();
        self.grid.pairs(
            h,
            &self.st.positions,
            &self.radii,
            self.max_range,
            |a, b| range(a, b) + skin,
            &mut self.st.pairs,
        );
        self.profile.neighbour += t0.elapsed().as_secs_f64();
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
        self.st.drift.iter_mut().for_each(|d| *d = 0.0);
        self.st.affine_since = 0.0;
        // the pattern depends on which pairs are listed, not on their image shifts: an
        // unchanged list keeps its symbolic analysis
        let same = old_pairs.len() == self.st.pairs.len()
            && old_pairs
                .iter()
                .zip(&self.st.pairs)
                .all(|(a, b)| (a.i, a.j) == (b.i, b.j));
        if !same || !self.solver.has_pattern() {
            self.analyse()?;
        }
        self.profile.rebuilds += 1;
        Ok(())
    }

    fn analyse(&mut self) -> Result<(), String> {
        let t0 = Instant::now();
        self.solver
            .set_pattern(self.st.pairs.iter().map(|p| (p.i as usize, p.j as usize)))?;
        self.profile.symbolic += t0.elapsed().as_secs_f64();
        Ok(())
    }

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

    #[inline]
    fn u(&self, p: usize) -> Vec2 {
        Vec2::new(self.vel[DOF * p], self.vel[DOF * p + 1])
    }

    #[inline]
    fn w(&self, p: usize) -> f64 {
        self.vel[DOF * p + 2]
    }

    /// Gap coefficients of a pair, or `None` when it does not interact.
    #[inline]
    fn coefficients(&self, g: &PairGeometry, c: &ContactState) -> Option<(f64, f64)> {
        if c.active {
            return Some(self.dashpot);
        }
        let hhat = g.reduced_gap();
        (hhat < self.scene.numerics.h_max)
            .then(|| coefficients(hhat.max(0.0), self.scene.numerics.delta))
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

    /// Stiffness added to the squeeze block by the implicit springs, κ = dt k_n ā.
    #[inline]
    fn implicit_stiffness(&self, g: &PairGeometry, dt: f64) -> f64 {
        dt * self.contact.kn * g.mean_radius()
    }

    /// Whether an active contact carries a tangential spring: gear-like and Coulomb
    /// contacts always, ratchet contacts while engaged, and free ones too when μ_free > 0.
    #[inline]
    fn spring_on(&self, c: &ContactState) -> bool {
        F::TANGENTIAL && (c.stuck || self.mu_free > 0.0)
    }

    /// Stretch a ratchet contact keeps when its teeth let go: none without free friction,
    /// else the part of ξ inside the free teeth's Coulomb cone at the current gap.
    #[inline]
    fn free_stretch(&self, k: usize) -> f64 {
        let c = &self.st.contacts[k];
        if self.mu_free == 0.0 {
            return 0.0;
        }
        let cap = self.mu_free * self.contact.kn * (-self.geo[k].gap).max(0.0) / self.contact.kt;
        c.stretch.clamp(-cap, cap)
    }

    /// Assembles and solves for the velocities at the current positions. `dt_implicit` is
    /// the step over which contact springs are linearised (None: explicit springs).
    pub(crate) fn solve(&mut self, dt_implicit: Option<f64>) -> Result<(), String> {
        if self.flags.analyse_every_step {
            self.analyse()?;
        }
        let t0 = Instant::now();
        let h = self.st.cell.basis();
        let gamma = self.st.cell.velocity_gradient();
        let e = self.st.cell.strain_rate();
        self.solver.clear();
        for (p, &a) in self.radii.iter().enumerate() {
            self.solver.add_diagonal(p, 0, a);
            self.solver.add_diagonal(p, 1, a);
            self.solver.add_diagonal(p, 2, (4.0 / 3.0) * a * a * a);
        }
        let rhs = &mut self.vel;
        rhs.iter_mut().for_each(|v| *v = 0.0);
        self.geo.clear();
        if F::TANGENTIAL && self.implicit_stretch() {
            self.mobility.clear();
            self.mobility.resize(self.st.pairs.len(), 0.0);
        }
        // one pass in pair order: computing the terms in parallel into a buffer and adding
        // them in order measured 0.75× (N = 3000) and 0.96× (N = 10000) of this on two
        // threads, the buffer's traffic costing more than the terms
        for k in 0..self.st.pairs.len() {
            let (g, t) = self.pair_terms(k, h, gamma, e, dt_implicit);
            self.geo.push(g);
            if let Some(t) = t {
                self.add_terms(k, &t);
            }
        }
        let t1 = Instant::now();
        self.profile.assembly += (t1 - t0).as_secs_f64();
        self.solver.factorise()?;
        let t2 = Instant::now();
        self.solver.solve_in_place(&mut self.vel);
        self.profile.factorisation += (t2 - t1).as_secs_f64();
        self.profile.solve += t2.elapsed().as_secs_f64();
        if self.vel.iter().any(|v| !v.is_finite()) {
            return Err("non-finite velocity from the solve".into());
        }
        Ok(())
    }

    /// Pair k's geometry and, when it interacts, its resistance block and the forces and
    /// torques of its strain response and springs (the force on j is minus that on i).
    #[inline]
    fn pair_terms(
        &self,
        k: usize,
        h: Mat2,
        gamma: Mat2,
        e: Sym2,
        dt_implicit: Option<f64>,
    ) -> (PairGeometry, Option<PairTerms>) {
        let pr = self.st.pairs[k];
        let g = self.geometry(h, &pr);
        let c = self.st.contacts[k];
        let Some((cs, cl)) = self.coefficients(&g, &c) else {
            return (g, None);
        };
        let res = pair_resistance(g.radius_i, g.radius_j, cs, cl);
        let mut m = res.matrix(g.normal);
        let sr = res.strain_response(g.normal, e);
        let mut f_i = sr.force_i;
        let (mut t_i, mut t_j) = (sr.torque_i, sr.torque_j);
        if c.active {
            let s = spring_force(&g, &c, &self.contact, self.spring_on(&c));
            f_i += s.normal + s.tangential;
            t_i += s.torque_i;
            t_j += s.torque_j;
            if let (Some(dt), true, true) =
                (dt_implicit, self.spring_on(&c), self.implicit_tangential())
            {
                // backward Euler on the tangential spring: the force of the stretch at
                // the end of the step, k_t ā (ξ + dt (s·V + s₀)) along t
                let kt = dt * self.contact.kt * g.mean_radius();
                let t = g.tangent();
                let sv = slip_map(&g);
                for r in 0..6 {
                    for q in 0..6 {
                        m[r][q] += kt * sv[r] * sv[q];
                    }
                }
                let s0 = gamma.mul_vec(g.separation).dot(&t)
                    - (g.radius_i + g.radius_j) * self.st.cell.background_spin();
                f_i += t * (kt * s0);
                t_i += g.radius_i * kt * s0;
                t_j += g.radius_j * kt * s0;
            }
            if let Some(dt) = dt_implicit {
                let kappa = self.implicit_stiffness(&g, dt);
                let n = g.normal;
                let nn = [[n.x * n.x, n.x * n.y], [n.x * n.y, n.y * n.y]];
                for r in 0..2 {
                    for s in 0..2 {
                        m[r][s] += kappa * nn[r][s];
                        m[3 + r][3 + s] += kappa * nn[r][s];
                        m[r][3 + s] -= kappa * nn[r][s];
                        m[3 + r][s] -= kappa * nn[r][s];
                    }
                }
                // the affine part of the relative motion loads the spring too
                f_i += n * (kappa * n.dot(&(gamma.mul_vec(g.separation))));
            }
        }
        let mobility =
            (F::TANGENTIAL && c.active && self.implicit_stretch()).then(|| slip_mobility(&m, &g));
        (
            g,
            Some(PairTerms {
                m,
                f_i,
                t_i,
                t_j,
                mobility,
            }),
        )
    }

    /// Adds pair k's terms to the matrix and the right side.
    #[inline]
    fn add_terms(&mut self, k: usize, t: &PairTerms) {
        let pr = self.st.pairs[k];
        let (i, j) = (pr.i as usize, pr.j as usize);
        // set only with implicit stretches, where `mobility` holds one entry per pair
        if let Some(mob) = t.mobility {
            self.mobility[k] = mob;
        }
        self.solver.add_pair(k, i, j, &t.m);
        let rhs = &mut self.vel;
        rhs[DOF * i] += t.f_i.x;
        rhs[DOF * i + 1] += t.f_i.y;
        rhs[DOF * i + 2] += t.t_i;
        rhs[DOF * j] -= t.f_i.x;
        rhs[DOF * j + 1] -= t.f_i.y;
        rhs[DOF * j + 2] += t.t_j;
    }

    /// Relative surface slip speed of a stuck contact and the tangential relative velocity
    /// w of the centres, both from the current velocities.
    #[inline]
    fn relative_motion(
        &self,
        g: &PairGeometry,
        i: usize,
        j: usize,
        gamma: Mat2,
        spin: f64,
    ) -> (f64, f64) {
        let t = g.tangent();
        let du = self.u(j) - self.u(i) + gamma.mul_vec(g.separation);
        let w = du.dot(&t);
        let rot = g.radius_i * (self.w(i) + spin) + g.radius_j * (self.w(j) + spin);
        (w - rot, w)
    }

    /// One time step; returns its length.
    pub(crate) fn step(&mut self, max_dt: f64) -> Result<f64, String> {
        let (d_max, integrator) = (self.scene.numerics.d_max, self.scene.numerics.integrator);
        let implicit = matches!(
            integrator,
            Integrator::ImplicitSprings | Integrator::ImplicitContacts
        );
        let dt_implicit = (d_max / self.st.last_speed.max(1.0)).min(max_dt);
        self.solve(implicit.then_some(dt_implicit))?;
        let consistent = F::SWITCHING && self.scene.numerics.events == Events::Consistent;
        if consistent {
            let t0 = Instant::now();
            self.make_consistent()?;
            self.profile.solve += t0.elapsed().as_secs_f64();
        }
        if self.st.sampler.due(self.st.strain) {
            let t0 = Instant::now();
            let s = self.sample(implicit.then_some(dt_implicit));
            self.st.sampler.record(s);
            self.profile.stress += t0.elapsed().as_secs_f64();
        }
        let t_update = Instant::now();
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        // step size from the largest non-affine speed and slip
        let mut speed: f64 = 1.0;
        for p in 0..self.radii.len() {
            speed = speed.max(self.u(p).norm());
        }
        if F::TANGENTIAL {
            for (k, pr) in self.st.pairs.iter().enumerate() {
                if self.st.contacts[k].active {
                    let (slip, _) = self.relative_motion(
                        &self.geo[k],
                        pr.i as usize,
                        pr.j as usize,
                        gamma,
                        spin,
                    );
                    speed = speed.max(slip.abs());
                }
            }
        }
        let dt = if implicit {
            dt_implicit
        } else {
            (d_max / speed).min(max_dt)
        };
        self.st.last_speed = speed;
        let midpoint = integrator == Integrator::Midpoint;
        if midpoint {
            self.corrector(dt)?;
        }
        self.advance_stretches(dt, gamma, spin, true);
        for p in 0..self.radii.len() {
            let u = self.u(p);
            let x = self.st.positions[p];
            // the affine velocity is taken where the velocities were solved for
            let at = if midpoint { self.midpoint[p] } else { x };
            self.st.positions[p] = x + (u + gamma.mul_vec(at)) * dt;
            self.st.drift[p] += u.norm() * dt;
        }
        self.profile.contact_update += t_update.elapsed().as_secs_f64();
        let recombined = self.st.cell.advance(dt);
        self.st.strain += dt;
        self.st.steps += 1;
        self.st.affine_since += dt;
        if recombined || self.needs_rebuild(gamma) {
            self.rebuild()?;
        }
        let t0 = Instant::now();
        self.update_contacts();
        self.profile.contact_update += t0.elapsed().as_secs_f64();
        Ok(dt)
    }

    /// Tangential load of contact k's engaged teeth on the right side (force on i,
    /// torques on i and j): the spring of the stretch beyond what free teeth keep,
    /// scaled by `scale`, added to `rhs`.
    fn add_tangential(&self, rhs: &mut [f64], k: usize, scale: f64) {
        let pr = self.st.pairs[k];
        let (i, j) = (pr.i as usize, pr.j as usize);
        let excess = ContactState {
            stretch: self.st.contacts[k].stretch - self.free_stretch(k),
            ..self.st.contacts[k]
        };
        let s = spring_force(&self.geo[k], &excess, &self.contact, true);
        let f = s.tangential * scale;
        rhs[DOF * i] += f.x;
        rhs[DOF * i + 1] += f.y;
        rhs[DOF * i + 2] += s.torque_i * scale;
        rhs[DOF * j] -= f.x;
        rhs[DOF * j + 1] -= f.y;
        rhs[DOF * j + 2] += s.torque_j * scale;
    }

    /// Decision variable of contact k under the current velocities: χ·w for rules that
    /// engage on the centres' motion, χ times the surface slip for those that engage on
    /// the slip.
    #[inline]
    pub(crate) fn decision(&self, k: usize, gamma: Mat2, spin: f64) -> f64 {
        let pr = self.st.pairs[k];
        let (slip, w) =
            self.relative_motion(&self.geo[k], pr.i as usize, pr.j as usize, gamma, spin);
        F::decision(if self.rule.engages_on_slip() { slip } else { w })
    }

    /// (surface slip, centres' tangential relative velocity w) of contact k under the
    /// current velocities and the geometry of the last solve.
    #[cfg(test)]
    pub(crate) fn motion(&self, k: usize) -> (f64, f64) {
        let pr = self.st.pairs[k];
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        self.relative_motion(&self.geo[k], pr.i as usize, pr.j as usize, gamma, spin)
    }

    /// Gap h of contact k at the current positions.
    #[cfg(test)]
    pub(crate) fn gap(&self, k: usize) -> f64 {
        self.geometry(self.st.cell.basis(), &self.st.pairs[k]).gap
    }

    /// Change of contact k's decision variable under a velocity response `v` (no affine
    /// part: the decision variable is affine in the responses' weights).
    #[inline]
    fn decision_response(&self, v: &[f64], k: usize) -> f64 {
        let pr = self.st.pairs[k];
        let (i, j) = (pr.i as usize, pr.j as usize);
        let g = &self.geo[k];
        let du = Vec2::new(v[DOF * j] - v[DOF * i], v[DOF * j + 1] - v[DOF * i + 1]);
        let mut x = du.dot(&(g.tangent()));
        if self.rule.engages_on_slip() {
            x -= g.radius_i * v[DOF * i + 2] + g.radius_j * v[DOF * j + 2];
        }
        F::decision(x)
    }

    /// Makes the engaged set consistent with the velocities it produces (numerics
    /// revision 2, [`Events::Consistent`]). On entry the velocities V₁ solve the system
    /// with every engaged contact at its full spring. Engaged contacts whose decision
    /// variable χ·w that solve makes negative are candidates to be held: each applies the
    /// fraction α = 1 − β of its spring. χ·w is affine in β, d = d₁ + D β, with
    /// D_kl = χ_k Δw_k under the response v_l = R⁻¹(−T_l) to removing contact l's spring
    /// (one solve on the same factorisation per candidate). β solves the box
    /// complementarity problem β ∈ [0, 1]: β_k = 0 ⇒ d_k ≥ 0, β_k = 1 ⇒ d_k ≤ 0, else
    /// d_k = 0 (projected Gauss–Seidel on the small dense D), and V = V₁ + Σ β_l v_l.
    /// Engaged contacts that V reverses join the candidates and the problem is solved
    /// again. A held contact keeps its teeth engaged with the stretch α ξ, the load that
    /// holds it on the switching surface; one with β = 1 lets go. Then free contacts
    /// with χ·w > 0 engage from zero stretch (which leaves the velocities unchanged), and
    /// engaged ones at zero stretch with χ·w < 0 let go.
    pub(crate) fn make_consistent(&mut self) -> Result<(), String> {
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        let tol = HOLD_TOLERANCE;
        let ndof = self.vel.len();
        self.held.clear();
        self.is_held.clear();
        self.is_held.resize(self.st.pairs.len(), false);
        let mut base = std::mem::take(&mut self.scratch);
        base.clear();
        base.extend_from_slice(&self.vel);
        let mut responses = std::mem::take(&mut self.responses);
        responses.clear();
        let mut solves = 0usize;
        let mut converged = true;
        let mut d1: Vec<f64> = Vec::new();
        let mut beta: Vec<f64> = Vec::new();
        // teeth that hold until their spring unloads are never held on a switching surface
        let hold = !self.rule.releases_on_unload();
        while hold {
            // candidates the current velocities reverse
            let before = self.held.len();
            for k in 0..self.st.pairs.len() {
                let c = self.st.contacts[k];
                if c.active && c.stuck && c.stretch != self.free_stretch(k) && !self.is_held[k] {
                    let d = self.decision(k, gamma, spin);
                    if d < -tol {
                        self.held.push(Held { k, alpha: 1.0 });
                        self.is_held[k] = true;
                    }
                }
            }
            if self.held.len() == before {
                break;
            }
            if solves + (self.held.len() - before) > CONSISTENCY_SOLVES {
                self.held.truncate(before);
                converged = false;
                break;
            }
            // responses to removing each new candidate's spring, in one multi-column solve
            let fresh = self.held.len() - before;
            let start = responses.len();
            responses.resize(start + fresh * ndof, 0.0);
            for idx in before..self.held.len() {
                let k = self.held[idx].k;
                let at = start + (idx - before) * ndof;
                self.add_tangential(&mut responses[at..at + ndof], k, -1.0);
            }
            self.solver
                .solve_many_in_place(&mut responses[start..], fresh);
            if responses[start..].iter().any(|x| !x.is_finite()) {
                return Err("non-finite velocity from a consistency solve".into());
            }
            solves += fresh;
            // d₁ under the full springs (V₁ = base) and the response matrix D
            std::mem::swap(&mut self.vel, &mut base);
            d1.clear();
            for h in &self.held {
                d1.push(self.decision(h.k, gamma, spin));
            }
            std::mem::swap(&mut self.vel, &mut base);
            let m = self.held.len();
            let mut dm = vec![0.0; m * m];
            for (r, h) in self.held.iter().enumerate() {
                for (l, v) in responses.chunks_exact(ndof).enumerate() {
                    dm[r * m + l] = self.decision_response(v, h.k);
                }
            }
            // projected Gauss–Seidel on the box problem
            beta.resize(m, 0.0);
            for _ in 0..500 {
                self.st.engagement.pgs_sweeps += 1;
                let mut change: f64 = 0.0;
                for r in 0..m {
                    let diag = dm[r * m + r];
                    let mut d = d1[r];
                    for l in 0..m {
                        d += dm[r * m + l] * beta[l];
                    }
                    let new = if diag > 0.0 {
                        (beta[r] - d / diag).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    change = change.max((new - beta[r]).abs());
                    beta[r] = new;
                }
                if change < 1e-13 {
                    break;
                }
            }
            // V = V₁ + Σ β_l v_l
            self.vel.copy_from_slice(&base);
            for (l, v) in responses.chunks_exact(ndof).enumerate() {
                if beta[l] != 0.0 {
                    for (x, y) in self.vel.iter_mut().zip(v) {
                        *x += beta[l] * y;
                    }
                }
            }
            for (h, b) in self.held.iter_mut().zip(&beta) {
                h.alpha = 1.0 - b;
            }
        }
        self.responses = responses;
        self.scratch = base;
        let in_window = self.st.strain >= self.scene.average_from;
        if in_window {
            self.st.engagement.extra_solves += solves as u64;
            if !converged {
                self.st.engagement.unconverged_steps += 1;
            }
        }
        // apply: held contacts keep the load that holds them, released ones let go
        let mut held_now = 0u64;
        for idx in 0..self.held.len() {
            let h = self.held[idx];
            if h.alpha == 1.0 {
                continue;
            }
            let (strain, step) = (self.st.strain, self.st.steps);
            let free = self.free_stretch(h.k);
            let c = &mut self.st.contacts[h.k];
            if h.alpha == 0.0 {
                if in_window {
                    self.st.engagement.end(c, step, strain);
                }
                c.stuck = false;
                c.stretch = free;
            } else {
                c.stretch = free + h.alpha * (c.stretch - free);
                held_now += 1;
            }
        }
        if in_window {
            self.st.engagement.held_contacts += held_now;
        }
        // engagement of free contacts, and (rules that let go on reversal) release of
        // engaged ones that carry no load of their own
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if !c.active || (c.stuck && (!hold || c.stretch != self.free_stretch(k))) {
                continue;
            }
            // sticks() reads the chirality itself, so undo it on the decision variable
            let x = F::decision(self.decision(k, gamma, spin));
            let stuck = F::sticks(x, c.stuck);
            if stuck != c.stuck {
                let (strain, step) = (self.st.strain, self.st.steps);
                let c = &mut self.st.contacts[k];
                if stuck {
                    c.engaged_step = step;
                    c.engaged_strain = strain;
                } else if in_window {
                    self.st.engagement.end(c, step, strain);
                }
                c.stuck = stuck;
                if self.mu_free == 0.0 {
                    c.stretch = 0.0;
                }
            }
        }
        Ok(())
    }

    /// Midpoint predictor–corrector: moves to the half step with the predictor's
    /// velocities (contact states frozen, cell advanced without recombination), solves
    /// there, and leaves the corrector's velocities and geometry in place; positions and
    /// stretches are restored so that the caller takes the full step with them.
    fn corrector(&mut self, dt: f64) -> Result<(), String> {
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        let half = 0.5 * dt;
        self.saved_stretch.clear();
        self.saved_stretch
            .extend(self.st.contacts.iter().map(|c| c.stretch));
        self.advance_stretches(half, gamma, spin, false);
        self.midpoint.clear();
        for p in 0..self.radii.len() {
            let x = self.st.positions[p];
            self.midpoint
                .push(x + (self.u(p) + gamma.mul_vec(x)) * half);
        }
        std::mem::swap(&mut self.midpoint, &mut self.st.positions);
        let start_cell = self.st.cell.clone();
        self.st.cell.advance_within(half);
        let solved = self.solve(None);
        self.st.cell = start_cell;
        std::mem::swap(&mut self.midpoint, &mut self.st.positions);
        for (c, &s) in self.st.contacts.iter_mut().zip(&self.saved_stretch) {
            c.stretch = s;
        }
        solved
    }

    /// Integrates the tangential stretch of stuck contacts over dt with the slip of the
    /// current velocities and geometry (nothing for smooth particles).
    /// With `full` (the step itself, not the predictor's half step), also records how
    /// often a stuck contact's slip reverses from one step to the next (the signature of a
    /// tangential spring integrated at its stability edge), and lets go of engaged teeth
    /// whose spring has unloaded, χ·ξ < 0, under the rules that hold until then.
    fn advance_stretches(&mut self, dt: f64, gamma: Mat2, spin: f64, full: bool) {
        if !F::TANGENTIAL {
            return;
        }
        let in_window = self.st.strain >= self.scene.average_from;
        let count = full && in_window;
        let unload = full && F::SWITCHING && self.rule.releases_on_unload();
        let local = self.implicit_stretch();
        for k in 0..self.st.pairs.len() {
            let c = self.st.contacts[k];
            if c.active && self.spring_on(&c) {
                let pr = self.st.pairs[k];
                let (mut slip, _) =
                    self.relative_motion(&self.geo[k], pr.i as usize, pr.j as usize, gamma, spin);
                if local {
                    let kt = self.contact.kt * self.geo[k].mean_radius();
                    slip /= 1.0 + dt * kt * self.mobility[k];
                }
                if count && c.last_slip != 0.0 {
                    self.st.engagement.stuck_steps += 1;
                    if slip * c.last_slip < 0.0 {
                        self.st.engagement.slip_reversals += 1;
                    }
                }
                let c = &mut self.st.contacts[k];
                c.stretch += slip * dt;
                c.last_slip = slip;
                if unload && c.stuck && F::decision(c.stretch) < 0.0 && F::decision(slip) <= 0.0 {
                    // the teeth have unloaded and the surfaces move with them: they let
                    // go; free teeth keep what their own friction holds (capped at the
                    // new gap by update_contacts)
                    if in_window {
                        self.st.engagement.end(c, self.st.steps, self.st.strain);
                    }
                    c.stuck = false;
                    if self.mu_free == 0.0 {
                        c.stretch = 0.0;
                    }
                }
            } else if c.last_slip != 0.0 {
                self.st.contacts[k].last_slip = 0.0;
            }
        }
    }

    fn needs_rebuild(&self, gamma: Mat2) -> bool {
        let max_drift = self.st.drift.iter().cloned().fold(0.0, f64::max);
        let g = (gamma.m11 * gamma.m11
            + gamma.m12 * gamma.m12
            + gamma.m21 * gamma.m21
            + gamma.m22 * gamma.m22)
            .sqrt();
        let affine = self.max_range * ((g * self.st.affine_since).exp() - 1.0);
        2.0 * max_drift + affine > self.scene.numerics.skin
    }

    /// Contact formation and breaking at the new positions. With [`Events::Lagged`] the
    /// ratchet rule is applied here with the velocities of the step just taken; with
    /// [`Events::Consistent`] a new contact starts free and the next step's solve decides.
    fn update_contacts(&mut self) {
        let h = self.st.cell.basis();
        let gamma = self.st.cell.velocity_gradient();
        let spin = self.st.cell.background_spin();
        let consistent = self.scene.numerics.events == Events::Consistent;
        let in_window = self.st.strain >= self.scene.average_from;
        let (strain, step) = (self.st.strain, self.st.steps);
        if F::TANGENTIAL && in_window {
            self.st.engagement.window_steps += 1;
        }
        for k in 0..self.st.pairs.len() {
            let pr = self.st.pairs[k];
            let g = self.geometry(h, &pr);
            let old = self.st.contacts[k];
            let mut c = old;
            if g.gap > 0.0 {
                c = ContactState::default();
            } else if F::SWITCHING && consistent {
                if !c.active {
                    c = ContactState {
                        active: true,
                        ..ContactState::default()
                    };
                }
            } else if F::TANGENTIAL {
                let (_, w) = self.relative_motion(&g, pr.i as usize, pr.j as usize, gamma, spin);
                let stuck = F::sticks(w, c.active && c.stuck);
                if !c.active || stuck != c.stuck {
                    c.stretch = 0.0;
                }
                c.active = true;
                c.stuck = stuck;
            } else {
                c.active = true;
            }
            if F::TANGENTIAL && c.active {
                let mu = if c.stuck { self.mu_lock } else { self.mu_free };
                coulomb_cap(&mut c, mu, g.gap, &self.contact);
            }
            if F::SWITCHING {
                let (was, now) = (old.active && old.stuck, c.active && c.stuck);
                if now && !was {
                    c.engaged_step = step;
                    c.engaged_strain = strain;
                } else if was && !now && in_window {
                    self.st.engagement.end(&old, step, strain);
                }
            }
            self.st.contacts[k] = c;
        }
    }

    /// Stress and structure of the current configuration with the current velocities.
    pub(crate) fn sample(&self, dt_implicit: Option<f64>) -> Sample {
        let e = self.st.cell.strain_rate();
        let gamma = self.st.cell.velocity_gradient();
        let mut stress = oddflow_rheology::StressBySource::default();
        let (mut contacts, mut stuck) = (0usize, 0usize);
        let mut fabric = Sym2::ZERO;
        let (mut max_overlap, mut max_stretch): (f64, f64) = (0.0, 0.0);
        for (k, pr) in self.st.pairs.iter().enumerate() {
            let g = &self.geo[k];
            let c = &self.st.contacts[k];
            let Some((cs, cl)) = self.coefficients(g, c) else {
                continue;
            };
            let (i, j) = (pr.i as usize, pr.j as usize);
            let res = pair_resistance(g.radius_i, g.radius_j, cs, cl);
            let v = PairVelocity {
                u_i: self.u(i),
                w_i: self.w(i),
                u_j: self.u(j),
                w_j: self.w(j),
            };
            let s = res.stresslet(g.normal, &v, e);
            if c.active {
                contacts += 1;
                fabric += g.normal.sym_outer(g.normal);
                stuck += usize::from(c.stuck);
                max_overlap = max_overlap.max(-g.gap);
                max_stretch = max_stretch.max(c.stretch.abs());
                let f = spring_force(g, c, &self.contact, self.spring_on(c));
                let mut force = f.normal + f.tangential;
                if let Some(dt) = dt_implicit {
                    let n = g.normal;
                    let dv = self.u(j) - self.u(i) + gamma.mul_vec(g.separation);
                    force += n * (self.implicit_stiffness(g, dt) * n.dot(&dv));
                    if self.spring_on(c) && self.implicit_tangential() {
                        let (slip, _) =
                            self.relative_motion(g, i, j, gamma, self.st.cell.background_spin());
                        force += g.tangent() * (dt * self.contact.kt * g.mean_radius() * slip);
                    }
                }
                stress.add(StressSource::Contact, s + g.separation.sym_outer(force));
            } else {
                stress.add(StressSource::Lubrication, s);
            }
        }
        // particle stress in 6πη0|ṡ| per unit volume A·a, reported in η0|ṡ|
        let scale = 6.0 * std::f64::consts::PI / self.area;
        let mut total = Sym2::ZERO;
        for part in stress.parts {
            total += part * scale;
        }
        total += e * 2.0;
        let n = self.radii.len() as f64;
        Sample {
            strain: self.st.strain,
            stress: total,
            z: 2.0 * contacts as f64 / n,
            stuck_fraction: if contacts > 0 {
                stuck as f64 / contacts as f64
            } else {
                0.0
            },
            max_overlap,
            max_stretch,
            dt: 0.0,
            fabric: if contacts > 0 {
                fabric * (1.0 / contacts as f64)
            } else {
                Sym2::ZERO
            },
        }
    }

    /// Largest overlap over current contacts (for the divergence check).
    pub(crate) fn max_overlap(&self) -> f64 {
        let h = self.st.cell.basis();
        self.st
            .pairs
            .iter()
            .zip(&self.st.contacts)
            .filter(|(_, c)| c.active)
            .map(|(p, _)| -self.geometry(h, p).gap)
            .fold(0.0, f64::max)
    }

    /// The phase profile with the solver's counts filled in.
    pub(crate) fn profile(&self) -> Profile {
        Profile {
            analyses: self.solver.analyses,
            factorisations: self.solver.factorisations,
            factor_entries: self.solver.factor_len() as u64,
            factor_flops: self.solver.factor_flops(),
            ..self.profile
        }
    }

    /// Current velocities relative to the flow (U', Ω') of particle p.
    pub(crate) fn velocity(&self, p: usize) -> (Vec2, f64) {
        (self.u(p), self.w(p))
    }

    /// Per-contact data for snapshots: (i, j, separation, normal force, tangential force,
    /// stuck).
    pub(crate) fn contact_list(&self) -> Vec<(usize, usize, Vec2, f64, f64, bool)> {
        let h = self.st.cell.basis();
        let mut out = Vec::new();
        for (k, pr) in self.st.pairs.iter().enumerate() {
            let c = &self.st.contacts[k];
            if !c.active {
                continue;
            }
            let g = self.geometry(h, pr);
            let f = spring_force(&g, c, &self.contact, self.spring_on(c));
            out.push((
                pr.i as usize,
                pr.j as usize,
                g.separation,
                -f.normal.dot(&g.normal),
                f.tangential.dot(&(g.tangent())),
                c.stuck,
            ));
        }
        out
    }
}

/// The row s that maps a pair's velocities [U_i, Ω_i, U_j, Ω_j] to the surface slip
/// (U_j − U_i)·t − a_i Ω_i − a_j Ω_j, t = e_z × n.
#[inline]
fn slip_map(g: &PairGeometry) -> [f64; 6] {
    let t = g.tangent();
    [-t.x, -t.y, -g.radius_i, t.x, t.y, -g.radius_j]
}

/// Surface-slip mobility sᵀ M⁻¹ s of a contact's pair block M (6×6, in the order
/// [U_i, Ω_i, U_j, Ω_j]) with each particle's Stokes drag added, s the map from the two
/// particles' velocities to the surface slip. Small dense Cholesky.
fn slip_mobility(m: &[[f64; 6]; 6], g: &PairGeometry) -> f64 {
    let (ai, aj) = (g.radius_i, g.radius_j);
    let mut a = *m;
    let drag = [
        ai,
        ai,
        (4.0 / 3.0) * ai * ai * ai,
        aj,
        aj,
        (4.0 / 3.0) * aj * aj * aj,
    ];
    for (r, d) in drag.iter().enumerate() {
        a[r][r] += d;
    }
    let s = slip_map(g);
    // Cholesky a = L Lᵀ, then y = L⁻¹ s and sᵀ a⁻¹ s = |y|²
    let mut l = [[0.0f64; 6]; 6];
    for r in 0..6 {
        for c in 0..=r {
            let mut v = a[r][c];
            for q in 0..c {
                v -= l[r][q] * l[c][q];
            }
            if r == c {
                if v <= 0.0 {
                    return 0.0;
                }
                l[r][r] = v.sqrt();
            } else {
                l[r][c] = v / l[c][c];
            }
        }
    }
    let mut y = [0.0f64; 6];
    let mut norm = 0.0;
    for r in 0..6 {
        let mut v = s[r];
        for q in 0..r {
            v -= l[r][q] * y[q];
        }
        y[r] = v / l[r][r];
        norm += y[r] * y[r];
    }
    norm
}

#[cfg(test)]
mod mobility_tests {
    use super::slip_mobility;
    use oddflow_geometry::{PairGeometry, Vec2};

    #[test]
    fn slip_mobility_of_free_drag_is_the_sum_of_the_particle_mobilities() {
        // no pair block: the surface slip (U_j − U_i)·t − a_i Ω_i − a_j Ω_j under a unit
        // tangential force pair has mobility 1/a_i + 1/a_j (translation) plus
        // a_i²/(4a_i³/3) + a_j²/(4a_j³/3) (rotation)
        let g = PairGeometry::new(1.0, 1.4, Vec2::new(1.7, 1.2));
        let mu = slip_mobility(&[[0.0; 6]; 6], &g);
        let expect = 1.0 + 1.0 / 1.4 + 0.75 + 0.75 / 1.4;
        assert!((mu - expect).abs() < 1e-12 * expect, "{mu} vs {expect}");
    }

    #[test]
    fn a_resisting_pair_block_lowers_the_slip_mobility() {
        // a tangential dashpot on the slip itself: M = c s sᵀ, so by Sherman–Morrison
        // μ = μ₀/(1 + c μ₀) with μ₀ the free-drag mobility
        let g = PairGeometry::new(1.0, 1.0, Vec2::new(0.0, 2.0));
        let t = g.tangent();
        let s = [-t.x, -t.y, -1.0, t.x, t.y, -1.0];
        let c = 7.0;
        let mut m = [[0.0; 6]; 6];
        for r in 0..6 {
            for q in 0..6 {
                m[r][q] = c * s[r] * s[q];
            }
        }
        let mu0 = slip_mobility(&[[0.0; 6]; 6], &g);
        let mu = slip_mobility(&m, &g);
        assert!(
            (mu - mu0 / (1.0 + c * mu0)).abs() < 1e-12,
            "{mu} vs {}",
            mu0 / (1.0 + c * mu0)
        );
    }
}
