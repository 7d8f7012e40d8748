-- Lookup tables and the aggregate views over seeds (docs/physics.md §5, §5.1).
--
-- The bundled SQLite is built without SQLITE_ENABLE_MATH_FUNCTIONS, so views carry the
-- squared standard error `se2` (never sqrt): se = sqrt(se2). `oddflow results` takes the
-- square root in Rust. Sums run in the order of the job ids (CROSS JOIN keeps the loop
-- order), so two databases with the same results give the same bits.

-- Quantities aggregated over seeds; odd = 1 marks those that change sign under a reflection.
CREATE TABLE quantities (
    name        TEXT PRIMARY KEY,
    ord         INTEGER NOT NULL UNIQUE,
    odd         INTEGER NOT NULL CHECK (odd IN (0, 1)),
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

-- Display order and chirality of the models, display order of the flows.
CREATE TABLE models (name TEXT PRIMARY KEY, ord INTEGER NOT NULL UNIQUE, chirality INTEGER NOT NULL);
INSERT INTO models (name, ord, chirality) VALUES
    ('smooth', 0, 0), ('gear', 1, 0), ('ratchet-cw', 2, 1), ('ratchet-ccw', 3, -1);
CREATE TABLE flows (name TEXT PRIMARY KEY, ord INTEGER NOT NULL UNIQUE);
INSERT INTO flows (name, ord) VALUES ('shear', 0), ('extension', 1);

-- Pairs of state points that a symmetry maps onto each other (docs/physics.md §5.1):
-- shear, reflection x -> -x: (m, s) <-> (mirror m, -s);
-- extension, reflection y -> -y: (m, s) <-> (mirror m, s); 90-degree rotation: (m, s) <-> (m, -s).
-- odd_parity is the factor on odd quantities; even quantities are equal.
CREATE TABLE mirror_pairs (
    flow       TEXT NOT NULL,
    model_a    TEXT NOT NULL,
    sign_a     INTEGER NOT NULL,
    model_b    TEXT NOT NULL,
    sign_b     INTEGER NOT NULL,
    relation   TEXT NOT NULL CHECK (relation IN ('reflect', 'rotate')),
    odd_parity INTEGER NOT NULL CHECK (odd_parity IN (1, -1)),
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
    ('extension', 'ratchet-ccw',  1, 'ratchet-ccw', -1, 'rotate',   1);

-- Jobs of the current revision of each campaign, in job-id order.
CREATE VIEW current_jobs AS
SELECT j.*
FROM campaigns c
CROSS JOIN campaign_jobs cj ON cj.campaign = c.name AND cj.revision = c.revision
CROSS JOIN jobs j ON j.id = cj.job_id;

-- Per-job values: simulated jobs from their own result, derived jobs from their mirror's
-- result (odd_parity still to be applied to odd quantities).
CREATE VIEW job_values AS
SELECT j.id AS job_id, j.campaign, j.model, j.flow, j.phi, j.sign, j.seed,
       0 AS derived, 1 AS odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.id
WHERE j.state = 'done'
UNION ALL
SELECT j.id AS job_id, j.campaign, j.model, j.flow, j.phi, j.sign, j.seed,
       1 AS derived, j.odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.derived_from
WHERE j.state = 'derived';

-- One row per (job, quantity), parity signs applied; quantities a flow lacks are left out.
CREATE VIEW job_quantities AS
SELECT * FROM (
    SELECT v.job_id, v.campaign, v.model, v.flow, v.phi, v.sign, v.seed, v.derived,
           q.name AS quantity,
           (CASE WHEN q.odd = 1 THEN v.odd_parity ELSE 1 END) *
           (CASE q.name
                WHEN 'eta' THEN v.eta
                WHEN 'lambda' THEN v.lambda
                WHEN 'lambda_over_eta' THEN v.lambda_over_eta
                WHEN 'theta' THEN v.theta
                WHEN 'n1' THEN v.n1
                WHEN 'psi1_half' THEN v.psi1 / 2.0
                WHEN 'lambda_half' THEN v.lambda / 2.0
                WHEN 'p' THEN v.p
                WHEN 'z' THEN v.z
                WHEN 'stuck_fraction' THEN v.stuck_fraction
            END) AS value
    FROM job_values v
    CROSS JOIN quantities q
)
WHERE value IS NOT NULL;

-- Mean over seeds and squared standard error of the mean, se2 = sum (x - mean)^2 / (n (n - 1))
-- (NULL for a single seed), per (campaign, model, flow, phi, sign, quantity).
-- n_derived counts the seeds filled from a mirror image.
CREATE VIEW aggregates AS
WITH m AS (
    SELECT campaign, model, flow, phi, sign, quantity,
           COUNT(*) AS n, SUM(derived) AS n_derived, AVG(value) AS mean
    FROM job_quantities
    GROUP BY campaign, model, flow, phi, sign, quantity
)
SELECT m.campaign, m.model, m.flow, m.phi, m.sign, m.quantity, m.n, m.n_derived, m.mean,
       SUM((q.value - m.mean) * (q.value - m.mean)) / (m.n * (m.n - 1.0)) AS se2
FROM m
JOIN job_quantities q
  ON q.campaign = m.campaign AND q.model = m.model AND q.flow = m.flow
 AND q.phi = m.phi AND q.sign = m.sign AND q.quantity = m.quantity
GROUP BY m.campaign, m.model, m.flow, m.phi, m.sign, m.quantity;

-- The same, one row per state point and one column pair (mean, se2) per quantity.
CREATE VIEW aggregates_wide AS
SELECT campaign, model, flow, phi, sign, MAX(n) AS n, MAX(n_derived) AS n_derived,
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
GROUP BY campaign, model, flow, phi, sign;

-- (a) Rate parity per model: even = (A(+) + A(-))/2, odd = (A(+) - A(-))/2,
-- se2 = (se2(+) + se2(-))/4, i.e. se = sqrt(se(+)^2 + se(-)^2)/2.
CREATE VIEW rate_parity AS
SELECT p.campaign, p.model, p.flow, p.phi, p.quantity,
       p.n AS n_plus, m.n AS n_minus, p.n_derived + m.n_derived AS n_derived,
       (p.mean + m.mean) / 2.0 AS even,
       (p.mean - m.mean) / 2.0 AS odd,
       (p.se2 + m.se2) / 4.0 AS se2
FROM aggregates p
JOIN aggregates m
  ON m.campaign = p.campaign AND m.model = p.model AND m.flow = p.flow
 AND m.phi = p.phi AND m.quantity = p.quantity
WHERE p.sign = 1 AND m.sign = -1;

-- (b) Chirality parity at the same sign: even = (A_I + A_II)/2, odd = (A_I - A_II)/2,
-- I = ratchet-cw, II = ratchet-ccw; se2 as above.
CREATE VIEW chirality_parity AS
SELECT i.campaign, i.flow, i.phi, i.sign, i.quantity,
       i.n AS n_cw, ii.n AS n_ccw, i.n_derived + ii.n_derived AS n_derived,
       (i.mean + ii.mean) / 2.0 AS even,
       (i.mean - ii.mean) / 2.0 AS odd,
       (i.se2 + ii.se2) / 4.0 AS se2
FROM aggregates i
JOIN aggregates ii
  ON ii.campaign = i.campaign AND ii.flow = i.flow AND ii.phi = i.phi
 AND ii.sign = i.sign AND ii.quantity = i.quantity
WHERE i.model = 'ratchet-cw' AND ii.model = 'ratchet-ccw';

-- Mirror consistency of simulated state points (no derived seeds on either side):
-- discrepancy = A_a - parity * A_b with parity = odd_parity for odd quantities, 1 otherwise;
-- se2 = se2_a + se2_b; z2 = discrepancy^2 / se2 (the discrepancy in standard errors, squared).
CREATE VIEW mirror_consistency AS
SELECT a.campaign, a.flow, a.phi, a.quantity,
       mp.model_a, mp.sign_a, mp.model_b, mp.sign_b, mp.relation,
       (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END) AS parity,
       a.mean AS mean_a, b.mean AS mean_b,
       a.mean - (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END) * b.mean AS discrepancy,
       a.se2 + b.se2 AS se2,
       (a.mean - (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END) * b.mean)
     * (a.mean - (CASE WHEN q.odd = 1 THEN mp.odd_parity ELSE 1 END) * b.mean)
     / (a.se2 + b.se2) AS z2
FROM mirror_pairs mp
JOIN aggregates a ON a.flow = mp.flow AND a.model = mp.model_a AND a.sign = mp.sign_a
JOIN aggregates b
  ON b.campaign = a.campaign AND b.flow = a.flow AND b.phi = a.phi
 AND b.quantity = a.quantity AND b.model = mp.model_b AND b.sign = mp.sign_b
JOIN quantities q ON q.name = a.quantity
WHERE a.n_derived = 0 AND b.n_derived = 0;

-- Job counts per campaign (current revision).
CREATE VIEW campaign_status AS
SELECT campaign, COUNT(*) AS jobs,
       SUM(state = 'pending') AS pending, SUM(state = 'running') AS running,
       SUM(state = 'done') AS done, SUM(state = 'failed') AS failed,
       SUM(state = 'derived') AS derived
FROM current_jobs
GROUP BY campaign;
