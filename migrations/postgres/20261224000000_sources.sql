-- The stress by source, the spins and the antisymmetric contact stress in the views; the
-- PostgreSQL twin of ../20261224000000_sources.sql (json_path here a text[] path).

ALTER TABLE quantities ADD COLUMN json_path TEXT[];
INSERT INTO quantities (name, ord, odd, description, json_path) VALUES
    ('imposed.eta', 10, 0, 'part of eta: the imposed-flow term 2E∞', '{stress_by_source,imposed,eta}'),
    ('imposed.lambda', 11, 1, 'part of lambda: the imposed-flow term 2E∞', '{stress_by_source,imposed,lambda}'),
    ('imposed.lambda_over_eta', 12, 1, 'part of lambda/eta (over the total eta): the imposed-flow term 2E∞', '{stress_by_source,imposed,lambda_over_eta}'),
    ('lubrication.eta', 13, 0, 'part of eta: lubrication between pairs apart', '{stress_by_source,lubrication,eta}'),
    ('lubrication.lambda', 14, 1, 'part of lambda: lubrication between pairs apart', '{stress_by_source,lubrication,lambda}'),
    ('lubrication.lambda_over_eta', 15, 1, 'part of lambda/eta (over the total eta): lubrication between pairs apart', '{stress_by_source,lubrication,lambda_over_eta}'),
    ('contact_normal.eta', 16, 0, 'part of eta: normal contact forces (springs and dashpot)', '{stress_by_source,contact_normal,eta}'),
    ('contact_normal.lambda', 17, 1, 'part of lambda: normal contact forces (springs and dashpot)', '{stress_by_source,contact_normal,lambda}'),
    ('contact_normal.lambda_over_eta', 18, 1, 'part of lambda/eta (over the total eta): normal contact forces (springs and dashpot)', '{stress_by_source,contact_normal,lambda_over_eta}'),
    ('contact_tangential.eta', 19, 0, 'part of eta: tangential contact forces', '{stress_by_source,contact_tangential,eta}'),
    ('contact_tangential.lambda', 20, 1, 'part of lambda: tangential contact forces', '{stress_by_source,contact_tangential,lambda}'),
    ('contact_tangential.lambda_over_eta', 21, 1, 'part of lambda/eta (over the total eta): tangential contact forces', '{stress_by_source,contact_tangential,lambda_over_eta}'),
    ('contact_tangential_engaged.eta', 22, 0, 'part of eta: tangential forces of engaged ratchet contacts', '{stress_by_source,contact_tangential_engaged,eta}'),
    ('contact_tangential_engaged.lambda', 23, 1, 'part of lambda: tangential forces of engaged ratchet contacts', '{stress_by_source,contact_tangential_engaged,lambda}'),
    ('contact_tangential_engaged.lambda_over_eta', 24, 1, 'part of lambda/eta (over the total eta): tangential forces of engaged ratchet contacts', '{stress_by_source,contact_tangential_engaged,lambda_over_eta}'),
    ('contact_tangential_free.eta', 25, 0, 'part of eta: tangential forces of free (sliding) ratchet contacts', '{stress_by_source,contact_tangential_free,eta}'),
    ('contact_tangential_free.lambda', 26, 1, 'part of lambda: tangential forces of free (sliding) ratchet contacts', '{stress_by_source,contact_tangential_free,lambda}'),
    ('contact_tangential_free.lambda_over_eta', 27, 1, 'part of lambda/eta (over the total eta): tangential forces of free (sliding) ratchet contacts', '{stress_by_source,contact_tangential_free,lambda_over_eta}'),
    ('spin_small', 28, 1, 'mean spin relative to the imposed vorticity, small particles (units |rate|)', '{mean_spin,small}'),
    ('spin_large', 29, 1, 'mean spin relative to the imposed vorticity, large particles (units |rate|)', '{mean_spin,large}'),
    ('contact_antisymmetric', 30, 1, 'antisymmetric contact stress sigma^a_xy/(eta0 |rate|)', '{contact_antisymmetric,mean}');

CREATE VIEW job_documents AS
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       0::BIGINT AS derived, 1::BIGINT AS odd_parity, r.result_json::JSONB AS doc
FROM current_jobs j
JOIN results r ON r.job_id = j.id
WHERE j.state = 'done' AND r.steady IS DISTINCT FROM 0
UNION ALL
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       1::BIGINT AS derived, j.odd_parity, r.result_json::JSONB AS doc
FROM current_jobs j
JOIN results r ON r.job_id = j.derived_from
WHERE j.state = 'derived' AND r.steady IS DISTINCT FROM 0;

CREATE OR REPLACE VIEW job_quantities AS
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
    WHERE q.json_path IS NULL
    UNION ALL
    SELECT d.job_id, d.campaign, d.model, d.variant, d.flow, d.phi, d.sign, d.seed, d.derived,
           q.name AS quantity,
           (CASE WHEN q.odd = 1 THEN d.odd_parity ELSE 1 END)::DOUBLE PRECISION *
           (d.doc #>> q.json_path)::DOUBLE PRECISION + 0.0::DOUBLE PRECISION AS value
    FROM job_documents d
    CROSS JOIN quantities q
    WHERE q.json_path IS NOT NULL
) jq
WHERE value IS NOT NULL;

-- The aggregates and the views over them evaluate what they join once (MATERIALIZED), so
-- that the planner cannot re-run a view per row of another: the sums are the same
-- (kbn sums in job-id order), the time linear in the jobs.
CREATE OR REPLACE VIEW aggregates AS
WITH q AS MATERIALIZED (SELECT * FROM job_quantities),
m AS (
    SELECT campaign, model, variant, flow, phi, sign, quantity,
           COUNT(*) AS n, SUM(derived)::BIGINT AS n_derived, kbn_avg(value ORDER BY job_id) AS mean
    FROM q
    GROUP BY campaign, model, variant, flow, phi, sign, quantity
)
SELECT m.campaign, m.model, m.variant, m.flow, m.phi, m.sign, m.quantity, m.n, m.n_derived, m.mean,
       kbn_sum((q.value - m.mean) * (q.value - m.mean) ORDER BY q.job_id)
         / NULLIF(m.n::DOUBLE PRECISION * (m.n::DOUBLE PRECISION - 1.0::DOUBLE PRECISION), 0) AS se2
FROM m
JOIN q
  ON q.campaign = m.campaign AND q.model = m.model AND q.variant = m.variant AND q.flow = m.flow
 AND q.phi = m.phi AND q.sign = m.sign AND q.quantity = m.quantity
GROUP BY m.campaign, m.model, m.variant, m.flow, m.phi, m.sign, m.quantity, m.n, m.n_derived, m.mean;

CREATE OR REPLACE VIEW rate_parity AS
WITH g AS MATERIALIZED (SELECT * FROM aggregates)
SELECT p.campaign, p.model, p.variant, p.flow, p.phi, p.quantity,
       p.n AS n_plus, m.n AS n_minus, p.n_derived + m.n_derived AS n_derived,
       (p.mean + m.mean) / 2.0::DOUBLE PRECISION AS even,
       (p.mean - m.mean) / 2.0::DOUBLE PRECISION AS odd,
       (p.se2 + m.se2) / 4.0::DOUBLE PRECISION AS se2
FROM g p
JOIN g m
  ON m.campaign = p.campaign AND m.model = p.model AND m.variant = p.variant AND m.flow = p.flow
 AND m.phi = p.phi AND m.quantity = p.quantity
WHERE p.sign = 1 AND m.sign = -1;

CREATE OR REPLACE VIEW chirality_parity AS
WITH g AS MATERIALIZED (SELECT * FROM aggregates)
SELECT i.campaign, i.variant, i.flow, i.phi, i.sign, i.quantity,
       i.n AS n_cw, ii.n AS n_ccw, i.n_derived + ii.n_derived AS n_derived,
       (i.mean + ii.mean) / 2.0::DOUBLE PRECISION AS even,
       (i.mean - ii.mean) / 2.0::DOUBLE PRECISION AS odd,
       (i.se2 + ii.se2) / 4.0::DOUBLE PRECISION AS se2
FROM g i
JOIN g ii
  ON ii.campaign = i.campaign AND ii.variant = i.variant AND ii.flow = i.flow AND ii.phi = i.phi
 AND ii.sign = i.sign AND ii.quantity = i.quantity
WHERE i.model = 'ratchet-cw' AND ii.model = 'ratchet-ccw';

CREATE OR REPLACE VIEW mirror_consistency AS
WITH g AS MATERIALIZED (SELECT * FROM aggregates)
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
JOIN g a ON a.flow = mp.flow AND a.model = mp.model_a AND a.sign = mp.sign_a
JOIN g b
  ON b.campaign = a.campaign AND b.variant = a.variant AND b.flow = a.flow AND b.phi = a.phi
 AND b.quantity = a.quantity AND b.model = mp.model_b AND b.sign = mp.sign_b
JOIN quantities q ON q.name = a.quantity
WHERE a.n_derived = 0 AND b.n_derived = 0;
