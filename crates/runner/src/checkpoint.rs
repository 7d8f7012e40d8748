//! Checkpoints: the full state of a run with its scene, written atomically at a fixed
//! strain interval and when a run is stopped, and read back to resume bit for bit.

use crate::cell::Cell;
use crate::engine::State;
use crate::{Flow, RunError, RunOptions, Scene, write_atomic};
use oddflow_boundary::{KraynikReinelt, LeesEdwards};
use serde::Serialize;
use std::path::Path;

#[derive(Serialize, serde::Deserialize)]
struct Checkpoint<B> {
    scene: Scene,
    state: State<B>,
}

pub(crate) fn load_checkpoint<B: Cell>(scene: &Scene, opts: &RunOptions<'_>) -> Option<State<B>> {
    let ck = opts.checkpoint.as_ref()?;
    let bytes = std::fs::read(&ck.path).ok()?;
    let parsed: Checkpoint<B> = match serde_json::from_slice(&bytes) {
        Ok(p) => p,
        Err(e) => {
            // e.g. written by an oddflow whose vectors were stored as {x, y}, not [x, y]
            tracing::warn!(path = %ck.path.display(), "checkpoint does not parse ({e}); starting afresh");
            return None;
        }
    };
    if !continues(&parsed.scene, parsed.state.strain, scene) {
        tracing::warn!(path = %ck.path.display(), "checkpoint belongs to another scene; starting afresh");
        return None;
    }
    tracing::info!(strain = parsed.state.strain, "resuming from checkpoint");
    Some(parsed.state)
}

/// Whether a checkpoint of `stored` at strain `reached` continues into `scene`: the same
/// scene, or the same but for its total strain when the strain reached lies before the
/// new end. Nothing before the last step depends on the total strain (only that step is
/// cut to end on it, and a checkpoint is never written after it), so a run resumed to a
/// longer or shorter total is the same bits as an uninterrupted run of that total.
fn continues(stored: &Scene, reached: f64, scene: &Scene) -> bool {
    if stored == scene {
        return true;
    }
    let mut same = stored.clone();
    same.strain = scene.strain;
    same == *scene && reached < scene.strain - 1e-12
}

/// What a checkpoint file holds, read in full (scene and state) before a run resumes from
/// it: the scene it belongs to and the strain it reached.
#[derive(Clone, Debug)]
pub struct CheckpointInfo {
    /// The scene of the run that wrote it.
    pub scene: Scene,
    /// The strain reached.
    pub strain: f64,
    /// The steps taken.
    pub steps: u64,
}

/// Reads and checks a checkpoint file: it must parse completely under this build, scene
/// and state, so that a run given it resumes rather than starting afresh.
pub fn read_checkpoint(path: &Path) -> Result<CheckpointInfo, String> {
    #[derive(serde::Deserialize)]
    struct Head {
        scene: Scene,
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot be read: {e}"))?;
    let head: Head = serde_json::from_slice(&bytes).map_err(|e| format!("does not parse: {e}"))?;
    head.scene
        .validate()
        .map_err(|e| format!("holds an invalid scene: {e}"))?;
    let n = head.scene.particles;
    let (strain, steps) = match head.scene.flow {
        Flow::Shear => reached::<LeesEdwards>(&bytes, n)?,
        Flow::Extension => reached::<KraynikReinelt>(&bytes, n)?,
    };
    Ok(CheckpointInfo {
        scene: head.scene,
        strain,
        steps,
    })
}

/// The strain and steps of a checkpoint of a cell `B` with `n` particles, whose state
/// must be whole: finite positions, one per particle, and one contact state per pair.
fn reached<B: Cell>(bytes: &[u8], n: usize) -> Result<(f64, u64), String> {
    let ck: Checkpoint<B> =
        serde_json::from_slice(bytes).map_err(|e| format!("does not parse: {e}"))?;
    let st = &ck.state;
    if !(st.strain.is_finite() && st.strain >= 0.0) {
        return Err(format!("holds the strain {}", st.strain));
    }
    if st.positions.len() != n
        || st
            .positions
            .iter()
            .any(|x| !(x.x.is_finite() && x.y.is_finite()))
    {
        return Err(format!(
            "holds {} positions (finite ones for the scene's {n} particles expected)",
            st.positions.len()
        ));
    }
    if let Some(p) = st.pairs.iter().find(|p| p.i >= p.j || p.j as usize >= n) {
        return Err(format!(
            "holds the pair ({}, {}) of particles 0 … {}",
            p.i,
            p.j,
            n - 1
        ));
    }
    if st.pairs.len() != st.contacts.len() {
        return Err(format!(
            "holds {} pairs but {} contact states",
            st.pairs.len(),
            st.contacts.len()
        ));
    }
    Ok((st.strain, st.steps))
}

pub(crate) fn save_checkpoint<B: Cell>(
    scene: &Scene,
    state: &State<B>,
    opts: &RunOptions<'_>,
) -> Result<(), RunError> {
    if let Some(ck) = &opts.checkpoint {
        let bytes = serde_json::to_vec(&Checkpoint {
            scene: scene.clone(),
            state: state.clone(),
        })
        .map_err(|e| RunError::Io(std::io::Error::other(e)))?;
        write_atomic(&ck.path, &bytes)?;
    }
    Ok(())
}

/// Writes a checkpoint when the strain reached has come to the next checkpoint strain (not
/// before the first step), and moves that strain on past the one reached.
pub(crate) fn save_if_due<B: Cell>(
    scene: &Scene,
    st: &mut State<B>,
    opts: &RunOptions<'_>,
) -> Result<(), RunError> {
    let Some(every) = opts.checkpoint.as_ref().map(|c| c.every) else {
        return Ok(());
    };
    if st.strain >= st.next_checkpoint - 1e-12 {
        while st.next_checkpoint <= st.strain + 1e-12 {
            st.next_checkpoint += every;
        }
        if st.steps > 0 {
            save_checkpoint(scene, st, opts)?;
        }
    }
    Ok(())
}
