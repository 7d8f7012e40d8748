SELECT j.id, j.model, j.variant, j.flow, j.phi, j.sign, j.seed, j.state, j.odd_parity,
       j.scene, r.result_json, COALESCE(r.build, 'unknown build') AS build
FROM current_jobs j
LEFT JOIN results r
  ON r.job_id = (CASE WHEN j.state = 'derived' THEN j.derived_from ELSE j.id END)
 AND j.state IN ('done', 'derived')
WHERE j.campaign = $1
ORDER BY j.id
