SELECT j.scene, s.format, s.data FROM series s JOIN jobs j ON j.id = s.job_id
WHERE s.job_id = $1
