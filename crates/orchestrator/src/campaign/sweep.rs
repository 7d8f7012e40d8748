//! Sweep axes of a campaign grid: the spring constants, the lubrication regularisation δ
//! and the ratchets' friction coefficients as grid axes (`grid.kn`, `grid.kn_scale`,
//! `grid.kt`, `grid.kt_over_kn`, `grid.delta`, `grid.mu_lock`, `grid.mu_free`).
//!
//! Each axis multiplies the jobs of the models it acts on: the stiffness and δ every
//! model, k_t the frictional models, μ_lock and μ_free the ratchets; a model it does not
//! act on runs once. Each job records the values it ran with in its scene (so the job hash
//! covers them), and its variant label names the axes' values (so the views group by
//! them). `kn` is absolute and `kn_scale` a multiple of the k_n the job would have had (the
//! stiffness table's at its φ); either keeps k_t/k_n unless `kt` (absolute) or
//! `kt_over_kn` sets it. A μ_lock of ∞ and a μ_free of 0 are the defaults, so those jobs
//! are the very jobs of a campaign without the axis.
//!
//! `grid.design` says how the axes combine: `product` (the default) runs every
//! combination, `one-at-a-time` runs the baseline (no axis set) and each axis's values
//! with every other axis at the baseline, the design of a sensitivity study. A value that
//! gives the baseline scene again (k_n × 1, the table's k_t/k_n, the default δ or μ_lock)
//! is the baseline job itself.

use oddflow_runner::{Flow, MU_MAX, Model, Numerics, Scene};
use serde::{Deserialize, Serialize};

use super::file::{FrictionFile, GridFile, StiffnessFile};

/// Largest factor of `kn_scale` and `kt_over_kn`.
const FACTOR_MAX: f64 = 1e6;

/// How the sweep axes combine (`grid.design`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// Every combination of the axes' values.
    #[default]
    Product,
    /// The baseline, and each axis's values with the others at the baseline.
    OneAtATime,
}

impl Design {
    fn is_product(&self) -> bool {
        *self == Design::Product
    }

    fn parse(given: Option<&str>) -> Result<Design, String> {
        match given {
            None | Some("product") => Ok(Design::Product),
            Some("one-at-a-time") => Ok(Design::OneAtATime),
            Some(other) => Err(format!(
                "grid.design: unknown value {other:?}; allowed: product, one-at-a-time"
            )),
        }
    }
}

/// The checked sweep axes (empty: none).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// How the axes combine (left out of the definition for the product).
    #[serde(default, skip_serializing_if = "Design::is_product")]
    pub design: Design,
    /// Normal spring constants k_n.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kn: Vec<f64>,
    /// Multiples of the stiffness table's k_n.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kn_scale: Vec<f64>,
    /// Tangential spring constants k_t.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kt: Vec<f64>,
    /// Ratios k_t/k_n.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kt_over_kn: Vec<f64>,
    /// Lubrication regularisations δ.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub delta: Vec<f64>,
    /// Friction coefficients of engaged ratchet teeth (∞ allowed; JSON has no ∞, so the
    /// stored definition holds it as null, read back as ∞).
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "infinite_from_null"
    )]
    pub mu_lock: Vec<f64>,
    /// Friction coefficients of free ratchet teeth.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mu_free: Vec<f64>,
}

/// Reads a list of numbers in which null stands for ∞ (as serde_json writes ∞).
fn infinite_from_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v: Vec<Option<f64>> = Deserialize::deserialize(d)?;
    Ok(v.into_iter().map(|x| x.unwrap_or(f64::INFINITY)).collect())
}

/// One point of the sweep: the value of each axis that has one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Point {
    kn: Option<f64>,
    kn_scale: Option<f64>,
    kt: Option<f64>,
    kt_over_kn: Option<f64>,
    delta: Option<f64>,
    mu_lock: Option<f64>,
    mu_free: Option<f64>,
}

/// What the sweep's checks need from the rest of the file.
pub(super) struct Context<'a> {
    pub(super) models: &'a [Model],
    pub(super) numerics: &'a Numerics,
    pub(super) stiffness: &'a [StiffnessFile],
    pub(super) friction: &'a [FrictionFile],
}

impl Sweep {
    /// Whether the grid has no sweep axis.
    pub fn is_empty(&self) -> bool {
        *self == Sweep::default()
    }

    /// The axes of `grid`, checked: values in range and not repeated, no two axes for one
    /// setting, no axis beside another way of setting it, and each axis acting on some
    /// model of the grid. Errors name the field, the value and what is allowed.
    pub(super) fn check(grid: &GridFile, cx: &Context) -> Result<Sweep, String> {
        let s = Sweep {
            design: Design::parse(grid.design.as_deref())?,
            kn: grid.kn.clone(),
            kn_scale: grid.kn_scale.clone(),
            kt: grid.kt.clone(),
            kt_over_kn: grid.kt_over_kn.clone(),
            delta: grid.delta.clone(),
            mu_lock: grid.mu_lock.clone(),
            mu_free: grid.mu_free.clone(),
        };
        for (name, values) in s.axes() {
            check_values(name, values)?;
        }
        s.check_exclusive(cx)?;
        s.check_used(cx.models)?;
        Ok(s)
    }

    fn axes(&self) -> [(&'static str, &[f64]); 7] {
        [
            ("kn", &self.kn),
            ("kn_scale", &self.kn_scale),
            ("kt", &self.kt),
            ("kt_over_kn", &self.kt_over_kn),
            ("delta", &self.delta),
            ("mu_lock", &self.mu_lock),
            ("mu_free", &self.mu_free),
        ]
    }

    fn check_exclusive(&self, cx: &Context) -> Result<(), String> {
        let both = |a: &[f64], b: &[f64], what: &str| {
            if !a.is_empty() && !b.is_empty() {
                Err(format!("grid.{what}: give one of the two axes"))
            } else {
                Ok(())
            }
        };
        both(&self.kn, &self.kn_scale, "kn and grid.kn_scale")?;
        both(&self.kt, &self.kt_over_kn, "kt and grid.kt_over_kn")?;
        let springs = !(self.kn.is_empty()
            && self.kn_scale.is_empty()
            && self.kt.is_empty()
            && self.kt_over_kn.is_empty());
        if springs && !cx.stiffness.is_empty() {
            return Err("grid.kn/kn_scale/kt/kt_over_kn and [[stiffness]] both set the spring constants: use one of them".into());
        }
        let absolute = !(self.kn.is_empty() && self.kt.is_empty());
        if absolute && (cx.numerics.kn.is_some() || cx.numerics.kt.is_some()) {
            return Err(
                "grid.kn/kt and numerics.kn/kt both set the spring constants: use one of them"
                    .into(),
            );
        }
        if !self.delta.is_empty() && cx.numerics.delta != Numerics::default().delta {
            return Err("grid.delta and numerics.delta both set δ: use one of them".into());
        }
        let friction: [(&str, &[f64], fn(&FrictionFile) -> bool); 2] = [
            ("mu_lock", &self.mu_lock, |f| f.mu_lock.is_some()),
            ("mu_free", &self.mu_free, |f| f.mu_free.is_some()),
        ];
        for (axis, values, set) in friction {
            if !values.is_empty() && cx.friction.iter().any(set) {
                return Err(format!(
                    "grid.{axis} and [[friction]] entries with {axis} both set it: use one of them"
                ));
            }
        }
        Ok(())
    }

    fn check_used(&self, models: &[Model]) -> Result<(), String> {
        let frictional = models.iter().any(|m| m.frictional());
        let ratchet = models.iter().any(|m| m.ratchet());
        for (axis, values, used, who) in [
            (
                "kt",
                &self.kt,
                frictional,
                "smooth particles have no tangential springs",
            ),
            (
                "kt_over_kn",
                &self.kt_over_kn,
                frictional,
                "smooth particles have no tangential springs",
            ),
            (
                "mu_lock",
                &self.mu_lock,
                ratchet,
                "only the ratchets' teeth engage",
            ),
            (
                "mu_free",
                &self.mu_free,
                ratchet,
                "only the ratchets' teeth engage",
            ),
        ] {
            if !values.is_empty() && !used {
                let names: Vec<&str> = models.iter().map(|m| m.name()).collect();
                return Err(format!(
                    "grid.{axis}: no model of the grid ({}) has a use for it ({who})",
                    names.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// The sweep points of `model`: the product of the axes that act on it (or, one at a
    /// time, the default point and then each axis alone), one default point when none does.
    pub(super) fn points(&self, model: Model) -> Vec<Point> {
        if self.design == Design::OneAtATime {
            return self.points_one_at_a_time(model);
        }
        let axis = |v: &[f64], acts: bool| -> Vec<Option<f64>> {
            if v.is_empty() || !acts {
                vec![None]
            } else {
                v.iter().map(|&x| Some(x)).collect()
            }
        };
        let mut out = Vec::new();
        for kn in axis(&self.kn, true) {
            for kn_scale in axis(&self.kn_scale, true) {
                for kt in axis(&self.kt, model.frictional()) {
                    for kt_over_kn in axis(&self.kt_over_kn, model.frictional()) {
                        for delta in axis(&self.delta, true) {
                            for mu_lock in axis(&self.mu_lock, model.ratchet()) {
                                for mu_free in axis(&self.mu_free, model.ratchet()) {
                                    out.push(Point {
                                        kn,
                                        kn_scale,
                                        kt,
                                        kt_over_kn,
                                        delta,
                                        mu_lock,
                                        mu_free,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

impl Sweep {
    fn points_one_at_a_time(&self, model: Model) -> Vec<Point> {
        let (frictional, ratchet) = (model.frictional(), model.ratchet());
        type Set = fn(&mut Point, f64);
        let axes: [(&[f64], bool, Set); 7] = [
            (&self.kn, true, |p, v| p.kn = Some(v)),
            (&self.kn_scale, true, |p, v| p.kn_scale = Some(v)),
            (&self.kt, frictional, |p, v| p.kt = Some(v)),
            (&self.kt_over_kn, frictional, |p, v| p.kt_over_kn = Some(v)),
            (&self.delta, true, |p, v| p.delta = Some(v)),
            (&self.mu_lock, ratchet, |p, v| p.mu_lock = Some(v)),
            (&self.mu_free, ratchet, |p, v| p.mu_free = Some(v)),
        ];
        let mut out = vec![Point::default()];
        for (values, acts, set) in axes {
            for &v in values.iter().filter(|_| acts) {
                let mut p = Point::default();
                set(&mut p, v);
                out.push(p);
            }
        }
        out
    }
}

/// Each value finite (μ_lock may be ∞), not repeated, and in the range the runner allows
/// for the setting it makes.
fn check_values(axis: &str, values: &[f64]) -> Result<(), String> {
    for (i, &v) in values.iter().enumerate() {
        if values[..i].contains(&v) {
            return Err(format!("grid.{axis}: {v} appears twice"));
        }
        let bad = |allowed: String| {
            Err(format!(
                "grid.{axis}[{i}] = {v}: allowed range is {allowed}"
            ))
        };
        match axis {
            "kn_scale" | "kt_over_kn" if !(v.is_finite() && v > 0.0 && v <= FACTOR_MAX) => {
                return bad(format!("(0, {FACTOR_MAX}]"));
            }
            "mu_lock" if v == f64::INFINITY => {}
            "mu_lock" | "mu_free" if !(v.is_finite() && (0.0..=MU_MAX).contains(&v)) => {
                return bad(format!(
                    "[0, {MU_MAX}]{}",
                    if axis == "mu_lock" { " or inf" } else { "" }
                ));
            }
            "kn" | "kt" | "delta" => {
                let mut probe = Scene::new(Model::Gear, Flow::Shear, 0.5, 1, 1, 100, 1.0);
                let p = Point {
                    kn: (axis == "kn").then_some(v),
                    kt: (axis == "kt").then_some(v),
                    delta: (axis == "delta").then_some(v),
                    ..Point::default()
                };
                p.apply(&mut probe);
                probe
                    .validate()
                    .map_err(|e| format!("grid.{axis}[{i}] = {v}: {e}"))?;
            }
            _ => {}
        }
    }
    Ok(())
}

impl Point {
    /// Sets the point's values on a scene whose springs are already resolved.
    pub(super) fn apply(&self, scene: &mut Scene) {
        let (kn0, kt0) = scene.stiffness();
        let kn = self.kn.or(self.kn_scale.map(|f| f * kn0)).unwrap_or(kn0);
        let kt = self
            .kt
            .or(self.kt_over_kn.map(|r| r * kn))
            .unwrap_or(if kn == kn0 { kt0 } else { kt0 * (kn / kn0) });
        scene.numerics.kn = Some(kn);
        if scene.model.frictional() {
            scene.numerics.kt = Some(kt);
        }
        if let Some(d) = self.delta {
            scene.numerics.delta = d;
        }
        if let Some(mu) = self.mu_lock {
            scene.mu_lock = mu.is_finite().then_some(mu);
        }
        if let Some(mu) = self.mu_free {
            scene.mu_free = (mu != 0.0).then_some(mu);
        }
    }

    /// The spring and δ axes' values, as a label (`kn_scale=3 kt_over_kn=0.5`; empty for
    /// none). μ_lock and μ_free are in the scene's own variant label.
    pub(super) fn label(&self) -> String {
        let mut parts = Vec::new();
        for (key, v) in [
            ("kn", self.kn),
            ("kn_scale", self.kn_scale),
            ("kt", self.kt),
            ("kt_over_kn", self.kt_over_kn),
            ("delta", self.delta),
        ] {
            if let Some(v) = v {
                parts.push(format!("{key}={v}"));
            }
        }
        parts.join(" ")
    }
}
