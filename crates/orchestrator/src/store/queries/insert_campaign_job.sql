INSERT INTO campaign_jobs (campaign, revision, job_id) VALUES ($1, $2, $3) ON CONFLICT DO NOTHING
