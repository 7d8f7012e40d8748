UPDATE jobs SET state = 'pending', error = NULL
WHERE campaign = $1 AND state = 'failed'
  AND id IN (SELECT job_id FROM campaign_jobs cj JOIN campaigns c
             ON c.name = cj.campaign AND c.revision = cj.revision WHERE c.name = $1)
