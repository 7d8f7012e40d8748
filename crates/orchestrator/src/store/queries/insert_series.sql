INSERT INTO series (job_id, format, data) VALUES ($1, $2, $3)
