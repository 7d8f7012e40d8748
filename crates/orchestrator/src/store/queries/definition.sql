SELECT c.revision, c.symmetry, r.definition FROM campaigns c
JOIN campaign_revisions r ON r.campaign = c.name AND r.revision = c.revision
WHERE c.name = $1
