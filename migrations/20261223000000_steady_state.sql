-- Steady state measured, not assumed: each result's production window and its verdict,
-- and each job's time series.
--
-- `results.steady` is 1 when the run's production window passed the stationarity checks
-- (docs/physics.md §6), 0 when it did not, and NULL for rows stored before this migration
-- ("steady: unknown"). `steady_from` is the strain where the window starts,
-- `statistical_inefficiency` the largest g of η, λ and Z there (in samples) and
-- `effective_samples` the window's samples over g. Runs that are not steady are kept and
-- shown (view steady_state) but left out of job_values, so never averaged into a trend;
-- unknown ones are kept, as they were before.
--
-- `series` holds the time series of a job's run as one blob (layout in docs/campaigns.md,
-- `format` its version). Results stored before this migration have no series.

ALTER TABLE results ADD COLUMN steady INTEGER;
ALTER TABLE results ADD COLUMN steady_from REAL;
ALTER TABLE results ADD COLUMN statistical_inefficiency REAL;
ALTER TABLE results ADD COLUMN effective_samples REAL;

CREATE TABLE series (
    job_id TEXT PRIMARY KEY REFERENCES jobs (id),
    format INTEGER NOT NULL,
    data   BLOB NOT NULL
);

DROP VIEW campaign_status;
DROP VIEW mirror_consistency;
DROP VIEW chirality_parity;
DROP VIEW rate_parity;
DROP VIEW aggregates_wide;
DROP VIEW aggregates;
DROP VIEW job_quantities;
DROP VIEW job_values;

-- Per-job values: simulated jobs from their own result, derived jobs from their mirror's
-- result (odd_parity still to be applied to odd quantities); runs that are not steady are
-- left out.
CREATE VIEW job_values AS
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       0 AS derived, 1 AS odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.id
WHERE j.state = 'done' AND r.steady IS NOT 0
UNION ALL
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       1 AS derived, j.odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.derived_from
WHERE j.state = 'derived' AND r.steady IS NOT 0;

-- One row per (job, quantity), parity signs applied; quantities a flow lacks are left out.
CREATE VIEW job_quantities AS
SELECT * FROM (
    SELECT v.job_id, v.campaign, v.model, v.variant, v.flow, v.phi, v.sign, v.seed, v.derived,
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
    SELECT campaign, model, variant, flow, phi, sign, quantity,
           COUNT(*) AS n, SUM(derived) AS n_derived, AVG(value) AS mean
    FROM job_quantities
    GROUP BY campaign, model, variant, flow, phi, sign, quantity
)
SELECT m.campaign, m.model, m.variant, m.flow, m.phi, m.sign, m.quantity, m.n, m.n_derived, m.mean,
       SUM((q.value - m.mean) * (q.value - m.mean)) / (m.n * (m.n - 1.0)) AS se2
FROM m
JOIN job_quantities q
  ON q.campaign = m.campaign AND q.model = m.model AND q.variant = m.variant AND q.flow = m.flow
 AND q.phi = m.phi AND q.sign = m.sign AND q.quantity = m.quantity
GROUP BY m.campaign, m.model, m.variant, m.flow, m.phi, m.sign, m.quantity;

-- The same, one row per state point and one column pair (mean, se2) per quantity.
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


-- (a) Rate parity per model: even = (A(+) + A(-))/2, odd = (A(+) - A(-))/2,
-- se2 = (se2(+) + se2(-))/4, i.e. se = sqrt(se(+)^2 + se(-)^2)/2.
CREATE VIEW rate_parity AS
SELECT p.campaign, p.model, p.variant, p.flow, p.phi, p.quantity,
       p.n AS n_plus, m.n AS n_minus, p.n_derived + m.n_derived AS n_derived,
       (p.mean + m.mean) / 2.0 AS even,
       (p.mean - m.mean) / 2.0 AS odd,
       (p.se2 + m.se2) / 4.0 AS se2
FROM aggregates p
JOIN aggregates m
  ON m.campaign = p.campaign AND m.model = p.model AND m.variant = p.variant AND m.flow = p.flow
 AND m.phi = p.phi AND m.quantity = p.quantity
WHERE p.sign = 1 AND m.sign = -1;

-- (b) Chirality parity at the same sign: even = (A_I + A_II)/2, odd = (A_I - A_II)/2,
-- I = ratchet-cw, II = ratchet-ccw; se2 as above.
CREATE VIEW chirality_parity AS
SELECT i.campaign, i.variant, i.flow, i.phi, i.sign, i.quantity,
       i.n AS n_cw, ii.n AS n_ccw, i.n_derived + ii.n_derived AS n_derived,
       (i.mean + ii.mean) / 2.0 AS even,
       (i.mean - ii.mean) / 2.0 AS odd,
       (i.se2 + ii.se2) / 4.0 AS se2
FROM aggregates i
JOIN aggregates ii
  ON ii.campaign = i.campaign AND ii.variant = i.variant AND ii.flow = i.flow AND ii.phi = i.phi
 AND ii.sign = i.sign AND ii.quantity = i.quantity
WHERE i.model = 'ratchet-cw' AND ii.model = 'ratchet-ccw';

-- Mirror consistency of simulated state points (no derived seeds on either side):
-- discrepancy = A_a - parity * A_b with parity = odd_parity for odd quantities, 1 otherwise;
-- se2 = se2_a + se2_b; z2 = discrepancy^2 / se2 (the discrepancy in standard errors, squared).
CREATE VIEW mirror_consistency AS
SELECT a.campaign, a.variant, a.flow, a.phi, a.quantity,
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
  ON b.campaign = a.campaign AND b.variant = a.variant AND b.flow = a.flow AND b.phi = a.phi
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

-- Each finished run's production window: where it starts, its statistical inefficiency
-- and effective samples, and whether it is steady ('yes', 'no', or 'unknown' for results
-- stored before the window was measured).
CREATE VIEW steady_state AS
SELECT j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed, j.id AS job_id,
       CASE r.steady WHEN 1 THEN 'yes' WHEN 0 THEN 'no' ELSE 'unknown' END AS steady,
       r.steady_from, r.statistical_inefficiency, r.effective_samples, r.strain,
       r.eta, r.eta_se
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.id
WHERE j.state = 'done';
