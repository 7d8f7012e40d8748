INSERT INTO campaigns (name, revision, symmetry, source_file, updated_at) VALUES ($1, $2, $3, $4, $5)
ON CONFLICT (name) DO UPDATE SET revision = excluded.revision, symmetry = excluded.symmetry,
    source_file = excluded.source_file, updated_at = excluded.updated_at
WHERE campaigns.revision <> excluded.revision OR campaigns.symmetry <> excluded.symmetry
