UPDATE attempts SET ended_at = $1, outcome = $2, detail = $3 WHERE job_id = $4 AND attempt = $5
