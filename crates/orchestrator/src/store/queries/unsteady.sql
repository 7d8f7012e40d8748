SELECT j.id, j.model, j.flow, j.phi, j.sign, j.seed, r.result_json
FROM current_jobs j JOIN results r ON r.job_id = j.id
JOIN models m ON m.name = j.model JOIN flows f ON f.name = j.flow
WHERE j.campaign = $1 AND j.state = 'done' AND r.steady = 0
ORDER BY f.ord, m.ord, j.phi, j.sign DESC, j.seed
