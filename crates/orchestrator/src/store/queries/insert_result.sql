INSERT INTO results (job_id, eta, eta_se, lambda, lambda_se, lambda_over_eta, lambda_over_eta_se, theta,
                    n1, psi1, p, sxx, sxy, syy, z, stuck_fraction, max_overlap, max_stretch, kn, kt,
                    steps, strain, average_from, samples, wall_seconds, result_json, committed_at,
                    steady, steady_from, statistical_inefficiency, effective_samples)
VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20,
        $21, $22, $23, $24, $25, $26, $27, $28, $29, $30, $31)
