-- the result was made by the build that ran this attempt
UPDATE results SET build = (SELECT a.build FROM attempts a WHERE a.job_id = $1 AND a.attempt = $2)
WHERE job_id = $1
