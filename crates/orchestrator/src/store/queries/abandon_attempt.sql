UPDATE attempts SET ended_at = $1, outcome = 'abandoned', detail = 'owner process gone or lease expired'
WHERE job_id = $2 AND outcome IS NULL
