INSERT INTO campaign_revisions (campaign, revision, definition, created_at) VALUES ($1, $2, $3, $4)
ON CONFLICT DO NOTHING
