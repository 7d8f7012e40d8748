-- The stress by source, the spins and the antisymmetric contact stress in the views
-- (docs/physics.md §4.1): one quantity per part and contribution, named `part.eta`,
-- `part.lambda` and `part.lambda_over_eta` for the parts imposed, lubrication,
-- contact_normal, contact_tangential, contact_tangential_engaged and
-- contact_tangential_free (the last two for the ratchets only), plus spin_small,
-- spin_large and contact_antisymmetric. Their values are read from each result's
-- result_json at `quantities.json_path`; results stored before these observables existed
-- have none, so they add no rows. Each transforms under the mirror images as the total of
-- its kind does (eta even; lambda, lambda/eta and the pseudo-scalars odd). A zero is read as
-- +0 (x + 0.0), as PostgreSQL's JSON numbers have no signed zero, so both stores agree.

ALTER TABLE quantities ADD COLUMN json_path TEXT;
INSERT INTO quantities (name, ord, odd, description, json_path) VALUES
    ('imposed.eta', 10, 0, 'part of eta: the imposed-flow term 2E∞', '$.stress_by_source.imposed.eta'),
    ('imposed.lambda', 11, 1, 'part of lambda: the imposed-flow term 2E∞', '$.stress_by_source.imposed.lambda'),
    ('imposed.lambda_over_eta', 12, 1, 'part of lambda/eta (over the total eta): the imposed-flow term 2E∞', '$.stress_by_source.imposed.lambda_over_eta'),
    ('lubrication.eta', 13, 0, 'part of eta: lubrication between pairs apart', '$.stress_by_source.lubrication.eta'),
    ('lubrication.lambda', 14, 1, 'part of lambda: lubrication between pairs apart', '$.stress_by_source.lubrication.lambda'),
    ('lubrication.lambda_over_eta', 15, 1, 'part of lambda/eta (over the total eta): lubrication between pairs apart', '$.stress_by_source.lubrication.lambda_over_eta'),
    ('contact_normal.eta', 16, 0, 'part of eta: normal contact forces (springs and dashpot)', '$.stress_by_source.contact_normal.eta'),
    ('contact_normal.lambda', 17, 1, 'part of lambda: normal contact forces (springs and dashpot)', '$.stress_by_source.contact_normal.lambda'),
    ('contact_normal.lambda_over_eta', 18, 1, 'part of lambda/eta (over the total eta): normal contact forces (springs and dashpot)', '$.stress_by_source.contact_normal.lambda_over_eta'),
    ('contact_tangential.eta', 19, 0, 'part of eta: tangential contact forces', '$.stress_by_source.contact_tangential.eta'),
    ('contact_tangential.lambda', 20, 1, 'part of lambda: tangential contact forces', '$.stress_by_source.contact_tangential.lambda'),
    ('contact_tangential.lambda_over_eta', 21, 1, 'part of lambda/eta (over the total eta): tangential contact forces', '$.stress_by_source.contact_tangential.lambda_over_eta'),
    ('contact_tangential_engaged.eta', 22, 0, 'part of eta: tangential forces of engaged ratchet contacts', '$.stress_by_source.contact_tangential_engaged.eta'),
    ('contact_tangential_engaged.lambda', 23, 1, 'part of lambda: tangential forces of engaged ratchet contacts', '$.stress_by_source.contact_tangential_engaged.lambda'),
    ('contact_tangential_engaged.lambda_over_eta', 24, 1, 'part of lambda/eta (over the total eta): tangential forces of engaged ratchet contacts', '$.stress_by_source.contact_tangential_engaged.lambda_over_eta'),
    ('contact_tangential_free.eta', 25, 0, 'part of eta: tangential forces of free (sliding) ratchet contacts', '$.stress_by_source.contact_tangential_free.eta'),
    ('contact_tangential_free.lambda', 26, 1, 'part of lambda: tangential forces of free (sliding) ratchet contacts', '$.stress_by_source.contact_tangential_free.lambda'),
    ('contact_tangential_free.lambda_over_eta', 27, 1, 'part of lambda/eta (over the total eta): tangential forces of free (sliding) ratchet contacts', '$.stress_by_source.contact_tangential_free.lambda_over_eta'),
    ('spin_small', 28, 1, 'mean spin relative to the imposed vorticity, small particles (units |rate|)', '$.mean_spin.small'),
    ('spin_large', 29, 1, 'mean spin relative to the imposed vorticity, large particles (units |rate|)', '$.mean_spin.large'),
    ('contact_antisymmetric', 30, 1, 'antisymmetric contact stress sigma^a_xy/(eta0 |rate|)', '$.contact_antisymmetric.mean');

DROP VIEW mirror_consistency;
DROP VIEW chirality_parity;
DROP VIEW rate_parity;
DROP VIEW aggregates_wide;
DROP VIEW aggregates;
DROP VIEW job_quantities;

-- Per job, the result it reads (its own or, derived, its mirror's) as JSON, with the
-- parity of odd quantities; runs that are not steady are left out, as in job_values.
CREATE VIEW job_documents AS
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       0 AS derived, 1 AS odd_parity, r.result_json
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.id
WHERE j.state = 'done' AND r.steady IS NOT 0
UNION ALL
SELECT j.id AS job_id, j.campaign, j.model, j.variant, j.flow, j.phi, j.sign, j.seed,
       1 AS derived, j.odd_parity, r.result_json
FROM current_jobs j
CROSS JOIN results r ON r.job_id = j.derived_from
WHERE j.state = 'derived' AND r.steady IS NOT 0;

-- One row per (job, quantity), parity signs applied; quantities a flow or a result lacks are
-- left out.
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
    WHERE q.json_path IS NULL
    UNION ALL
    SELECT d.job_id, d.campaign, d.model, d.variant, d.flow, d.phi, d.sign, d.seed, d.derived,
           q.name AS quantity,
           (CASE WHEN q.odd = 1 THEN d.odd_parity ELSE 1 END) * json_extract(d.result_json, q.json_path)
               + 0.0 AS value
    FROM job_documents d
    CROSS JOIN quantities q
    WHERE q.json_path IS NOT NULL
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
