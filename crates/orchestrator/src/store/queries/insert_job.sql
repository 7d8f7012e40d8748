INSERT INTO jobs (id, campaign, model, variant, flow, phi, sign, seed, params_hash, scene,
                  state, derived_from, transform, odd_parity, created_at)
VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15)
ON CONFLICT DO NOTHING
