//! The cell of a scene: the boundary the runner can build, mirror and checkpoint, the
//! initial state in it, and whether it is large enough for the interaction reach.

use crate::engine::State;
use crate::{Initial, LARGE_RADIUS, RunError, Scene, packing};
use oddflow_boundary::{Boundary, KR_ANGLE, KR_HENCKY_PERIOD, KraynikReinelt, LeesEdwards};
use oddflow_geometry::{Mat2, Mat2Ext, Vec2};
use serde::{Serialize, de::DeserializeOwned};

/// A boundary the runner can build, mirror and checkpoint.
pub(crate) trait Cell: Boundary + Serialize + DeserializeOwned {
    fn build(side: f64, rate: f64, mirrored: bool) -> Self;
    /// The cell whose basis is `h` (columns a1, a2) at some point of its deformation
    /// cycle, or why `h` is not one.
    fn from_basis(h: Mat2, rate: f64) -> Result<Self, String>;
    /// Mirror of a position for `init_mirror` (x → −x in shear, y → −y in extension).
    fn mirror(x: Vec2) -> Vec2;
    /// Smallest height of the cell over its deformation cycle, relative to its side.
    fn min_height_ratio() -> f64;
    fn basis_of(&self) -> Mat2 {
        self.basis()
    }
}

impl Cell for LeesEdwards {
    fn build(side: f64, rate: f64, _: bool) -> Self {
        LeesEdwards::new(side, side, rate)
    }
    /// a1 = (L, 0), a2 = (s, L) with |s| ≤ L/2: the square cell sheared by s.
    fn from_basis(h: Mat2, rate: f64) -> Result<Self, String> {
        let (l, s) = (h.m11, h.m12);
        let fits = l > 0.0
            && h.m21.abs() <= 1e-9 * l
            && (h.m22 - l).abs() <= 1e-9 * l
            && s.abs() <= 0.5 * l * (1.0 + 1e-9);
        if !fits {
            return Err(format!(
                "the shear (Lees–Edwards) cell has a1 = (L, 0) and a2 = (s, L) with |s| ≤ L/2; this one has a1 = ({}, {}), a2 = ({}, {})",
                h.m11, h.m21, h.m12, h.m22
            ));
        }
        let mut cell = LeesEdwards::new(l, l, rate);
        cell.shift = s;
        Ok(cell)
    }
    fn mirror(x: Vec2) -> Vec2 {
        Vec2::new(-x.x, x.y)
    }
    fn min_height_ratio() -> f64 {
        1.0 / (1.0f64 + 0.25).sqrt()
    }
}

impl Cell for KraynikReinelt {
    fn build(side: f64, rate: f64, mirrored: bool) -> Self {
        KraynikReinelt::new(side, rate, mirrored)
    }
    /// diag(f, 1/f) R with f = exp(rate·e), e in [0, the Hencky period], and R the
    /// reference cell of side l at the Kraynik–Reinelt angle (or its mirror image).
    fn from_basis(h: Mat2, rate: f64) -> Result<Self, String> {
        let fl = h.m11.hypot(h.m12);
        let l_over_f = h.m21.hypot(h.m22);
        let f = (fl / l_over_f).sqrt();
        let e = f.ln() / rate;
        let refused = || {
            format!(
                "the extension (Kraynik–Reinelt) cell is diag(f, 1/f) times the reference cell at angle {KR_ANGLE} rad, with f = exp(rate e) and e in [0, {KR_HENCKY_PERIOD}]; this one, a1 = ({}, {}), a2 = ({}, {}), is not",
                h.m11, h.m21, h.m12, h.m22
            )
        };
        if !(fl > 0.0 && l_over_f > 0.0 && (-1e-9..=KR_HENCKY_PERIOD + 1e-9).contains(&e)) {
            return Err(refused());
        }
        let mut cell = KraynikReinelt::new((fl * l_over_f).sqrt(), rate, h.m22 < 0.0);
        cell.hencky = e.clamp(0.0, KR_HENCKY_PERIOD);
        cell.reference = cell.stretch(cell.hencky).inv().compose(h);
        let canonical = KraynikReinelt::new((fl * l_over_f).sqrt(), rate, h.m22 < 0.0).reference;
        let gap = [
            cell.reference.m11 - canonical.m11,
            cell.reference.m12 - canonical.m12,
            cell.reference.m21 - canonical.m21,
            cell.reference.m22 - canonical.m22,
        ];
        if gap.iter().any(|d| d.abs() > 1e-9 * fl.max(l_over_f)) {
            return Err(refused());
        }
        Ok(cell)
    }
    fn mirror(x: Vec2) -> Vec2 {
        Vec2::new(x.x, -x.y)
    }
    fn min_height_ratio() -> f64 {
        let cell = KraynikReinelt::new(1.0, 1.0, false);
        (0..=200)
            .map(|k| {
                let h = cell
                    .stretch(KR_HENCKY_PERIOD * k as f64 / 200.0)
                    .compose(cell.reference);
                let area = h.det().abs();
                (area / h.col0().norm()).min(area / h.col1().norm())
            })
            .fold(f64::INFINITY, f64::min)
    }
}

pub(crate) fn initial_state<B: Cell>(
    scene: &Scene,
    radii: &[f64],
    side: f64,
) -> Result<State<B>, RunError> {
    let cell0 = B::build(side, scene.rate_sign(), false);
    let h = cell0.basis();
    let mut x = packing::pack(h, radii, scene.phi, scene.seed).map_err(RunError::Packing)?;
    let cell = if scene.init_mirror {
        // exact negation of one coordinate; the engine wraps both runs the same way
        for p in x.iter_mut() {
            *p = B::mirror(*p);
        }
        B::build(side, scene.rate_sign(), true)
    } else {
        cell0
    };
    Ok(State::fresh(
        cell,
        x,
        scene.numerics.sample_every,
        scene.average_from,
    ))
}

/// The state at strain 0 of the configuration `init` (positions in the order of
/// `radii`): its cell taken as it is, so that the flow goes on from the cell's shift or
/// phase; the positions wrapped into it.
pub(crate) fn given_state<B: Cell>(
    scene: &Scene,
    radii: &[f64],
    init: &Initial,
) -> Result<State<B>, RunError> {
    let [a1, a2] = init.basis;
    let h = Mat2::new(a1[0], a2[0], a1[1], a2[1]);
    let cell = B::from_basis(h, scene.rate_sign()).map_err(RunError::InvalidScene)?;
    if init.positions.len() != radii.len() {
        return Err(RunError::InvalidScene(format!(
            "the initial configuration has {} particles, the scene {}",
            init.positions.len(),
            radii.len()
        )));
    }
    let x = init
        .positions
        .iter()
        .map(|p| Vec2::new(p[0], p[1]))
        .collect();
    Ok(State::fresh(
        cell,
        x,
        scene.numerics.sample_every,
        scene.average_from,
    ))
}

pub(crate) fn check_cell_size<B: Cell>(scene: &Scene, side: f64) -> Result<(), RunError> {
    let reach = 2.0 * LARGE_RADIUS * (1.0 + 0.5 * scene.numerics.h_max) + scene.numerics.skin;
    let min_height = side * B::min_height_ratio();
    if min_height < 2.0 * reach {
        let radii = packing::radii(scene.particles);
        let per_particle = packing::cell_area(&radii, scene.phi) / scene.particles as f64;
        let need = ((2.0 * reach / B::min_height_ratio()).powi(2) / per_particle).ceil() as usize;
        return Err(RunError::InvalidScene(format!(
            "particles = {}: too few for the {} cell at phi = {} (its smallest height {:.2} must exceed twice the interaction reach {:.2}); need at least {need}",
            scene.particles, scene.flow, scene.phi, min_height, reach
        )));
    }
    Ok(())
}
