-- Campaigns, jobs, attempts and results: the state of every campaign lives here.
-- Times are Unix seconds (REAL). A merged migration never changes; add a new file instead.

-- One row per campaign name; `revision` points at the current set of jobs.
CREATE TABLE campaigns (
    name        TEXT PRIMARY KEY,
    revision    TEXT NOT NULL,
    symmetry    TEXT NOT NULL CHECK (symmetry IN ('simulate', 'derive')),
    source_file TEXT,
    updated_at  REAL NOT NULL
);

-- Every definition a campaign has had; a changed parameter gives a new revision.
CREATE TABLE campaign_revisions (
    campaign   TEXT NOT NULL,
    revision   TEXT NOT NULL,
    definition TEXT NOT NULL,       -- canonical JSON of the checked campaign
    created_at REAL NOT NULL,
    PRIMARY KEY (campaign, revision)
);

-- One row per job: the unit of work, keyed by its state point and a hash of the rest.
CREATE TABLE jobs (
    id           TEXT PRIMARY KEY,  -- FNV-1a 64 of the canonical JSON {campaign, scene}
    campaign     TEXT NOT NULL,
    model        TEXT NOT NULL,
    flow         TEXT NOT NULL,
    phi          REAL NOT NULL,
    sign         INTEGER NOT NULL CHECK (sign IN (1, -1)),
    seed         INTEGER NOT NULL,
    params_hash  TEXT NOT NULL,     -- FNV-1a 64 of the scene without the five key fields
    scene        TEXT NOT NULL,     -- canonical JSON of the runner's Scene
    state        TEXT NOT NULL DEFAULT 'pending'
                 CHECK (state IN ('pending', 'running', 'done', 'failed', 'derived')),
    derived_from TEXT REFERENCES jobs (id) DEFERRABLE INITIALLY DEFERRED,
    transform    TEXT CHECK (transform IN ('reflect', 'rotate', 'reflect-rotate')),
    odd_parity   INTEGER NOT NULL DEFAULT 1 CHECK (odd_parity IN (1, -1)),
    attempts     INTEGER NOT NULL DEFAULT 0,
    completions  INTEGER NOT NULL DEFAULT 0,
    worker       TEXT,
    owner_host   TEXT,
    owner_pid    INTEGER,
    owner_start  INTEGER,          -- start time of the owner process (clock ticks since boot)
    created_at   REAL NOT NULL,
    started_at   REAL,
    finished_at  REAL,
    heartbeat_at REAL,             -- lease: refreshed while the job runs
    progress     REAL,             -- strain reached, refreshed with the heartbeat
    error        TEXT,
    UNIQUE (campaign, model, flow, phi, sign, seed, params_hash)
);
CREATE INDEX jobs_campaign_state ON jobs (campaign, state);
CREATE INDEX jobs_state ON jobs (state);

-- Which jobs make up which revision of a campaign.
CREATE TABLE campaign_jobs (
    campaign TEXT NOT NULL,
    revision TEXT NOT NULL,
    job_id   TEXT NOT NULL REFERENCES jobs (id),
    PRIMARY KEY (campaign, revision, job_id),
    FOREIGN KEY (campaign, revision) REFERENCES campaign_revisions (campaign, revision)
) WITHOUT ROWID;

-- One row per claim of a job: who ran it, when, and how it ended.
CREATE TABLE attempts (
    job_id      TEXT NOT NULL REFERENCES jobs (id),
    attempt     INTEGER NOT NULL,
    worker      TEXT NOT NULL,
    owner_host  TEXT NOT NULL,
    owner_pid   INTEGER NOT NULL,
    owner_start INTEGER NOT NULL,
    resumed     INTEGER NOT NULL DEFAULT 0,  -- 1 when a checkpoint existed at the start
    started_at  REAL NOT NULL,
    ended_at    REAL,
    outcome     TEXT CHECK (outcome IN ('done', 'failed', 'retry', 'interrupted', 'abandoned')),
    detail      TEXT,
    PRIMARY KEY (job_id, attempt)
);

-- One row per finished job: the runner's RunResult as columns plus its full JSON.
CREATE TABLE results (
    job_id             TEXT PRIMARY KEY REFERENCES jobs (id),
    eta                REAL NOT NULL,
    eta_se             REAL NOT NULL,
    lambda             REAL NOT NULL,
    lambda_se          REAL NOT NULL,
    lambda_over_eta    REAL NOT NULL,
    lambda_over_eta_se REAL NOT NULL,
    theta              REAL NOT NULL,
    n1                 REAL,
    psi1               REAL,
    p                  REAL NOT NULL,
    sxx                REAL NOT NULL,
    sxy                REAL NOT NULL,
    syy                REAL NOT NULL,
    z                  REAL NOT NULL,
    stuck_fraction     REAL NOT NULL,
    max_overlap        REAL NOT NULL,
    max_stretch        REAL NOT NULL,
    kn                 REAL NOT NULL,
    kt                 REAL NOT NULL,
    steps              INTEGER NOT NULL,
    strain             REAL NOT NULL,
    average_from       REAL NOT NULL,
    samples            INTEGER NOT NULL,
    wall_seconds       REAL NOT NULL,
    result_json        TEXT NOT NULL,
    committed_at       REAL NOT NULL
);
