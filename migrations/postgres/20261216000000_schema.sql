-- The PostgreSQL flavour of the schema: the same tables, lookup rows and views as the
-- SQLite migrations in ../ (20251213000000_jobs, 20251213000001_views and
-- 20261216000000_friction_variants, composed), written for PostgreSQL 13 or newer.
-- A merged migration never changes; add a new file here, and its SQLite twin in ../.
--
-- Differences from the SQLite flavour, all of them representational:
-- * REAL is 4 bytes in PostgreSQL: every real column is DOUBLE PRECISION, every integer
--   BIGINT, so that values round-trip bit for bit between the two stores.
-- * `jobs.ord` (BIGSERIAL) stands for SQLite's rowid: the order jobs were inserted in.
-- * Means and sums over seeds use `kbn_sum`/`kbn_avg`, the Kahan-Babuska-Neumaier sums
--   that SQLite's SUM and AVG use, in job-id order, so the views give the same bits in
--   both stores.

CREATE TABLE campaigns (
    name        TEXT PRIMARY KEY,
    revision    TEXT NOT NULL,
    symmetry    TEXT NOT NULL CHECK (symmetry IN ('simulate', 'derive')),
    source_file TEXT,
    updated_at  DOUBLE PRECISION NOT NULL
);

CREATE TABLE campaign_revisions (
    campaign   TEXT NOT NULL,
    revision   TEXT NOT NULL,
    definition TEXT NOT NULL,
    created_at DOUBLE PRECISION NOT NULL,
    PRIMARY KEY (campaign, revision)
);

CREATE TABLE jobs (
    id           TEXT PRIMARY KEY,
    ord          BIGSERIAL NOT NULL UNIQUE,
    campaign     TEXT NOT NULL,
    model        TEXT NOT NULL,
    flow         TEXT NOT NULL,
    phi          DOUBLE PRECISION NOT NULL,
    sign         BIGINT NOT NULL CHECK (sign IN (1, -1)),
    seed         BIGINT NOT NULL,
    params_hash  TEXT NOT NULL,
    scene        TEXT NOT NULL,
    state        TEXT NOT NULL DEFAULT 'pending'
                 CHECK (state IN ('pending', 'running', 'done', 'failed', 'derived')),
    derived_from TEXT REFERENCES jobs (id) DEFERRABLE INITIALLY DEFERRED,
    transform    TEXT CHECK (transform IN ('reflect', 'rotate', 'reflect-rotate')),
    odd_parity   BIGINT NOT NULL DEFAULT 1 CHECK (odd_parity IN (1, -1)),
    attempts     BIGINT NOT NULL DEFAULT 0,
    completions  BIGINT NOT NULL DEFAULT 0,
    worker       TEXT,
    owner_host   TEXT,
    owner_pid    BIGINT,
    owner_start  BIGINT,
    created_at   DOUBLE PRECISION NOT NULL,
    started_at   DOUBLE PRECISION,
    finished_at  DOUBLE PRECISION,
    heartbeat_at DOUBLE PRECISION,  -- lease, in the server's clock (Unix seconds)
    progress     DOUBLE PRECISION,
    error        TEXT,
    variant      TEXT NOT NULL DEFAULT '',
    UNIQUE (campaign, model, flow, phi, sign, seed, params_hash)
);
CREATE INDEX jobs_campaign_state ON jobs (campaign, state);
CREATE INDEX jobs_state ON jobs (state);
CREATE INDEX jobs_pending_order ON jobs (campaign, seed, ord) WHERE state = 'pending';

CREATE TABLE campaign_jobs (
    campaign TEXT NOT NULL,
    revision TEXT NOT NULL,
    job_id   TEXT NOT NULL REFERENCES jobs (id),
    PRIMARY KEY (campaign, revision, job_id),
    FOREIGN KEY (campaign, revision) REFERENCES campaign_revisions (campaign, revision)
);

CREATE TABLE attempts (
    job_id      TEXT NOT NULL REFERENCES jobs (id),
    attempt     BIGINT NOT NULL,
    worker      TEXT NOT NULL,
    owner_host  TEXT NOT NULL,
    owner_pid   BIGINT NOT NULL,
    owner_start BIGINT NOT NULL,
    resumed     BIGINT NOT NULL DEFAULT 0,
    started_at  DOUBLE PRECISION NOT NULL,
    ended_at    DOUBLE PRECISION,
    outcome     TEXT CHECK (outcome IN ('done', 'failed', 'retry', 'interrupted', 'abandoned')),
    detail      TEXT,
    PRIMARY KEY (job_id, attempt)
);

CREATE TABLE results (
    job_id             TEXT PRIMARY KEY REFERENCES jobs (id),
    eta                DOUBLE PRECISION NOT NULL,
    eta_se             DOUBLE PRECISION NOT NULL,
    lambda             DOUBLE PRECISION NOT NULL,
    lambda_se          DOUBLE PRECISION NOT NULL,
    lambda_over_eta    DOUBLE PRECISION NOT NULL,
    lambda_over_eta_se DOUBLE PRECISION NOT NULL,
    theta              DOUBLE PRECISION NOT NULL,
    n1                 DOUBLE PRECISION,
    psi1               DOUBLE PRECISION,
    p                  DOUBLE PRECISION NOT NULL,
    sxx                DOUBLE PRECISION NOT NULL,
    sxy                DOUBLE PRECISION NOT NULL,
    syy                DOUBLE PRECISION NOT NULL,
    z                  DOUBLE PRECISION NOT NULL,
    stuck_fraction     DOUBLE PRECISION NOT NULL,
    max_overlap        DOUBLE PRECISION NOT NULL,
    max_stretch        DOUBLE PRECISION NOT NULL,
    kn                 DOUBLE PRECISION NOT NULL,
    kt                 DOUBLE PRECISION NOT NULL,
    steps              BIGINT NOT NULL,
    strain             DOUBLE PRECISION NOT NULL,
    average_from       DOUBLE PRECISION NOT NULL,
    samples            BIGINT NOT NULL,
    wall_seconds       DOUBLE PRECISION NOT NULL,
    result_json        TEXT NOT NULL,
    committed_at       DOUBLE PRECISION NOT NULL
);

-- Kahan-Babuska-Neumaier summation, step for step SQLite's (func.c,
-- kahanBabuskaNeumaierStep): state = {sum, error, count}; NULLs are skipped.
CREATE FUNCTION kbn_step(s DOUBLE PRECISION[], x DOUBLE PRECISION)
RETURNS DOUBLE PRECISION[] LANGUAGE plpgsql IMMUTABLE AS $$
DECLARE t DOUBLE PRECISION;
BEGIN
    IF x IS NULL THEN RETURN s; END IF;
    t := s[1] + x;
    IF abs(s[1]) > abs(x) THEN
        s[2] := s[2] + ((s[1] - t) + x);
    ELSE
        s[2] := s[2] + ((x - t) + s[1]);
    END IF;
    s[1] := t;
    s[3] := s[3] + 1;
    RETURN s;
END $$;
CREATE FUNCTION kbn_sum_final(s DOUBLE PRECISION[]) RETURNS DOUBLE PRECISION
LANGUAGE sql IMMUTABLE AS $$ SELECT CASE WHEN s[3] = 0 THEN NULL ELSE s[1] + s[2] END $$;
CREATE FUNCTION kbn_avg_final(s DOUBLE PRECISION[]) RETURNS DOUBLE PRECISION
LANGUAGE sql IMMUTABLE AS $$ SELECT CASE WHEN s[3] = 0 THEN NULL ELSE (s[1] + s[2]) / s[3] END $$;
CREATE AGGREGATE kbn_sum(DOUBLE PRECISION) (
    SFUNC = kbn_step, STYPE = DOUBLE PRECISION[], FINALFUNC = kbn_sum_final, INITCOND = '{0,0,0}'
);
CREATE AGGREGATE kbn_avg(DOUBLE PRECISION) (
    SFUNC = kbn_step, STYPE = DOUBLE PRECISION[], FINALFUNC = kbn_avg_final, INITCOND = '{0,0,0}'
);

CREATE TABLE quantities (
    name        TEXT PRIMARY KEY,
    ord         BIGINT NOT NULL UNIQUE,
    odd         BIGINT NOT NULL CHECK (odd IN (0, 1)),
    description TEXT NOT NULL
);
INSERT INTO quantities (name, ord, odd, description) VALUES
    ('eta',             0, 0, 'shear or extensional viscosity eta/eta0'),
    ('lambda',          1, 1, 'odd viscosity lambda/eta0'),
    ('lambda_over_eta', 2, 1, 'lambda/eta (mean over samples)'),
    ('theta',           3, 1, 'reorientation angle theta = atan2(lambda, eta)/2, radians'),
    ('n1',              4, 0, 'first normal stress difference N1/(eta0 |rate|), shear only'),
    ('psi1_half',       5, 0, 'Psi1/(2 eta0), shear only'),
    ('lambda_half',     6, 1, 'lambda/(2 eta0)'),
    ('p',               7, 0, 'particle pressure p/(eta0 |rate|)'),
    ('z',               8, 0, 'coordination number Z'),
    ('stuck_fraction',  9, 0, 'fraction of contacts that stick');

CREATE TABLE models (name TEXT PRIMARY KEY, ord BIGINT NOT NULL UNIQUE, chirality BIGINT NOT NULL);
INSERT INTO models (name, ord, chirality) VALUES
    ('smooth', 0, 0), ('gear', 1, 0), ('ratchet-cw', 2, 1), ('ratchet-ccw', 3, -1), ('coulomb', 4, 0);
CREATE TABLE flows (name TEXT PRIMARY KEY, ord BIGINT NOT NULL UNIQUE);
INSERT INTO flows (name, ord) VALUES ('shear', 0), ('extension', 1);

CREATE TABLE mirror_pairs (
    flow       TEXT NOT NULL,
    model_a    TEXT NOT NULL,
    sign_a     BIGINT NOT NULL,
    model_b    TEXT NOT NULL,
    sign_b     BIGINT NOT NULL,
    relation   TEXT NOT NULL CHECK (relation IN ('reflect', 'rotate')),
    odd_parity BIGINT NOT NULL CHECK (odd_parity IN (1, -1)),
    PRIMARY KEY (flow, model_a, sign_a, model_b, sign_b)
);
INSERT INTO mirror_pairs (flow, model_a, sign_a, model_b, sign_b, relation, odd_parity) VALUES
    ('shear',     'ratchet-cw',  -1, 'ratchet-ccw',  1, 'reflect', -1),
    ('shear',     'ratchet-cw',   1, 'ratchet-ccw', -1, 'reflect', -1),
    ('shear',     'smooth',       1, 'smooth',      -1, 'reflect', -1),
    ('shear',     'gear',         1, 'gear',        -1, 'reflect', -1),
    ('extension', 'ratchet-cw',   1, 'ratchet-ccw',  1, 'reflect', -1),
    ('extension', 'ratchet-cw',  -1, 'ratchet-ccw', -1, 'reflect', -1),
    ('extension', 'smooth',       1, 'smooth',      -1, 'rotate',   1),
    ('extension', 'gear',         1, 'gear',        -1, 'rotate',   1),
    ('extension', 'ratchet-cw',   1, 'ratchet-cw',  -1, 'rotate',   1),
    ('extension', 'ratchet-ccw',  1, 'ratchet-ccw', -1, 'rotate',   1),
    ('shear',     'coulomb',      1, 'coulomb',     -1, 'reflect', -1),
    ('extension', 'coulomb',      1, 'coulomb',     -1, 'rotate',   1);

CREATE VIEW current_jobs AS
SELECT j.*
FROM campaigns c
JOIN campaign_jobs cj ON cj.campaign = c.name AND cj.revision = c.revision
JOIN jobs j ON j.id = cj.job_id;

CREATE VIEW job_values AS
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       0::BIGINT AS derived, 1::BIGINT AS odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
JOIN results r ON r.job_id = j.id
WHERE j.state = 'done'
UNION ALL
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       1::BIGINT AS derived, j.odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
JOIN results r ON r.job_id = j.derived_from
WHERE j.state = 'derived';

CREATE VIEW job_quantities AS
SELECT * FROM (
    SELECT v.job_id, v.campaign, v.model, v.variant, v.flow, v.phi, v.sign, v.seed, v.derived,
           q.name AS quantity,
           (CASE WHEN q.odd = 1 THEN v.odd_parity ELSE 1 END)::DOUBLE PRECISION *
           (CASE q.name
                WHEN 'eta' THEN v.eta
                WHEN 'lambda' THEN v.lambda
                WHEN 'lambda_over_eta' THEN v.lambda_over_eta
                WHEN 'theta' THEN v.theta
                WHEN 'n1' THEN v.n1
                WHEN 'psi1_half' THEN v.psi1 / 2.0::DOUBLE PRECISION
                WHEN 'lambda_half' THEN v.lambda / 2.0::DOUBLE PRECISION
                WHEN 'p' THEN v.p
                WHEN 'z' THEN v.z
                WHEN 'stuck_fraction' THEN v.stuck_fraction
            END) AS value
    FROM job_values v
    CROSS JOIN quantities q
) jq
WHERE value IS NOT NULL;

CREATE VIEW aggregates AS
WITH m AS (
    SELECT campaign, model, variant, flow, phi, sign, quantity,
           COUNT(*) AS n, SUM(derived)::BIGINT AS n_derived, kbn_avg(value ORDER BY job_id) AS mean
    FROM job_quantities
    GROUP BY campaign, model, variant, flow, phi, sign, quantity
)
SELECT m.campaign, m.model, m.variant, m.flow, m.phi, m.sign, m.quantity, m.n, m.n_derived, m.mean,
       kbn_sum((q.value - m.mean) * (q.value - m.mean) ORDER BY q.job_id)
         / NULLIF(m.n::DOUBLE PRECISION * (m.n::DOUBLE PRECISION - 1.0::DOUBLE PRECISION), 0) AS se2
FROM m
JOIN job_quantities q
  ON q.campaign = m.campaign AND q.model = m.model AND q.variant = m.variant AND q.flow = m.flow
 AND q.phi = m.phi AND q.sign = m.sign AND q.quantity = m.quantity
GROUP BY m.campaign, m.model, m.variant, m.flow, m.phi, m.sign, m.quantity, m.n, m.n_derived, m.mean;

CREATE VIEW aggregates_wide AS
SELECT campaign, model, variant, flow, phi, sign, MAX(n) AS n, MAX(n_derived) AS n_derived,
       MAX(CASE WHEN quantity = 'eta' THEN mean END) AS eta,
       MAX(CASE WHEN quantity = 'eta' THEN se2 END) AS eta_se2,
       MAX(CASE WHEN quantity = 'lambda' THEN mean END) AS lambda,
       MAX(CASE WHEN quantity = 'lambda' THEN se2 END) AS lambda_se2,
       MAX(CASE WHEN quantity = 'lambda_over_eta' THEN mean END) AS lambda_over_eta,
       MAX(CASE WHEN quantity = 'lambda_over_eta' THEN se2 END) AS lambda_over_eta_se2,
       MAX(CASE WHEN quantity = 'theta' THEN mean END) AS theta,
       MAX(CASE WHEN quantity = 'theta' THEN se2 END) AS theta_se2,
       MAX(CASE WHEN quantity = 'n1' THEN mean END) AS n1,
       MAX(CASE WHEN quantity = 'n1' THEN se2 END) AS n1_se2,
       MAX(CASE WHEN quantity = 'psi1_half' THEN mean END) AS psi1_half,
       MAX(CASE WHEN quantity = 'psi1_half' THEN se2 END) AS psi1_half_se2,
       MAX(CASE WHEN quantity = 'lambda_half' THEN mean END) AS lambda_half,
       MAX(CASE WHEN quantity = 'lambda_half' THEN se2 END) AS lambda_half_se2,
       MAX(CASE WHEN quantity = 'p' THEN mean END) AS p,
       MAX(CASE WHEN quantity = 'p' THEN se2 END) AS p_se2,
       MAX(CASE WHEN quantity = 'z' THEN mean END) AS z,
       MAX(CASE WHEN quantity = 'z' THEN se2 END) AS z_se2,
       MAX(CASE WHEN quantity = 'stuck_fraction' THEN mean END) AS stuck_fraction,
       MAX(CASE WHEN quantity = 'stuck_fraction' THEN se2 END) AS stuck_fraction_se2
FROM aggregates
GROUP BY campaign, model, variant, flow, phi, sign;

CREATE VIEW rate_parity AS
SELECT p.campaign, p.model, p.variant, p.flow, p.phi, p.quantity,
       p.n AS n_plus, m.n AS n_minus, p.n_derived + m.n_derived AS n_derived,
       (p.mean + m.mean) / 2.0::DOUBLE PRECISION AS even,
       (p.mean - m.mean) / 2.0::DOUBLE PRECISION AS odd,
       (p.se2 + m.se2) / 4.0::DOUBLE PRECISION AS se2
FROM aggregates p
JOIN aggregates m
  ON m.campaign = p.campaign AND m.model = p.model AND m.variant = p.variant AND m.flow = p.flow
 AND m.phi = p.phi AND m.quantity = p.quantity
WHERE p.sign = 1 AND m.sign = -1;

CREATE VIEW chirality_parity AS
SELECT i.campaign, i.variant, i.flow, i.phi, i.sign, i.quantity,
       i.n AS n_cw, ii.n AS n_ccw, i.n_derived + ii.n_derived AS n_derived,
       (i.mean + ii.mean) / 2.0::DOUBLE PRECISION AS even,
       (i.mean - ii.mean) / 2.0::DOUBLE PRECISION AS odd,
       (i.se2 + ii.se2) / 4.0::DOUBLE PRECISION AS se2
FROM aggregates i
JOIN aggregates ii
  ON ii.campaign = i.campaign AND ii.variant = i.variant AND ii.flow = i.flow AND ii.phi = i.phi
 AND ii.sign = i.sign AND ii.quantity = i.quantity
WHERE i.model = 'ratchet-cw' AND ii.model = 'ratchet-ccw';

CREATE VIEW mirror_consistency AS
SELECT a.campaign, a.variant, a.flow, a.phi, a.quantity,
       mp.model_a, mp.sign_a, mp.model_b, mp.sign_b, mp.relation,
       (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END) AS parity,
       a.mean AS mean_a, b.mean AS mean_b,
       a.mean - (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END)::DOUBLE PRECISION * b.mean AS discrepancy,
       a.se2 + b.se2 AS se2,
       (a.mean - (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END)::DOUBLE PRECISION * b.mean)
     * (a.mean - (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END)::DOUBLE PRECISION * b.mean)
     / NULLIF(a.se2 + b.se2, 0) AS z2
FROM mirror_pairs mp
JOIN aggregates a ON a.flow = mp.flow AND a.model = mp.model_a AND a.sign = mp.sign_a
JOIN aggregates b
  ON b.campaign = a.campaign AND b.variant = a.variant AND b.flow = a.flow AND b.phi = a.phi
 AND b.quantity = a.quantity AND b.model = mp.model_b AND b.sign = mp.sign_b
JOIN quantities q ON q.name = a.quantity
WHERE a.n_derived = 0 AND b.n_derived = 0;

CREATE VIEW campaign_status AS
SELECT campaign, COUNT(*) AS jobs,
       COUNT(*) FILTER (WHERE state = 'pending') AS pending,
       COUNT(*) FILTER (WHERE state = 'running') AS running,
       COUNT(*) FILTER (WHERE state = 'done') AS done,
       COUNT(*) FILTER (WHERE state = 'failed') AS failed,
       COUNT(*) FILTER (WHERE state = 'derived') AS derived
FROM current_jobs
GROUP BY campaign;
