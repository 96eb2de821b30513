-- Threshold refinement. `sweeps.refining` is 1 while refinement may still add points to the
-- sweep (the sweep is not completed before it is 0); `points.refined` is 1 for the points
-- refinement added, 0 for the points of the grid as submitted.
ALTER TABLE sweeps ADD COLUMN refining BIGINT NOT NULL DEFAULT 0;
ALTER TABLE points ADD COLUMN refined BIGINT NOT NULL DEFAULT 0;
