UPDATE jobs SET state = 'derived', derived_from = $1, transform = $2, odd_parity = $3, error = NULL
WHERE id = $4 AND (state IN ('pending', 'failed')
      OR (state = 'derived' AND (derived_from IS DISTINCT FROM $1 OR transform IS DISTINCT FROM $2)))
