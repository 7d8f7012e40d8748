-- Which build made each number; the PostgreSQL twin of ../20261217000000_builds.sql.
-- The program version and the source revision it was built from (e.g.
-- '0.1.0 (72f623076d6f)'), recorded by the worker with each attempt it claims and copied
-- to the result it commits. Rows stored before this migration have NULL, which reads
-- back as 'unknown build'.

ALTER TABLE attempts ADD COLUMN build TEXT;
ALTER TABLE results ADD COLUMN build TEXT;
