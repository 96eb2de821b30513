-- Which worker process solved each result (its lease owner name). Nullable: results stored
-- before the column existed have none.
ALTER TABLE results ADD COLUMN worker TEXT;

-- Worker pools, each renewing its row while it runs (every heartbeat, on the database's clock),
-- so that /metrics lists the live ones; a pool that stops deletes its row, one that dies leaves
-- it to age.
CREATE TABLE workers (
    owner TEXT PRIMARY KEY,
    solver_version TEXT NOT NULL,
    concurrency BIGINT NOT NULL,
    started_at DOUBLE PRECISION NOT NULL,
    last_seen DOUBLE PRECISION NOT NULL
);
