-- $1: finished at, $2: error; $3..$7: the job and the owner and attempt that claimed it
UPDATE jobs SET state = 'failed', finished_at = $1, heartbeat_at = NULL, error = $2
WHERE id = $3 AND state = 'running' AND owner_host = $4 AND owner_pid = $5 AND owner_start = $6 AND attempts = $7
