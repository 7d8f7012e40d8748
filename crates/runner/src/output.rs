//! Files a run writes: the time series (CSV), snapshots in extended XYZ (read by OVITO and
//! ASE) with a companion contact list, the summary, and checkpoints. Every file is written
//! to a temporary name, synced and renamed, so it is either complete or absent.

use std::fs;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temp file, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            fs::create_dir_all(dir)?;
        }
    }
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)?;
    if let Some(dir) = path.parent() {
        if let Ok(d) = fs::File::open(if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        }) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// One particle of a snapshot.
pub(crate) struct SnapshotParticle {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) radius: f64,
    pub(crate) vx: f64,
    pub(crate) vy: f64,
    pub(crate) spin: f64,
}

/// Extended XYZ text of a configuration. `lattice` holds the two basis vectors.
pub(crate) fn xyz(particles: &[SnapshotParticle], lattice: [[f64; 2]; 2], strain: f64) -> String {
    let mut s = format!(
        "{}\nLattice=\"{} {} 0 {} {} 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:spin:R:1 strain={strain} pbc=\"T T F\"\n",
        particles.len(),
        lattice[0][0],
        lattice[0][1],
        lattice[1][0],
        lattice[1][1]
    );
    for p in particles {
        let species = if p.radius > 1.0 { "L" } else { "S" };
        s.push_str(&format!(
            "{species} {:.10} {:.10} 0 {} {:.6e} {:.6e} 0 {:.6e}\n",
            p.x, p.y, p.radius, p.vx, p.vy, p.spin
        ));
    }
    s
}

/// CSV of the contacts of a snapshot.
pub(crate) fn contacts_csv(
    list: &[(usize, usize, oddflow_geometry::Vec2, f64, f64, bool)],
) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let head = [
        "i",
        "j",
        "rx",
        "ry",
        "normal_force",
        "tangential_force",
        "stuck",
    ];
    w.write_record(head)
        .expect("a CSV record written to memory");
    for (i, j, r, fnorm, ft, stuck) in list {
        w.write_record([
            i.to_string(),
            j.to_string(),
            format!("{:.10}", r.x),
            format!("{:.10}", r.y),
            format!("{fnorm:e}"),
            format!("{ft:e}"),
            u8::from(*stuck).to_string(),
        ])
        .expect("a CSV record written to memory");
    }
    let bytes = w.into_inner().expect("a CSV flushed to memory");
    String::from_utf8(bytes).expect("CSV of numbers is UTF-8")
}
