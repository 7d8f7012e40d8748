//! The trajectory of a run (`RunOptions::trajectory_every`): frames every Δγ of strain,
//! appended to two files of the run's folder.
//!
//! - `trajectory.xyz`, multi-frame extended XYZ. Each frame's comment line carries the
//!   cell as it is at that frame, `Lattice="a1x a1y 0 a2x a2y 0 0 0 1"` (the sheared
//!   Lees–Edwards or the extended Kraynik–Reinelt basis) with `Origin="ox oy -0.5"`, its
//!   lower corner: every particle of the frame lies in origin + s₁a₁ + s₂a₂, 0 ≤ sᵢ ≤ 1.
//!   `Time=` and `strain=` are the strain |ṡ|t of the frame, `frame=` its index. Columns:
//!   species (`H` small, `He` large: element names, so that ASE reads them; the size is
//!   the radius column), position, radius, velocity, spin, and `id` (1 … N, the same
//!   particle in every frame). Numbers are written in Rust's shortest round-trip form, so
//!   a frame read back is the state's positions bit for bit.
//! - `contacts.dump`, a LAMMPS "dump local" file with one block per frame (`ITEM:
//!   TIMESTEP` is the frame index): `ITEM: NUMBER OF BONDS`, then one line per contact
//!   with the ids of the pair, the normal and tangential force, whether the contact is
//!   stuck (engaged teeth of a ratchet, sticking Coulomb contacts) and the separation
//!   r_j − r_i of the pair (the minimum image). OVITO loads it as bonds with a second Load
//!   trajectory modifier on top of trajectory.xyz, mapping the two id columns to
//!   Topology.A and Topology.B. Its `BOX BOUNDS` are the bounding box of the frame's cell
//!   (dump local has no general cell); the cell itself is trajectory.xyz's.
//!
//! Extended XYZ rather than one LAMMPS dump for both: OVITO and ASE read a general cell
//! with its origin from extended XYZ without a script, which LAMMPS's restricted triclinic
//! box cannot hold once the Kraynik–Reinelt cell has turned.
//!
//! A resumed run first cuts both files back to the frames its checkpoint had written
//! (a frame begun after it, or half written when the run was killed, is dropped), so the
//! files of a resumed run are those of an uninterrupted one, byte for byte.

use crate::cell::Cell;
use crate::engine::Engine;
use crate::{RunError, RunOptions};
use oddflow_boundary::wrap;
use oddflow_contact::FrictionLaw;
use oddflow_geometry::Mat2Ext;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// The trajectory's frames.
pub const TRAJECTORY: &str = "trajectory.xyz";
/// The contacts of each frame.
pub const CONTACTS: &str = "contacts.dump";
/// Most frames one run may ask for.
pub const FRAMES_MAX: f64 = 100_000.0;

/// The strain of frame `k`: k·Δγ (a product, so that no rounding piles up).
fn frame_strain(every: f64, k: u64) -> f64 {
    k as f64 * every
}

/// Cuts the trajectory files in `dir` back to their first `frames` frames: what a run
/// resumed from a checkpoint written after `frames` frames continues from (with no frame
/// yet, both files are started empty). A file holding fewer whole frames is refused by
/// name: it was changed since the checkpoint.
pub(crate) fn prepare(dir: &Path, frames: u64) -> Result<(), RunError> {
    std::fs::create_dir_all(dir)?;
    cut(&dir.join(TRAJECTORY), frames, xyz_frame_len)?;
    cut(&dir.join(CONTACTS), frames, dump_frame_len)
}

fn cut(path: &Path, frames: u64, frame_len: fn(&[&str]) -> Option<usize>) -> Result<(), RunError> {
    if frames == 0 {
        std::fs::File::create(path)?;
        return Ok(());
    }
    let text = std::fs::read(path).map_err(|e| refused(path, frames, &e.to_string()))?;
    let text = String::from_utf8_lossy(&text);
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let (mut line, mut bytes) = (0usize, 0usize);
    for k in 0..frames {
        let rest = &lines[line..];
        let Some(n) = frame_len(rest).filter(|&n| n <= rest.len()) else {
            return Err(refused(path, frames, &format!("frame {k} is incomplete")));
        };
        if !rest[n - 1].ends_with('\n') {
            return Err(refused(path, frames, &format!("frame {k} is incomplete")));
        }
        bytes += rest[..n].iter().map(|l| l.len()).sum::<usize>();
        line += n;
    }
    let f = std::fs::OpenOptions::new().write(true).open(path)?;
    f.set_len(bytes as u64)?;
    f.sync_all()?;
    Ok(())
}

fn refused(path: &Path, frames: u64, why: &str) -> RunError {
    RunError::Io(std::io::Error::other(format!(
        "{}: the checkpoint follows {frames} frames of it, but {why}; the file was changed since (it is left as it is)",
        path.display()
    )))
}

/// Lines of the extended-XYZ frame at the start of `lines`: the count, the comment, one
/// per particle.
fn xyz_frame_len(lines: &[&str]) -> Option<usize> {
    let n: usize = lines.first()?.trim().parse().ok()?;
    Some(n + 2)
}

/// Lines of the dump-local block at the start of `lines`: nine of header, one per bond.
fn dump_frame_len(lines: &[&str]) -> Option<usize> {
    (lines.first()?.trim() == "ITEM: TIMESTEP").then_some(())?;
    (lines.get(2)?.trim() == "ITEM: NUMBER OF BONDS").then_some(())?;
    let m: usize = lines.get(3)?.trim().parse().ok()?;
    Some(m + 9)
}

/// Appends the frames due at the engine's strain (every frame k·Δγ reached; at the end of
/// the run, those within rounding of it).
pub(crate) fn write_due<B: Cell, F: FrictionLaw>(
    engine: &mut Engine<B, F>,
    opts: &RunOptions<'_>,
) -> Result<(), RunError> {
    let (Some(dir), Some(every)) = (&opts.out_dir, opts.trajectory_every) else {
        return Ok(());
    };
    loop {
        let at = frame_strain(every, engine.st.next_frame);
        if engine.st.strain < at - 1e-12 || at > engine.scene.strain + 1e-9 * every {
            return Ok(());
        }
        let (xyz, dump) = frame_text(engine, engine.st.next_frame);
        append(&dir.join(TRAJECTORY), &xyz)?;
        append(&dir.join(CONTACTS), &dump)?;
        engine.st.next_frame += 1;
    }
}

fn append(path: &Path, text: &str) -> Result<(), RunError> {
    let mut f = std::fs::OpenOptions::new().append(true).open(path)?;
    f.write_all(text.as_bytes())?;
    // durable before any checkpoint that counts it
    f.sync_data()?;
    Ok(())
}

/// The extended-XYZ frame and the dump-local block of the engine's state as frame `k`.
fn frame_text<B: Cell, F: FrictionLaw>(engine: &Engine<B, F>, k: u64) -> (String, String) {
    let h = engine.st.cell.basis_of();
    let hinv = h.inv();
    let (a1, a2) = ([h.m11, h.m21], [h.m12, h.m22]);
    let origin = [-0.5 * (a1[0] + a2[0]), -0.5 * (a1[1] + a2[1])];
    let strain = engine.st.strain;
    let n = engine.radii.len();
    let mut xyz = format!(
        "{n}\nLattice=\"{} {} 0 {} {} 0 0 0 1\" Origin=\"{} {} -0.5\" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:spin:R:1:id:I:1 Time={strain} strain={strain} frame={k} units=\"length a (small radius), velocity a|rate|, spin |rate|, time strain\" pbc=\"T T F\"\n",
        a1[0], a1[1], a2[0], a2[1], origin[0], origin[1]
    );
    for p in 0..n {
        let x = wrap(h, hinv, engine.st.positions[p]);
        let (u, w) = engine.velocity(p);
        let r = engine.radii[p];
        let species = if r > 1.0 { "He" } else { "H" };
        let _ = writeln!(
            xyz,
            "{species} {} {} 0 {r} {} {} 0 {w} {}",
            x.x,
            x.y,
            u.x,
            u.y,
            p + 1
        );
    }
    let corners = [[0.0, 0.0], a1, a2, [a1[0] + a2[0], a1[1] + a2[1]]];
    let lo = |d: usize| origin[d] + corners.iter().map(|c| c[d]).fold(f64::MAX, f64::min);
    let hi = |d: usize| origin[d] + corners.iter().map(|c| c[d]).fold(f64::MIN, f64::max);
    let contacts = engine.contact_list();
    let mut dump = format!(
        "ITEM: TIMESTEP\n{k}\nITEM: NUMBER OF BONDS\n{}\nITEM: BOX BOUNDS pp pp ff\n{} {}\n{} {}\n-0.5 0.5\nITEM: BONDS id1 id2 normal_force tangential_force stuck rx ry\n",
        contacts.len(),
        lo(0),
        hi(0),
        lo(1),
        hi(1)
    );
    for (i, j, r, fnorm, ft, stuck) in contacts {
        let _ = writeln!(
            dump,
            "{} {} {fnorm} {ft} {} {} {}",
            i + 1,
            j + 1,
            u8::from(stuck),
            r.x,
            r.y
        );
    }
    (xyz, dump)
}

/// `--trajectory-every`'s check: a finite Δγ > 0 giving at most [`FRAMES_MAX`] frames over
/// `strain`.
pub fn check_every(every: f64, strain: f64) -> Result<(), String> {
    if !(every.is_finite() && every > 0.0) {
        return Err(format!(
            "trajectory-every = {every}: allowed range is (0, inf) strain"
        ));
    }
    if strain / every > FRAMES_MAX {
        return Err(format!(
            "trajectory-every = {every}: {:.0} frames over strain {strain}; allowed: at most {FRAMES_MAX} frames (Δγ ≥ {})",
            (strain / every).floor() + 1.0,
            strain / FRAMES_MAX
        ));
    }
    Ok(())
}
