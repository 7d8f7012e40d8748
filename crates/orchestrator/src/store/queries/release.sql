-- $1: progress (strain), $2: error (kept when NULL); $3..$7: the job and the owner and attempt that claimed it
UPDATE jobs SET state = 'pending', heartbeat_at = NULL, progress = $1, error = COALESCE($2, error)
WHERE id = $3 AND state = 'running' AND owner_host = $4 AND owner_pid = $5 AND owner_start = $6 AND attempts = $7
