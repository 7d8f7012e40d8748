//! Helpers: a fresh directory per test and a small fake results database, made through
//! the orchestrator's own store (migrations, registration, claiming, completing), with the
//! orchestrator's deterministic fake results.

use std::path::{Path, PathBuf};

use oddflow_orchestrator::{Campaign, Owner, SqliteStore, Store, StoreOptions, fake_result};

/// A fresh, empty directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("report-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The fake campaign: every model and flow at φ = 0.5 and 0.7, both signs, two seeds.
pub const CAMPAIGN: &str = "name = \"fake\"\nparticles = 100\nstrain = 2.0\naverage_from = 1.0\n\
    [grid]\nmodels = [\"smooth\", \"gear\", \"ratchet-cw\", \"ratchet-ccw\"]\nflows = [\"shear\", \"extension\"]\n\
    phi = [0.5, 0.7]\nrates = [1, -1]\nseeds = [1, 2]\n";

/// Jobs of [`CAMPAIGN`].
pub const JOBS: usize = 4 * 2 * 2 * 2 * 2;

/// The build recorded with the first half of the finished jobs of [`fake_database`]; the
/// rest are stored without one, as before builds were recorded.
pub const TEST_BUILD: &str = "0.1.0 (0123456789ab)";

/// Creates `db` with [`CAMPAIGN`] registered and every job finished with a fake result
/// (all but `leave_pending` of them).
pub fn fake_database(db: &Path, leave_pending: usize) {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        let store = SqliteStore::open(db, &StoreOptions::default())
            .await
            .unwrap();
        let campaign = Campaign::from_toml(CAMPAIGN, Path::new("fake.toml")).unwrap();
        store.register(&campaign, None).await.unwrap();
        let owner = Owner::current();
        let finished = JOBS - leave_pending;
        for i in 0..finished {
            let job = store
                .claim("fake", &owner, "test/w0")
                .await
                .unwrap()
                .expect("a pending job");
            if i < finished / 2 {
                store.note_build(&job, TEST_BUILD).await.unwrap();
            }
            assert!(
                store
                    .complete(&job, &owner, &fake_result(&job.scene))
                    .await
                    .unwrap()
            );
        }
        store.close().await;
    });
}

/// Writes a tiny snapshot (three particles, two contacts) as `dir/<model>/snapshot_0001.0000.xyz`.
pub fn fake_snapshot(dir: &Path, model: &str) {
    let d = dir.join(model);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("snapshot_0001.0000.xyz"),
        "3\nLattice=\"10 0 0 1 10 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:spin:R:1 strain=1 pbc=\"T T F\"\n\
         S 0.0 0.0 0 1 0 0 0 0\nL 2.3 0.5 0 1.4 0 0 0 0\nS -4.5 0.1 0 1 0 0 0 0\n",
    )
    .unwrap();
    std::fs::write(
        d.join("snapshot_0001.0000_contacts.csv"),
        "i,j,rx,ry,normal_force,tangential_force,stuck\n0,1,2.3,0.5,1.5e-1,0,1\n0,2,-1.9,0.1,5e-2,0,0\n",
    )
    .unwrap();
}
