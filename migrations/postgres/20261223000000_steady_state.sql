-- Steady state measured, not assumed; the PostgreSQL twin of ../20261223000000_steady_state.sql.
-- results.steady: 1 steady, 0 not steady, NULL unknown (stored before this migration).
-- Runs that are not steady are left out of job_values (so of every average), and shown in
-- the view steady_state. series: one blob per job (layout in docs/campaigns.md).

ALTER TABLE results ADD COLUMN steady BIGINT;
ALTER TABLE results ADD COLUMN steady_from DOUBLE PRECISION;
ALTER TABLE results ADD COLUMN statistical_inefficiency DOUBLE PRECISION;
ALTER TABLE results ADD COLUMN effective_samples DOUBLE PRECISION;

CREATE TABLE series (
    job_id TEXT PRIMARY KEY REFERENCES jobs (id),
    format BIGINT NOT NULL,
    data   BYTEA NOT NULL
);

CREATE OR REPLACE VIEW job_values AS
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       0::BIGINT AS derived, 1::BIGINT AS odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
JOIN results r ON r.job_id = j.id
WHERE j.state = 'done' AND r.steady IS DISTINCT FROM 0
UNION ALL
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       1::BIGINT AS derived, j.odd_parity,
       r.eta, r.lambda, r.lambda_over_eta, r.theta, r.n1, r.psi1, r.p, r.z, r.stuck_fraction
FROM current_jobs j
JOIN results r ON r.job_id = j.derived_from
WHERE j.state = 'derived' AND r.steady IS DISTINCT FROM 0;

CREATE VIEW steady_state AS
SELECT j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed, j.id AS job_id,
       CASE r.steady WHEN 1 THEN 'yes' WHEN 0 THEN 'no' ELSE 'unknown' END AS steady,
       r.steady_from, r.statistical_inefficiency, r.effective_samples, r.strain,
       r.eta, r.eta_se
FROM current_jobs j
JOIN results r ON r.job_id = j.id
WHERE j.state = 'done';
