//! One colour and marker per integrator, the same in every figure that compares them
//! (the bench's cost–error front): integrators differ in both, so a panel stays readable
//! in grey scale and its legend needs one entry per integrator.

use oddflow_runner::Integrator;
use plotters::style::RGBColor;

use super::{Marker, SeriesStyle};

/// The style of each integrator, in [`Integrator::ALL`]'s order.
pub const INTEGRATOR_STYLES: [(Integrator, SeriesStyle); 5] = [
    (
        Integrator::Euler,
        SeriesStyle {
            color: RGBColor(31, 119, 180),
            marker: Marker::Circle,
        },
    ),
    (
        Integrator::Midpoint,
        SeriesStyle {
            color: RGBColor(214, 39, 40),
            marker: Marker::Square,
        },
    ),
    (
        Integrator::ImplicitSprings,
        SeriesStyle {
            color: RGBColor(44, 160, 44),
            marker: Marker::TriangleUp,
        },
    ),
    (
        Integrator::ImplicitContacts,
        SeriesStyle {
            color: RGBColor(148, 103, 189),
            marker: Marker::TriangleDown,
        },
    ),
    (
        Integrator::ImplicitStretch,
        SeriesStyle {
            color: RGBColor(255, 127, 14),
            marker: Marker::Diamond,
        },
    ),
];

/// The style of `integrator`.
pub fn integrator_style(integrator: Integrator) -> SeriesStyle {
    INTEGRATOR_STYLES
        .iter()
        .find(|(i, _)| *i == integrator)
        .map_or(INTEGRATOR_STYLES[0].1, |(_, s)| *s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_integrator_has_its_own_colour_and_marker() {
        let listed: Vec<Integrator> = INTEGRATOR_STYLES.iter().map(|(i, _)| *i).collect();
        assert_eq!(listed, Integrator::ALL.to_vec());
        for (a, (ia, sa)) in INTEGRATOR_STYLES.iter().enumerate() {
            assert_eq!(integrator_style(*ia), *sa);
            for (ib, sb) in &INTEGRATOR_STYLES[a + 1..] {
                assert_ne!(sa.color, sb.color, "{ia:?} and {ib:?} share a colour");
                assert_ne!(sa.marker, sb.marker, "{ia:?} and {ib:?} share a marker");
            }
        }
    }
}
