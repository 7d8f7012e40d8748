//! Step control by the rates the stress depends on ([`StepControl::PairRms`], numerics
//! revision 3), and by the error of a step in them ([`StepControl::Error`], revision 4)
//! or in the stress ([`StepControl::Stress`], revision 5, the default).
//!
//! The stress is a sum over interacting pairs: lubrication forces of the gaps within the
//! cut-off, spring forces of the overlaps and of the tangential stretches. In one explicit
//! step a pair's gap or overlap changes by dt·v_n and a stretch by dt·slip, so the error the
//! step makes in the stress is set by those pair rates in an average over pairs, not by
//! the fastest particle. The control takes dt = d_max / max(1, s) with s the root mean
//! square of the pair rates, the norm of adaptive step control over many components
//! (E. Hairer, S. P. Nørsett and G. Wanner, *Solving Ordinary Differential Equations I*,
//! Springer 1993, §II.4; G. Söderlind, "Digital filters in adaptive time-stepping", ACM
//! TOMS 29, 2003, on controlling steps by such a norm); the maximum of the old control is
//! what grows with N. The rates are those of the step's own solve, so the rule keeps no
//! state beyond the step and a resumed run takes the same steps.
//!
//! Two caps keep what the norm averages away safe, each local to what it concerns: a
//! closing pair covers at most [`OVERLAP_ROOM`] of its remaining distance to the overlap
//! bound in one step, and a particle moves at most [`SKIN_SHARE`] of the neighbour skin in
//! one step relative to the flow (so that no pair passes through the skin unlisted). A
//! particle that takes part in no interacting pair enters only the second, which at the
//! default skin binds only at non-affine speeds above 12.5 a|ṡ| (d_max = 2e-3), where the
//! old control took steps over six times shorter.
//!
//! The control by the step's error ([`StepControl::Error`], numerics revision 4) keeps the
//! local error of the pair quantities at a tolerance instead. An explicit Euler step moves
//! every gap, overlap and stretch with the rate of its start; Heun's method would move it
//! with the mean of the rates at the start and at the end. Their difference,
//! ½ dt (r(tₙ₊₁) − r(tₙ)), is the classical embedded estimate of Euler's local error
//! (Hairer, Nørsett and Wanner, §II.4; for overdamped particles, F. Sammüller and
//! M. Schmidt, "Adaptive Brownian dynamics", J. Chem. Phys. 155, 134107 (2021)), and the
//! rates at the end of one step are those the next step solves for anyway, so it costs no
//! solve. The estimate of the step just taken is the root mean square over the interacting
//! pairs of ½ dt |Δr|, with r the normal rate and the surface slip of contacts that carry
//! a spring; the rattlers enter it only through the pairs they are in. A PI controller
//! (G. Söderlind, "Digital filters in adaptive time-stepping", ACM TOMS 29, 2003: H211PI)
//! sets the step after next from the last two estimates, since the step about to be taken
//! must be known before its solve when springs are implicit, and the caps of `pair-rms`
//! plus one on the affine flow's stretch of the neighbour list bound it where safety
//! needs it. What the control carries from step to step ([`ControlMemory`]) is saved in
//! checkpoints, so a resumed run takes the same steps.
//!
//! The control by the stress's error ([`StepControl::Stress`]) is the same controller on
//! another norm: each pair's errors in its gap and stretch weighted by how much its force
//! changes with them, summed relative to the pairs' force dipoles ([`Engine::stress_error`]).
//!
//! [`StepControl::Error`]: crate::scene::StepControl::Error
//! [`StepControl::Stress`]: crate::scene::StepControl::Stress

use super::Background;
use super::assembly::{gap_rate, relative_motion};
use super::neighbours::gradient_norm;
use super::{Engine, OVERLAP_BOUND, Solution};
use crate::scene::{Integrator, StepControl};
use oddflow_boundary::Boundary;
use oddflow_contact::{ContactState, FrictionLaw};
use oddflow_geometry::PairGeometry;
use oddflow_lubrication::pair_resistance;
use serde::{Deserialize, Serialize};

/// Share of its room to the overlap bound that a closing pair may cover in one step.
pub(super) const OVERLAP_ROOM: f64 = 0.25;
/// Share of the neighbour skin that a particle may move in one step (relative to the flow):
/// the list is rebuilt after the step in which a particle may have moved half the skin, so
/// a pair can come at most twice this share of the skin closer than the list guarantees,
/// within that one step.
pub(super) const SKIN_SHARE: f64 = 0.25;

/// Exponent of each of the last two error estimates in the PI controller: H211PI's
/// β₁ = β₂ = 1/6 (Söderlind 2003, Table 1) over the order k = 2 of the estimate (a local
/// error ∝ dt²).
const PI_BETA: f64 = 1.0 / 12.0;
/// Safety factor on the controller's step, and the most one step may grow or shrink by.
const PI_SAFETY: f64 = 0.9;
const PI_GROWTH: f64 = 2.0;
const PI_SHRINK: f64 = 0.2;

/// What [`StepControl::Error`] carries from one step to the next (empty under the other
/// controls, and then left out of checkpoints).
///
/// [`StepControl::Error`]: crate::scene::StepControl::Error
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct ControlMemory {
    /// The velocities (relative to the flow) of the last step's solve.
    pub(crate) vel: Vec<f64>,
    /// The length of the last step.
    pub(crate) dt: f64,
    /// The error estimate of the step before it (0: none yet).
    pub(crate) error: f64,
    /// The step planned for the next solve (0: none yet).
    pub(crate) next: f64,
}

impl ControlMemory {
    pub(crate) fn is_empty(&self) -> bool {
        self.vel.is_empty() && self.next == 0.0
    }
}

/// What the control found in one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PairRates {
    /// Interacting pairs counted.
    pub(crate) pairs: usize,
    /// Root mean square of the pair rates (0 without interacting pairs).
    pub(crate) rms: f64,
    /// Longest step the caps allow (∞ when none binds).
    pub(crate) cap: f64,
}

/// Longest step in which a pair closing at `vn` covers at most [`OVERLAP_ROOM`] of its
/// room to the overlap bound (∞ for a pair that is not closing).
fn closing_cap(g: &PairGeometry, vn: f64) -> f64 {
    if vn < 0.0 {
        // at the bound itself the run stops on the overlap check
        let room = (OVERLAP_BOUND + g.gap).max(1e-9);
        OVERLAP_ROOM * room / -vn
    } else {
        f64::INFINITY
    }
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The interacting pairs (active contacts, and gaps inside the lubrication cut-off) at
    /// the geometry of `sol`: index, contact state, geometry and particles (i, j).
    fn interacting<'a>(
        &'a self,
        sol: &'a Solution,
    ) -> impl Iterator<Item = (usize, &'a ContactState, &'a PairGeometry, (usize, usize))> + 'a
    {
        (0..self.st.pairs.len()).filter_map(move |k| {
            let (c, g) = (&self.st.contacts[k], &sol.geo[k]);
            let pr = self.st.pairs[k];
            self.coefficients(g, c)
                .map(|_| (k, c, g, (pr.i as usize, pr.j as usize)))
        })
    }

    /// The rates of the interacting pairs and the caps under the velocities of `sol`, in
    /// one pass over the pairs.
    pub(crate) fn pair_rates(&self, sol: &Solution, bg: Background) -> PairRates {
        let mut sum = 0.0;
        let mut pairs = 0usize;
        let mut cap = f64::INFINITY;
        let v = &sol.vel;
        for (k, c, g, (i, j)) in self.interacting(sol) {
            let vn = gap_rate(g, v, i, j, bg);
            let mut rate2 = vn * vn;
            if F::TANGENTIAL && c.active && self.spring_on(c) {
                let (slip, _) = self.pair_motion(sol, v, k, bg);
                rate2 += slip * slip;
            }
            sum += rate2;
            pairs += 1;
            cap = cap.min(closing_cap(g, vn));
        }
        let rms = if pairs > 0 {
            (sum / pairs as f64).sqrt()
        } else {
            0.0
        };
        PairRates {
            pairs,
            rms,
            cap: cap.min(self.skin_cap(sol)),
        }
    }

    /// Longest step the closing pairs allow under the velocities of `sol` (∞ when none
    /// binds): no closing pair covers more than [`OVERLAP_ROOM`] of its room to the overlap
    /// bound. With [`Engine::skin_cap`], the caps of [`Engine::pair_rates`] without its rates.
    fn closing_caps(&self, sol: &Solution, bg: Background) -> f64 {
        self.interacting(sol)
            .map(|(_, _, g, (i, j))| closing_cap(g, gap_rate(g, &sol.vel, i, j, bg)))
            .fold(f64::INFINITY, f64::min)
    }

    /// Longest step in which no particle moves more than [`SKIN_SHARE`] of the neighbour
    /// skin relative to the flow (∞ when every particle follows it).
    fn skin_cap(&self, sol: &Solution) -> f64 {
        let skin = SKIN_SHARE * self.scene.numerics.skin;
        let mut cap = f64::INFINITY;
        for p in 0..self.radii.len() {
            let u = sol.u(p).norm();
            if u > 0.0 {
                cap = cap.min(skin / u);
            }
        }
        cap
    }

    /// The speed that sets the step under [`StepControl::PairRms`]: dt = d_max / speed is
    /// the shorter of d_max / max(1, rms) and the caps.
    ///
    /// [`StepControl::PairRms`]: crate::scene::StepControl::PairRms
    pub(super) fn pair_rms_speed(&self, sol: &Solution, bg: Background) -> f64 {
        let r = self.pair_rates(sol, bg);
        let d_max = self.scene.numerics.d_max;
        r.rms.max(1.0).max(d_max / r.cap)
    }
}

/// What the step control fixes before the solve: the step planned (what implicit springs
/// are linearised over, and what a control by the error takes), the run's bound on the
/// step, and whether the springs are implicit in the solve.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepPlan {
    /// The step planned before the solve, at most `max_dt`.
    pub(crate) dt: f64,
    /// The run's bound on this step (the next sample or the end of the run).
    pub(crate) max_dt: f64,
    /// Whether the solve linearises springs implicitly over `dt`
    /// ([`Integrator::ImplicitSprings`], [`Integrator::ImplicitContacts`]).
    pub(crate) implicit_springs: bool,
}

impl StepPlan {
    /// The step the solve linearises its implicit springs over, if it does.
    #[inline]
    pub(crate) fn implicit(&self) -> Option<f64> {
        self.implicit_springs.then_some(self.dt)
    }
}

impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The step control before the solve: implicit springs are linearised over a step set
    /// by the previous step's speeds, or planned by the error control.
    pub(super) fn plan(&self, max_dt: f64) -> StepPlan {
        let n = &self.scene.numerics;
        let dt = if n.step_control.by_error() {
            self.planned_step().min(max_dt)
        } else {
            (n.d_max / self.st.last_speed.max(1.0)).min(max_dt)
        };
        StepPlan {
            dt,
            max_dt,
            implicit_springs: matches!(
                n.integrator,
                Integrator::ImplicitSprings | Integrator::ImplicitContacts
            ),
        }
    }

    /// The step control after the solve (velocities in `sol`): this step's length under
    /// the scene's control, which remembers the speed that set it.
    /// Its time counts with the update of the contacts ([`Profile::contact_update`]).
    ///
    /// [`Profile::contact_update`]: super::Profile::contact_update
    pub(super) fn choose(&mut self, sol: &Solution, plan: &StepPlan, bg: Background) -> f64 {
        self.counters.control.choose.resume();
        let d_max = self.scene.numerics.d_max;
        let control = self.scene.numerics.step_control;
        let (speed, dt) = match control {
            StepControl::Error | StepControl::Stress => {
                let dt = self.error_control(sol, bg, plan.dt, !plan.implicit_springs);
                (d_max / dt, dt)
            }
            StepControl::Fastest | StepControl::PairRms => {
                let speed = if control == StepControl::Fastest {
                    self.fastest(sol, bg)
                } else {
                    self.pair_rms_speed(sol, bg)
                };
                let dt = if plan.implicit_springs {
                    plan.dt
                } else {
                    (d_max / speed).min(plan.max_dt)
                };
                (speed, dt)
            }
        };
        self.st.last_speed = speed;
        self.counters.control.choose.pause();
        dt
    }

    /// The speed that sets the step: the largest non-affine particle speed and contact
    /// surface slip, and at least 1 (in a|ṡ|).
    pub(super) fn fastest(&self, sol: &Solution, bg: Background) -> f64 {
        let mut speed: f64 = 1.0;
        for p in 0..self.radii.len() {
            speed = speed.max(sol.u(p).norm());
        }
        if F::TANGENTIAL {
            for k in 0..self.st.pairs.len() {
                if self.st.contacts[k].active {
                    let (slip, _) = self.pair_motion(sol, &sol.vel, k, bg);
                    speed = speed.max(slip.abs());
                }
            }
        }
        speed
    }

    /// Under [`StepControl::Error`]: the step planned for the solve about to be made (d_max
    /// before the first step).
    ///
    /// [`StepControl::Error`]: crate::scene::StepControl::Error
    fn planned_step(&self) -> f64 {
        let next = self.st.control.next;
        if next > 0.0 {
            next
        } else {
            self.scene.numerics.d_max
        }
    }

    /// Root mean square over the interacting pairs of the change of their rates (normal
    /// rate, and surface slip where a spring is on) from the velocities `before` to those
    /// of `sol`, both read at the geometry of `sol` (0 without interacting pairs).
    pub(crate) fn rate_change(&self, sol: &Solution, before: &[f64], bg: Background) -> f64 {
        let (mut sum, mut pairs) = (0.0, 0usize);
        for (_, c, g, (i, j)) in self.interacting(sol) {
            let dn = gap_rate(g, &sol.vel, i, j, bg) - gap_rate(g, before, i, j, bg);
            let mut change = dn * dn;
            if F::TANGENTIAL && c.active && self.spring_on(c) {
                let (now, _) = relative_motion(g, &sol.vel, i, j, bg);
                let (then, _) = relative_motion(g, before, i, j, bg);
                change += (now - then) * (now - then);
            }
            sum += change;
            pairs += 1;
        }
        if pairs > 0 {
            (sum / pairs as f64).sqrt()
        } else {
            0.0
        }
    }

    /// Under [`StepControl::Stress`]: the local error of the last step, of length `dt`,
    /// in the stress, relative to the stress's scale. Each interacting pair's errors in
    /// its gap (or overlap) and stretch, ½ dt |Δr| as in [`Engine::rate_change`], enter
    /// through how much its force changes with them: k_n ā and k_t ā for the springs of a
    /// contact (a sliding contact's stretch sits on the Coulomb cone and has none), and
    /// |F_n| c/ā for a lubricated gap, whose squeeze force goes as c = 1/(ĥ + δ). The sum
    /// of the force errors times the pairs' lengths is taken relative to the sum of the
    /// pairs' force dipoles r |F|, so that a pair counts by its share of the stress and a
    /// rattler not at all (0 without interacting pairs or forces).
    ///
    /// [`StepControl::Stress`]: crate::scene::StepControl::Stress
    pub(crate) fn stress_error(
        &self,
        sol: &Solution,
        before: &[f64],
        dt: f64,
        bg: Background,
    ) -> f64 {
        let (mut error, mut scale) = (0.0, 0.0);
        let (kn, kt) = (self.contact.kn, self.contact.kt);
        for (_, c, g, (i, j)) in self.interacting(sol) {
            let vn = gap_rate(g, &sol.vel, i, j, bg);
            let dn = 0.5 * dt * (vn - gap_rate(g, before, i, j, bg)).abs();
            let (slip, _) = relative_motion(g, &sol.vel, i, j, bg);
            let abar = g.mean_radius();
            let length = g.radius_i + g.radius_j;
            let (force, force_error) = if c.active {
                let normal = kn * abar * g.gap.abs();
                let mut force_error = kn * abar * dn;
                let mut tangential = 0.0;
                if F::TANGENTIAL && self.spring_on(c) {
                    tangential = kt * abar * c.stretch.abs();
                    if !c.sliding {
                        let (then, _) = relative_motion(g, before, i, j, bg);
                        force_error += kt * abar * 0.5 * dt * (slip - then).abs();
                    }
                }
                (normal + tangential, force_error)
            } else {
                // interacting pairs are those with coefficients
                let Some((cs, cl)) = self.coefficients(g, c) else {
                    continue;
                };
                let res = pair_resistance(g.radius_i, g.radius_j, cs, cl);
                let squeeze = res.xa[0].abs() * vn.abs();
                let shear = res.ya[0].abs() * slip.abs();
                (squeeze + shear, squeeze * cs * dn / abar)
            };
            error += length * force_error;
            scale += length * force;
        }
        if scale > 0.0 { error / scale } else { 0.0 }
    }

    /// The error control after the solve of a step (velocities in `sol`): estimates the
    /// last step's error, plans the step after this one and remembers what the next step
    /// needs. `planned` is this step's planned length (already bounded by the run's
    /// `max_dt`) and `explicit` whether this step may still be shortened to the caps of its
    /// own solve. Returns this step's length.
    fn error_control(
        &mut self,
        sol: &Solution,
        bg: Background,
        planned: f64,
        explicit: bool,
    ) -> f64 {
        let caps = [
            self.closing_caps(sol, bg),
            self.skin_cap(sol),
            self.affine_cap(bg),
        ];
        let cap = caps[0].min(caps[1]).min(caps[2]);
        let dt = if explicit { planned.min(cap) } else { planned };
        let tol = self.scene.numerics.error_tolerance();
        let memory = &self.st.control;
        let error = if memory.vel.len() != sol.vel.len() {
            0.0
        } else if self.scene.numerics.step_control == StepControl::Stress {
            self.stress_error(sol, &memory.vel, memory.dt, bg)
        } else {
            0.5 * memory.dt * self.rate_change(sol, &memory.vel, bg)
        };
        let ratio = |e: f64| if e > 0.0 { tol / e } else { f64::INFINITY };
        let earlier = if memory.error > 0.0 {
            memory.error
        } else {
            error
        };
        let factor = PI_SAFETY * ratio(error).powf(PI_BETA) * ratio(earlier).powf(PI_BETA);
        let factor = if factor.is_nan() { 1.0 } else { factor };
        let wanted = dt * factor.clamp(PI_SHRINK, PI_GROWTH);
        if wanted > cap {
            // which cap set the next step (the first of equal ones)
            let which = caps.iter().position(|&c| c == cap).unwrap_or(0);
            self.counters.control.cap_steps[which] += 1;
        }
        let memory = &mut self.st.control;
        memory.next = wanted.min(cap);
        memory.vel.clear();
        memory.vel.extend_from_slice(&sol.vel);
        memory.dt = dt;
        memory.error = error;
        self.counters.control.error_estimate += error;
        dt
    }

    /// Longest step over which the affine flow stretches the largest pair range by no more
    /// than [`SKIN_SHARE`] of the neighbour skin (∞ without flow).
    fn affine_cap(&self, bg: Background) -> f64 {
        let g = gradient_norm(bg);
        if g > 0.0 {
            SKIN_SHARE * self.scene.numerics.skin / (self.max_range * g)
        } else {
            f64::INFINITY
        }
    }
}

/// Views for the tests.
#[cfg(test)]
impl<B: Boundary, F: FrictionLaw> Engine<B, F> {
    /// The speeds that set the step under the old and the new control, dt = d_max / speed,
    /// for the engine's own solution with the velocities `vel` (relative to the flow).
    pub(crate) fn step_speeds(&self, vel: &[f64]) -> (f64, f64) {
        let mut sol = self.sol.clone();
        sol.vel.copy_from_slice(vel);
        let bg = self.background();
        (self.fastest(&sol, bg), self.pair_rms_speed(&sol, bg))
    }

    /// The error control's estimate and the step it plans after a step of length `dt`
    /// from the velocities `before` to `now` (engine's own geometry).
    pub(crate) fn error_plan(&mut self, before: &[f64], now: &[f64], dt: f64) -> (f64, f64) {
        let mut sol = self.sol.clone();
        sol.vel.copy_from_slice(now);
        self.st.control = ControlMemory {
            vel: before.to_vec(),
            dt,
            error: 0.0,
            next: dt,
        };
        let bg = self.background();
        self.error_control(&sol, bg, dt, true);
        (self.st.control.error, self.st.control.next)
    }
}
