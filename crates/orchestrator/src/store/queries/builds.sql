SELECT u.build, SUM(u.attempts) AS attempts, SUM(u.results) AS results, MIN(u.first) AS first
FROM (SELECT COALESCE(a.build, 'unknown build') AS build, 1 AS attempts, 0 AS results,
             a.started_at AS first
      FROM attempts a JOIN current_jobs j ON j.id = a.job_id WHERE j.campaign = $1
      UNION ALL
      SELECT COALESCE(r.build, 'unknown build') AS build, 0 AS attempts, 1 AS results,
             r.committed_at AS first
      FROM results r JOIN current_jobs j ON j.id = r.job_id WHERE j.campaign = $1) u
GROUP BY u.build ORDER BY first, u.build
