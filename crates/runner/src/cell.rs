//! The cell of a scene: the boundary the runner can build, mirror and checkpoint, the
//! initial state in it, and whether it is large enough for the interaction reach.

use crate::engine::State;
use crate::{LARGE_RADIUS, RunError, Scene, packing};
use oddflow_boundary::{Boundary, KR_HENCKY_PERIOD, KraynikReinelt, LeesEdwards};
use oddflow_geometry::{Mat2, Mat2Ext, Vec2};
use serde::{Serialize, de::DeserializeOwned};

/// A boundary the runner can build, mirror and checkpoint.
pub(crate) trait Cell: Boundary + Serialize + DeserializeOwned {
    fn build(side: f64, rate: f64, mirrored: bool) -> Self;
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
