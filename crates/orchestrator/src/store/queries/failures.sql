SELECT j.id, j.model, j.flow, j.phi, j.sign, j.seed, j.error
FROM current_jobs j JOIN models m ON m.name = j.model JOIN flows f ON f.name = j.flow
WHERE j.campaign = $1 AND j.state = 'failed'
ORDER BY f.ord, m.ord, j.phi, j.sign DESC, j.seed
