//! The friction laws, fixed for a whole scene and chosen once (monomorphised).

/// Relative tangential speeds below this keep the previous ratchet state (docs/physics.md §3.2).
pub const STICK_THRESHOLD: f64 = 1e-12;

/// Tangential behaviour of a contact; fixed for a whole scene.
pub trait FrictionLaw: Copy + Send + Sync + Default + 'static {
    /// `false` lets the scene drop tangential stretch bookkeeping and contact torques.
    const TANGENTIAL: bool;
    /// Whether the sticking state depends on the motion (ratchets).
    const SWITCHING: bool;
    /// Whether the contact sticks (μ = ∞), given its decision variable `d` (the law's
    /// [`FrictionLaw::decision`] of the motion its rule reads) and its previous state.
    fn sticks_on(d: f64, previous: bool) -> bool;
    /// Whether the contact sticks, given w = (U_j − U_i)·(e_z × n), the tangential
    /// relative velocity of the centres, and its previous state: [`FrictionLaw::sticks_on`]
    /// of its decision variable.
    #[inline]
    fn sticks(w: f64, previous: bool) -> bool {
        Self::sticks_on(Self::decision(w), previous)
    }
    /// The decision variable χ·w of a switching law: the contact wants to stick while it
    /// is positive and to slide while it is negative (w itself for non-switching laws,
    /// which never consult it).
    #[inline]
    fn decision(w: f64) -> f64 {
        w
    }
}

/// Smooth particles, μ = 0.
#[derive(Clone, Copy, Debug, Default)]
pub struct Frictionless;
/// Gear-like particles, μ = ∞.
#[derive(Clone, Copy, Debug, Default)]
pub struct InfinitelyFrictional;
/// Symmetric Coulomb friction: contacts stick like gear-like ones, and the engine caps
/// their spring at μ|F_n| (μ is a per-scene number, so it is not part of the type).
pub type Coulomb = InfinitelyFrictional;
/// Ratchets: `CLOCKWISE = true` is ratchet I (χ = +1), `false` ratchet II (χ = −1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Ratchet<const CLOCKWISE: bool>;

impl FrictionLaw for Frictionless {
    const TANGENTIAL: bool = false;
    const SWITCHING: bool = false;
    #[inline]
    fn sticks_on(_: f64, _: bool) -> bool {
        false
    }
}

impl FrictionLaw for InfinitelyFrictional {
    const TANGENTIAL: bool = true;
    const SWITCHING: bool = false;
    #[inline]
    fn sticks_on(_: f64, _: bool) -> bool {
        true
    }
}

impl<const CLOCKWISE: bool> FrictionLaw for Ratchet<CLOCKWISE> {
    const TANGENTIAL: bool = true;
    const SWITCHING: bool = true;
    #[inline]
    fn sticks_on(d: f64, previous: bool) -> bool {
        // Teeth catch when the neighbour moves against them: χ·w > 0 (docs/physics.md §3.2).
        if d.abs() < STICK_THRESHOLD {
            previous
        } else {
            d > 0.0
        }
    }
    #[inline]
    fn decision(w: f64) -> f64 {
        if CLOCKWISE { w } else { -w }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratchets_are_each_others_mirror() {
        for w in [-1.0, -1e-3, 1e-3, 2.0] {
            assert_eq!(
                Ratchet::<true>::sticks(w, false),
                Ratchet::<false>::sticks(-w, false)
            );
            assert_ne!(
                Ratchet::<true>::sticks(w, false),
                Ratchet::<false>::sticks(w, false)
            );
        }
        assert!(Ratchet::<true>::sticks(1.0, false));
        assert!(!Ratchet::<true>::sticks(-1.0, true));
        // below the threshold the state is kept
        assert!(Ratchet::<true>::sticks(-1e-14, true));
        assert!(!Ratchet::<true>::sticks(1e-14, false));
    }

    #[test]
    fn a_decision_variable_reads_the_same_for_either_chirality() {
        // the chirality is in the decision variable: both ratchets stick on a positive one
        for d in [-1.0, -1e-3, 1e-3, 2.0] {
            assert_eq!(Ratchet::<true>::sticks_on(d, false), d > 0.0);
            assert_eq!(Ratchet::<false>::sticks_on(d, false), d > 0.0);
            assert_eq!(
                Ratchet::<false>::sticks(-d, false),
                Ratchet::<false>::sticks_on(d, false)
            );
        }
        assert!(Ratchet::<false>::sticks_on(1e-14, true));
        assert!(InfinitelyFrictional::sticks_on(-1.0, false));
        assert!(!Frictionless::sticks_on(1.0, true));
    }
}
