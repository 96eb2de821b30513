-- Baselines: a finished sweep's points pinned under a name, each with its design and its compared
-- outputs or its error. They are copies, so a baseline outlives its sweep and is never changed by
-- a later result; a sweep is compared with one point by point, by the varied parameters' values.
CREATE TABLE baselines (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    -- the sweep pinned, which may since have been deleted, and its name then
    sweep_id BIGINT NOT NULL,
    sweep_name TEXT NOT NULL,
    solver_version TEXT NOT NULL,
    -- every compared output's tolerance, {"name": {"abs": …, "rel": …}}
    tolerances_json TEXT NOT NULL,
    point_count BIGINT NOT NULL,
    created_at DOUBLE PRECISION NOT NULL
);

CREATE TABLE baseline_points (
    baseline_id BIGINT NOT NULL REFERENCES baselines (id) ON DELETE CASCADE,
    idx BIGINT NOT NULL,
    params_json TEXT NOT NULL,
    design_json TEXT NOT NULL,
    -- {"output": value}; null when the point failed
    outputs_json TEXT,
    error TEXT,
    PRIMARY KEY (baseline_id, idx)
);
