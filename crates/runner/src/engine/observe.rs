//! Observation: stress samples, per-contact lists for snapshots, and other read-only
//! views of the engine (none of them changes the dynamics).

use super::{Engine, Profile, Solution};
use crate::angles::AngleSums;
use crate::sampling::Sample;
use crate::sources::Sources;
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw, spring_force};
use oddflow_geometry::{Mat2Ext, PairGeometry, Sym2, Vec2, Vec2Ext};
use oddflow_lubrication::{PairVelocity, pair_resistance};
use oddflow_rheology::StressSource;

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Stress and structure of the configuration `sol` was solved at, with its velocities;
    /// `dt_implicit` as in the solve (the implicit springs' forces at the end of the step).
    /// Records a stress sample of the step's solve when one is due.
    pub(super) fn sample_if_due(&mut self, sol: &Solution, dt_implicit: Option<f64>) {
        if self.st.sampler.due(self.st.strain) {
            self.counters.stress.resume();
            let mut angles = AngleSums::default();
            let s = self.sample_into(sol, dt_implicit, Some(&mut angles));
            self.st.sampler.record(s);
            self.st.sampler.angles.record(s.strain, &angles);
            self.counters.stress.pause();
        }
    }

    #[cfg(test)]
    pub(crate) fn sample(&self, sol: &Solution, dt_implicit: Option<f64>) -> Sample {
        self.sample_into(sol, dt_implicit, None)
    }

    /// [`Engine::sample`], also filing each contact by the angle of its normal into
    /// `angles` when given.
    fn sample_into(
        &self,
        sol: &Solution,
        dt_implicit: Option<f64>,
        mut angles: Option<&mut AngleSums>,
    ) -> Sample {
        let e = self.st.cell.strain_rate();
        let bg = self.background();
        let mut stress = oddflow_rheology::StressBySource::default();
        let (mut contacts, mut stuck) = (0usize, 0usize);
        let mut fabric = Sym2::ZERO;
        let (mut max_overlap, mut max_stretch): (f64, f64) = (0.0, 0.0);
        // the parts by source, beside the two sums the total is made of (so that the
        // total keeps its bits)
        let mut src = Sources::default();
        for (k, pr) in self.st.pairs.iter().enumerate() {
            let (g, c) = (&sol.geo[k], &self.st.contacts[k]);
            let (i, j) = (pr.i as usize, pr.j as usize);
            let Some(s) = self.pair_stresslet(sol, g, c, (i, j), e) else {
                continue;
            };
            if c.active {
                contacts += 1;
                fabric += g.normal.sym_outer(g.normal);
                stuck += usize::from(c.stuck);
                max_overlap = max_overlap.max(-g.gap);
                max_stretch = max_stretch.max(c.stretch.abs());
                let dv = sol.u(j) - sol.u(i) + bg.gamma.mul_vec(g.separation);
                let (slip, _) = super::assembly::relative_motion(g, &sol.vel, i, j, bg);
                let force = self.spring(g, c, dt_implicit).force_after(g, dv, slip);
                stress.add(StressSource::Contact, s + g.separation.sym_outer(force));
                src.add_contact(s, g, force, c.stuck, F::TANGENTIAL);
                if let Some(a) = angles.as_deref_mut() {
                    a.add_contact(g, force, c.stuck, F::TANGENTIAL);
                }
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
        let lubrication = stress.parts[StressSource::Lubrication as usize];
        src.finish(scale, e * 2.0, lubrication, self.mean_spin(sol));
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
            sources: src,
        }
    }

    /// The stresslet of a pair (i, j) of geometry `g` and state `c` under the velocities
    /// of `sol` and the strain rate `e`, or `None` when it does not interact.
    #[inline]
    fn pair_stresslet(
        &self,
        sol: &Solution,
        g: &PairGeometry,
        c: &ContactState,
        (i, j): (usize, usize),
        e: Sym2,
    ) -> Option<Sym2> {
        let (cs, cl) = self.coefficients(g, c)?;
        let res = pair_resistance(g.radius_i, g.radius_j, cs, cl);
        let v = PairVelocity {
            u_i: sol.u(i),
            w_i: sol.w(i),
            u_j: sol.u(j),
            w_j: sol.w(j),
        };
        Some(res.stresslet(g.normal, &v, e))
    }

    /// ⟨Ω − Ω∞⟩ of the small and of the large particles, from the velocities of `sol`
    /// (solved relative to the flow); 0 for a size the scene does not have.
    fn mean_spin(&self, sol: &Solution) -> [f64; 2] {
        let (mut sum, mut count) = ([0.0; 2], [0usize; 2]);
        for (p, &a) in self.radii.iter().enumerate() {
            let k = usize::from(a > 0.5 * (1.0 + crate::LARGE_RADIUS));
            sum[k] += sol.w(p);
            count[k] += 1;
        }
        std::array::from_fn(|k| {
            if count[k] > 0 {
                sum[k] / count[k] as f64
            } else {
                0.0
            }
        })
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
            ..self.counters.profile()
        }
    }

    /// Velocities relative to the flow (U', Ω') of particle p from the last solve.
    pub(crate) fn velocity(&self, p: usize) -> (Vec2, f64) {
        (self.sol.u(p), self.sol.w(p))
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

/// Views for the engine's tests.
#[cfg(test)]
impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// Solves at the current positions into the engine's own solution.
    pub(crate) fn solve(&mut self, dt_implicit: Option<f64>) -> Result<(), String> {
        self.with_solution(|e, sol| e.solve_into(sol, dt_implicit))
    }

    /// The consistency pass on the engine's own solution.
    pub(crate) fn consistent(&mut self) -> Result<(), String> {
        self.with_solution(|e, sol| {
            let bg = e.background();
            e.make_consistent(sol, bg)
        })
    }

    /// (surface slip, centres' tangential relative velocity w) of contact k under the
    /// engine's own solution.
    pub(crate) fn motion(&self, k: usize) -> (f64, f64) {
        let bg = self.background();
        self.pair_motion(&self.sol, &self.sol.vel, k, bg)
    }

    /// Gap h of contact k at the current positions.
    pub(crate) fn gap(&self, k: usize) -> f64 {
        self.geometry(self.st.cell.basis(), &self.st.pairs[k]).gap
    }
}
