UPDATE jobs SET state = 'pending', derived_from = NULL, transform = NULL, odd_parity = 1
WHERE id = $1 AND state = 'derived'
