//! Checkpoints: the full state of a run with its scene, written atomically at a fixed
//! strain interval and when a run is stopped, and read back to resume bit for bit.

use crate::cell::Cell;
use crate::engine::State;
use crate::{RunError, RunOptions, Scene, write_atomic};
use serde::Serialize;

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
    if parsed.scene != *scene {
        tracing::warn!(path = %ck.path.display(), "checkpoint belongs to another scene; starting afresh");
        return None;
    }
    tracing::info!(strain = parsed.state.strain, "resuming from checkpoint");
    Some(parsed.state)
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
