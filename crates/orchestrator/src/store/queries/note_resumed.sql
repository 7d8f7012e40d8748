UPDATE attempts SET resumed = 1 WHERE job_id = $1 AND attempt = $2
