UPDATE attempts SET build = $1 WHERE job_id = $2 AND attempt = $3
