//! Assembly and the solve: each pair's resistance block, strain forcing and spring terms,
//! their addition to the sparse matrix and the right side in pair order, and the
//! factorisation and solve for the velocities relative to the flow. The result is a
//! [`Solution`], valid for the positions it was solved at.

use super::Background;
use super::Engine;
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw, SpringForce, spring_force};
use oddflow_geometry::{Mat2, Mat2Ext, PairGeometry, Sym2, Vec2};
use oddflow_lubrication::{coefficients, pair_resistance};
use oddflow_sparse::DOF;

/// What one solve produced, for the positions it was solved at: the velocities relative
/// to the flow (U', Ω' per particle; the right side while the system is assembled), the
/// geometry of every listed pair and, with implicit stretches, the surface-slip mobility
/// of each active contact's pair block.
#[derive(Clone, Debug, Default)]
pub(crate) struct Solution {
    pub(crate) vel: Vec<f64>,
    pub(crate) geo: Vec<PairGeometry>,
    pub(crate) mobility: Vec<f64>,
}

impl Solution {
    pub(super) fn new(ndof: usize) -> Self {
        Solution {
            vel: vec![0.0; ndof],
            ..Default::default()
        }
    }

    /// Translational velocity of particle p relative to the flow.
    #[inline]
    pub(crate) fn u(&self, p: usize) -> Vec2 {
        velocity_of(&self.vel, p)
    }

    /// Angular velocity of particle p relative to the background spin.
    #[inline]
    pub(crate) fn w(&self, p: usize) -> f64 {
        self.vel[DOF * p + 2]
    }
}

/// Translational part of particle p's entries in a velocity vector.
#[inline]
fn velocity_of(v: &[f64], p: usize) -> Vec2 {
    Vec2::new(v[DOF * p], v[DOF * p + 1])
}

/// Relative surface slip speed of the pair (i, j) and the tangential relative velocity w
/// of its centres, from the velocities `v` (relative to the flow) and the pair geometry
/// `g` they were solved at.
#[inline]
pub(super) fn relative_motion(
    g: &PairGeometry,
    v: &[f64],
    i: usize,
    j: usize,
    bg: Background,
) -> (f64, f64) {
    let t = g.tangent();
    let du = velocity_of(v, j) - velocity_of(v, i) + bg.gamma.mul_vec(g.separation);
    let w = du.dot(&t);
    let rot = g.radius_i * (v[DOF * i + 2] + bg.spin) + g.radius_j * (v[DOF * j + 2] + bg.spin);
    (w - rot, w)
}

/// Rate of change of the gap of the pair (i, j) under the velocities `v` (relative to the
/// flow) and the affine flow, at the geometry `g`.
#[inline]
pub(super) fn gap_rate(g: &PairGeometry, v: &[f64], i: usize, j: usize, bg: Background) -> f64 {
    let du = velocity_of(v, j) - velocity_of(v, i) + bg.gamma.mul_vec(g.separation);
    du.dot(&g.normal)
}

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

/// The spring of an active contact as the step integrates it: the force of its present
/// overlap and stretch, and the stiffnesses with which the implicit integrators take the
/// spring at the end of the step instead (backward Euler, linearised). Both the matrix
/// ([`Engine::solve_into`]) and the stress ([`Engine::sample`]) read it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Spring {
    pub(super) force: SpringForce,
    /// κ = dt k_n ā: the normal spring's stiffness over the step (implicit springs).
    pub(super) normal: Option<f64>,
    /// dt k_t ā: the tangential spring's stiffness over the step (implicit contacts, on a
    /// contact that carries a tangential spring).
    pub(super) tangential: Option<f64>,
}

impl Spring {
    /// The spring force at the end of the step under the relative motion solved for: the
    /// affine-plus-relative centre velocity `dv` and the surface slip `slip`.
    #[inline]
    pub(super) fn force_after(&self, g: &PairGeometry, dv: Vec2, slip: f64) -> Vec2 {
        let mut force = self.force.normal + self.force.tangential;
        if let Some(kappa) = self.normal {
            let n = g.normal;
            force += n * (kappa * n.dot(&dv));
        }
        if let Some(kt) = self.tangential {
            force += g.tangent() * (kt * slip);
        }
        force
    }
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// (surface slip, centres' tangential relative velocity w) of pair k under the
    /// velocities `v` and the pair geometry of `sol`.
    #[inline]
    pub(super) fn pair_motion(
        &self,
        sol: &Solution,
        v: &[f64],
        k: usize,
        bg: Background,
    ) -> (f64, f64) {
        let pr = self.st.pairs[k];
        relative_motion(&sol.geo[k], v, pr.i as usize, pr.j as usize, bg)
    }

    /// Gap coefficients of a pair, or `None` when it does not interact.
    #[inline]
    pub(super) fn coefficients(&self, g: &PairGeometry, c: &ContactState) -> Option<(f64, f64)> {
        if c.active {
            return Some(self.dashpot);
        }
        let hhat = g.reduced_gap();
        (hhat < self.scene.numerics.h_max)
            .then(|| coefficients(hhat.max(0.0), self.scene.numerics.delta))
    }

    /// The spring of active contact `c` of geometry `g`, linearised over `dt_implicit`
    /// (None: explicit springs).
    #[inline]
    pub(super) fn spring(
        &self,
        g: &PairGeometry,
        c: &ContactState,
        dt_implicit: Option<f64>,
    ) -> Spring {
        let on = self.spring_on(c);
        Spring {
            force: spring_force(g, c, &self.contact, on),
            normal: dt_implicit.map(|dt| dt * self.contact.kn * g.mean_radius()),
            tangential: dt_implicit
                .filter(|_| on && self.implicit_tangential())
                .map(|dt| dt * self.contact.kt * g.mean_radius()),
        }
    }

    /// The matrix pattern of the current pair list and its symbolic analysis.
    pub(super) fn analyse(&mut self) -> Result<(), String> {
        self.counters.neighbours.symbolic.resume();
        let analysed = self
            .solver
            .set_pattern(self.st.pairs.iter().map(|p| (p.i as usize, p.j as usize)));
        self.counters.neighbours.symbolic.pause();
        analysed
    }

    /// Assembles and solves for the velocities at the current positions, into `sol`.
    /// `dt_implicit` is the step over which contact springs are linearised (None:
    /// explicit springs).
    pub(crate) fn solve_into(
        &mut self,
        sol: &mut Solution,
        dt_implicit: Option<f64>,
    ) -> Result<(), String> {
        if self.flags.analyse_every_step {
            self.analyse()?;
        }
        self.counters.solve.assembly.resume();
        let h = self.st.cell.basis();
        let bg = self.background();
        let e = self.st.cell.strain_rate();
        self.solver.clear();
        for (p, &a) in self.radii.iter().enumerate() {
            self.solver.add_diagonal(p, 0, a);
            self.solver.add_diagonal(p, 1, a);
            self.solver.add_diagonal(p, 2, (4.0 / 3.0) * a * a * a);
        }
        sol.vel.iter_mut().for_each(|v| *v = 0.0);
        sol.geo.clear();
        if F::TANGENTIAL && self.implicit_stretch() {
            sol.mobility.clear();
            sol.mobility.resize(self.st.pairs.len(), 0.0);
        }
        // one pass in pair order: computing the terms in parallel into a buffer and adding
        // them in order measured 0.75× (N = 3000) and 0.96× (N = 10000) of this on two
        // threads, the buffer's traffic costing more than the terms
        for k in 0..self.st.pairs.len() {
            let (g, t) = self.pair_terms(k, h, bg, e, dt_implicit);
            sol.geo.push(g);
            if let Some(t) = t {
                self.add_terms(sol, k, &t);
            }
        }
        self.counters.solve.assembly.pause();
        let c = &mut self.counters.solve;
        c.factorisation.resume();
        let factorised = self.solver.factorise();
        c.factorisation.pause();
        factorised?;
        c.solve.resume();
        self.solver.solve_in_place(&mut sol.vel);
        c.solve.pause();
        if sol.vel.iter().any(|v| !v.is_finite()) {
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
        bg: Background,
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
            let spring = self.spring(&g, &c, dt_implicit);
            let s = spring.force;
            f_i += s.normal + s.tangential;
            t_i += s.torque_i;
            t_j += s.torque_j;
            if let Some(kt) = spring.tangential {
                // backward Euler on the tangential spring: the force of the stretch at
                // the end of the step, k_t ā (ξ + dt (s·V + s₀)) along t
                let t = g.tangent();
                let sv = slip_map(&g);
                for r in 0..6 {
                    for q in 0..6 {
                        m[r][q] += kt * sv[r] * sv[q];
                    }
                }
                let s0 = bg.gamma.mul_vec(g.separation).dot(&t)
                    - (g.radius_i + g.radius_j) * self.st.cell.background_spin();
                f_i += t * (kt * s0);
                t_i += g.radius_i * kt * s0;
                t_j += g.radius_j * kt * s0;
            }
            if let Some(kappa) = spring.normal {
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
                f_i += n * (kappa * n.dot(&(bg.gamma.mul_vec(g.separation))));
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

    /// Adds pair k's terms to the matrix and the right side `sol.vel`.
    #[inline]
    fn add_terms(&mut self, sol: &mut Solution, k: usize, t: &PairTerms) {
        let pr = self.st.pairs[k];
        let (i, j) = (pr.i as usize, pr.j as usize);
        // set only with implicit stretches, where `mobility` holds one entry per pair
        if let Some(mob) = t.mobility {
            sol.mobility[k] = mob;
        }
        self.solver.add_pair(k, i, j, &t.m);
        let rhs = &mut sol.vel;
        rhs[DOF * i] += t.f_i.x;
        rhs[DOF * i + 1] += t.f_i.y;
        rhs[DOF * i + 2] += t.t_i;
        rhs[DOF * j] -= t.f_i.x;
        rhs[DOF * j + 1] -= t.f_i.y;
        rhs[DOF * j + 2] += t.t_j;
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
mod tests {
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
