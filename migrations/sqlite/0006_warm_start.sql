-- Warm starts. `points.warm_start` is 1 for the points of a sweep that asked for them (their
-- hash differs from a cold point's, so the cache never mixes the two); `results.warm_start_from`
-- is the hash of the point whose periodic state a result started from, NULL for a start from
-- rest. `end_states` keeps the state a warm-start sweep's result ended in, for its neighbours.
ALTER TABLE points ADD COLUMN warm_start BIGINT NOT NULL DEFAULT 0;
ALTER TABLE results ADD COLUMN warm_start_from TEXT;
CREATE TABLE end_states (
    point_hash TEXT NOT NULL,
    solver_version TEXT NOT NULL,
    state BLOB NOT NULL,
    PRIMARY KEY (point_hash, solver_version)
);
