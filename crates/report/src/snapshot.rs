//! Force-chain snapshots (the paper's Fig. 2c): reading the runner's snapshot files and,
//! where none exist yet, producing them by running the scene through the runner.
//!
//! Files, as `oddflow run --out DIR --snapshots S` writes them:
//! - `DIR/snapshot_{S:09.4}.xyz`: extended XYZ; line 1 the particle count, line 2 a header
//!   with `Lattice="L1x L1y 0 L2x L2y 0 0 0 1"`, then `species x y 0 radius vx vy 0 spin`.
//! - `DIR/snapshot_{S:09.4}_contacts.csv`: `i,j,rx,ry,normal_force,tangential_force,stuck`,
//!   where (rx, ry) is the separation from i to the image of j it touches.
//!
//! The report keeps one directory per model, `SNAPSHOTS/<model>/` (model as in campaign
//! files: `smooth`, `gear`, `ratchet-cw`, `ratchet-ccw`), and uses the latest snapshot in it.

use std::path::{Path, PathBuf};

use oddflow_runner::{Flow, Model, RunOptions, Scene};

use crate::error::ReportError;

/// One particle of a snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

/// One contact of a snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Separation from i to the touching image of j.
    pub r: (f64, f64),
    /// Normal force (positive: repulsive).
    pub normal_force: f64,
    /// Whether the contact is frictional (stuck) at this instant.
    pub stuck: bool,
}

/// A configuration with its contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// The two cell vectors L1, L2.
    pub lattice: [(f64, f64); 2],
    /// Strain of the snapshot, if the header gives it.
    pub strain: Option<f64>,
    /// Particles.
    pub particles: Vec<Particle>,
    /// Contacts.
    pub contacts: Vec<Contact>,
}

/// The runner's file name of a snapshot at strain `s`.
pub fn file_name(s: f64) -> String {
    format!("snapshot_{s:09.4}.xyz")
}

/// The contact list belonging to a snapshot file.
pub fn contacts_path(xyz: &Path) -> PathBuf {
    let stem = xyz
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("snapshot");
    xyz.with_file_name(format!("{stem}_contacts.csv"))
}

/// The latest snapshot (highest strain: the names are zero-padded) in `dir`, if any.
pub fn latest(dir: &Path) -> Option<PathBuf> {
    let entries = std::fs::read_dir(dir).ok()?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.starts_with("snapshot_") && name.ends_with(".xyz") && contacts_path(p).exists()
        })
        .collect();
    found.sort();
    found.pop()
}

fn bad(path: &Path, line: usize, message: impl Into<String>) -> ReportError {
    ReportError::Snapshot {
        path: path.to_owned(),
        line,
        message: message.into(),
    }
}

/// Reads a snapshot and its contact list.
pub fn read(xyz: &Path) -> Result<Snapshot, ReportError> {
    let text = std::fs::read_to_string(xyz).map_err(ReportError::io(xyz))?;
    let mut lines = text.lines();
    let count: usize = lines
        .next()
        .and_then(|l| l.trim().parse().ok())
        .ok_or_else(|| bad(xyz, 1, "first line must be the particle count"))?;
    let header = lines
        .next()
        .ok_or_else(|| bad(xyz, 2, "missing header line"))?;
    let (lattice, strain) = parse_header(header).map_err(|m| bad(xyz, 2, m))?;
    let particles = lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| parse_particle(l).map_err(|m| bad(xyz, k + 3, m)))
        .collect::<Result<Vec<_>, _>>()?;
    if particles.len() != count {
        return Err(bad(
            xyz,
            1,
            format!("announces {count} particles, file has {}", particles.len()),
        ));
    }
    let contacts = read_contacts(&contacts_path(xyz), count)?;
    Ok(Snapshot {
        lattice,
        strain,
        particles,
        contacts,
    })
}

fn parse_header(header: &str) -> Result<([(f64, f64); 2], Option<f64>), String> {
    let start = header
        .find("Lattice=\"")
        .ok_or("header lacks Lattice=\"...\"")?
        + "Lattice=\"".len();
    let end = header[start..]
        .find('"')
        .ok_or("unterminated Lattice value")?
        + start;
    let v: Vec<f64> = header[start..end]
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| format!("Lattice value {t:?} is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 9 {
        return Err(format!("Lattice has {} numbers, expected 9", v.len()));
    }
    let strain = header
        .split_whitespace()
        .find_map(|t| t.strip_prefix("strain="))
        .and_then(|s| s.parse().ok());
    Ok(([(v[0], v[1]), (v[3], v[4])], strain))
}

fn parse_particle(line: &str) -> Result<Particle, String> {
    let t: Vec<&str> = line.split_whitespace().collect();
    if t.len() < 5 {
        return Err(format!(
            "expected `species x y z radius ...`, got {} fields",
            t.len()
        ));
    }
    let f = |k: usize| {
        t[k].parse::<f64>()
            .map_err(|_| format!("field {} = {:?} is not a number", k + 1, t[k]))
    };
    Ok(Particle {
        x: f(1)?,
        y: f(2)?,
        radius: f(4)?,
    })
}

fn read_contacts(path: &Path, count: usize) -> Result<Vec<Contact>, ReportError> {
    let text = std::fs::read_to_string(path).map_err(ReportError::io(path))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| bad(path, 1, format!("header: {e}")))?
        .clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(path, 1, format!("no column {name:?}")))
    };
    let (ci, cj, crx, cry, cf, cs) = (
        col("i")?,
        col("j")?,
        col("rx")?,
        col("ry")?,
        col("normal_force")?,
        col("stuck")?,
    );
    let mut out = Vec::new();
    for record in reader.records() {
        let t = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            bad(path, line, e.to_string())
        })?;
        let line = t.position().map_or(0, |p| p.line() as usize);
        if t.iter().all(str::is_empty) {
            continue;
        }
        let field = |c: usize| {
            t.get(c)
                .ok_or_else(|| bad(path, line, format!("missing column {}", &header[c])))
        };
        let num = |c: usize| -> Result<f64, ReportError> {
            let s = field(c)?;
            s.parse().map_err(|_| {
                bad(
                    path,
                    line,
                    format!("{} = {s:?} is not a number", &header[c]),
                )
            })
        };
        let index = |c: usize| -> Result<usize, ReportError> {
            let s = field(c)?;
            s.parse().ok().filter(|&i| i < count).ok_or_else(|| {
                let what = format!(
                    "{} = {s:?} is not a particle index below {count}",
                    &header[c]
                );
                bad(path, line, what)
            })
        };
        out.push(Contact {
            i: index(ci)?,
            j: index(cj)?,
            r: (num(crx)?, num(cry)?),
            normal_force: num(cf)?,
            stuck: field(cs)? == "1",
        });
    }
    Ok(out)
}

/// How the report gets its snapshots.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotPlan {
    /// `SNAPSHOTS` of the per-model layout.
    pub dir: PathBuf,
    /// Strain of snapshots the report produces itself.
    pub strain: f64,
    /// Particle count of those runs.
    pub particles: usize,
}

/// The areal fraction of the paper's snapshots.
pub const SNAPSHOT_PHI: f64 = 0.65;

/// The scene of a snapshot run: the stored scene of the campaign (`base`) or, when the
/// campaign has no shear job of this model, a fresh one; in both cases shear at φ = 0.65,
/// positive rate, seed 1, with the plan's strain and particle count.
pub fn scene_for(model: Model, base: Option<Scene>, plan: &SnapshotPlan) -> Scene {
    let mut scene = base.unwrap_or_else(|| {
        Scene::new(
            model,
            Flow::Shear,
            SNAPSHOT_PHI,
            1,
            1,
            plan.particles,
            plan.strain,
        )
    });
    if !crate::data::same_phi(scene.phi, SNAPSHOT_PHI) {
        // Spring constants chosen for another φ do not carry over: use the runner's table.
        scene.numerics.kn = None;
        scene.numerics.kt = None;
    }
    scene.model = model;
    scene.flow = Flow::Shear;
    scene.phi = SNAPSHOT_PHI;
    scene.rate = 1;
    scene.seed = 1;
    scene.init_mirror = false;
    scene.particles = plan.particles;
    scene.strain = plan.strain;
    // Averages are not used; keep the start inside the run so the runner has a window.
    scene.average_from = Some(
        scene
            .average_from
            .unwrap_or(oddflow_runner::ENGAGEMENT_FROM)
            .min(0.5 * plan.strain),
    );
    scene
}

/// The snapshot of `model`: the latest existing file in `plan.dir/<model>/`, or one made
/// now by running `scene`.
pub fn obtain(model: Model, scene: &Scene, plan: &SnapshotPlan) -> Result<PathBuf, ReportError> {
    let dir = plan.dir.join(model.name());
    if let Some(existing) = latest(&dir) {
        tracing::info!(model = %model, file = %existing.display(), "using the existing snapshot");
        return Ok(existing);
    }
    tracing::info!(model = %model, particles = scene.particles, strain = scene.strain, "running shear at phi = 0.65 for a force-chain snapshot");
    let opts = RunOptions {
        out_dir: Some(dir.clone()),
        snapshot_strains: vec![scene.strain],
        ..RunOptions::default()
    };
    oddflow_runner::run(scene, &opts).map_err(|cause| ReportError::SnapshotRun {
        model: model.name().into(),
        phi: scene.phi,
        cause,
    })?;
    let path = dir.join(file_name(scene.strain));
    if !path.exists() || !contacts_path(&path).exists() {
        return Err(ReportError::Snapshot {
            path,
            line: 0,
            message: "the runner did not write this snapshot".into(),
        });
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_follow_the_runner() {
        assert_eq!(file_name(5.0), "snapshot_0005.0000.xyz");
        assert_eq!(
            contacts_path(Path::new("d/snapshot_0005.0000.xyz")),
            Path::new("d/snapshot_0005.0000_contacts.csv")
        );
    }

    #[test]
    fn header_gives_lattice_and_strain() {
        let h = "Lattice=\"10 0 0 2.5 10 0 0 0 1\" Properties=species:S:1 strain=5 pbc=\"T T F\"";
        assert_eq!(
            parse_header(h).unwrap(),
            ([(10.0, 0.0), (2.5, 10.0)], Some(5.0))
        );
        assert!(
            parse_header("Properties=x")
                .unwrap_err()
                .contains("Lattice")
        );
    }

    #[test]
    fn malformed_particle_line_names_the_field() {
        let err = parse_particle("S 1.0 abc 0 1").unwrap_err();
        assert!(err.contains("field 3") && err.contains("abc"), "{err}");
    }

    #[test]
    fn snapshot_scene_is_shear_at_065_seed_1() {
        let plan = SnapshotPlan {
            dir: "x".into(),
            strain: 5.0,
            particles: 150,
        };
        let mut base = Scene::new(Model::Gear, Flow::Shear, 0.7, -1, 4, 3000, 20.0);
        base.numerics.kn = Some(3e4);
        let s = scene_for(Model::Gear, Some(base), &plan);
        assert_eq!(
            (s.phi, s.rate, s.seed, s.particles, s.strain),
            (0.65, 1, 1, 150, 5.0)
        );
        assert_eq!(
            s.numerics.kn, None,
            "stiffness of another φ is not carried over"
        );
        assert!(s.validate().is_ok());
    }
}
