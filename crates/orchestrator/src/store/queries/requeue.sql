UPDATE jobs SET state = 'pending', heartbeat_at = NULL
WHERE id = $1 AND state = 'running' AND owner_host = $2 AND owner_pid = $3 AND owner_start = $4
