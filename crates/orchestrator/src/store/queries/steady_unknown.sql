SELECT COUNT(*) AS n FROM current_jobs j JOIN results r ON r.job_id = j.id
WHERE j.campaign = $1 AND j.state = 'done' AND r.steady IS NULL
