-- Sweeps as submitted, with the resolved base design and what regenerates their points.
CREATE TABLE sweeps (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL,
    request_json TEXT NOT NULL,
    base_json TEXT NOT NULL,
    doe TEXT NOT NULL,
    seed BIGINT NOT NULL,
    solver_version TEXT NOT NULL,
    priority BIGINT NOT NULL,
    -- active | cancelled; progress comes from the points
    status TEXT NOT NULL,
    point_count BIGINT NOT NULL,
    created_at DOUBLE PRECISION NOT NULL
);

CREATE TABLE sweep_tags (
    sweep_id BIGINT NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
    tag TEXT NOT NULL,
    PRIMARY KEY (sweep_id, tag)
);
CREATE INDEX sweep_tags_tag ON sweep_tags (tag);

-- The queue: one row per design point of a sweep. A claim is a lease (owner, expiry).
CREATE TABLE points (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    sweep_id BIGINT NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
    idx BIGINT NOT NULL,
    point_hash TEXT NOT NULL,
    params_json TEXT NOT NULL,
    design_json TEXT NOT NULL,
    -- queued | running | done | failed | cancelled
    status TEXT NOT NULL,
    priority BIGINT NOT NULL,
    -- the version whose result this point shows once done
    solver_version TEXT NOT NULL,
    attempts BIGINT NOT NULL DEFAULT 0,
    lease_owner TEXT,
    lease_expires_at DOUBLE PRECISION,
    error TEXT,
    started_at DOUBLE PRECISION,
    finished_at DOUBLE PRECISION,
    UNIQUE (sweep_id, point_hash)
);
CREATE INDEX points_claim ON points (status, priority, id);
CREATE INDEX points_hash ON points (point_hash);
CREATE INDEX points_sweep ON points (sweep_id, idx);

-- The varied parameters of each point, typed, so SQL can filter on them.
CREATE TABLE point_params (
    point_id BIGINT NOT NULL REFERENCES points (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    value DOUBLE PRECISION,
    text_value TEXT,
    PRIMARY KEY (point_id, name)
);
CREATE INDEX point_params_value ON point_params (name, value);

-- Results, keyed by what was computed: this table is the cache.
CREATE TABLE results (
    point_hash TEXT NOT NULL,
    solver_version TEXT NOT NULL,
    mean_thrust_gf DOUBLE PRECISION NOT NULL,
    mean_roll_nmm DOUBLE PRECISION NOT NULL,
    mean_pitch_nmm DOUBLE PRECISION NOT NULL,
    mean_yaw_nmm DOUBLE PRECISION NOT NULL,
    peak_roll_nmm DOUBLE PRECISION NOT NULL,
    peak_pitch_nmm DOUBLE PRECISION NOT NULL,
    peak_yaw_nmm DOUBLE PRECISION NOT NULL,
    power_mw DOUBLE PRECISION NOT NULL,
    tip_displacement_mm DOUBLE PRECISION NOT NULL,
    pitch_amplitude_deg DOUBLE PRECISION NOT NULL,
    mid_stroke_aoa_deg DOUBLE PRECISION NOT NULL,
    wing_mass_g DOUBLE PRECISION NOT NULL,
    vehicle_mass_g DOUBLE PRECISION NOT NULL,
    cycles BIGINT NOT NULL,
    steps BIGINT NOT NULL,
    newton_iterations BIGINT NOT NULL,
    periodic BIGINT NOT NULL,
    solve_s DOUBLE PRECISION NOT NULL,
    warnings TEXT NOT NULL,
    history_json TEXT,
    created_at DOUBLE PRECISION NOT NULL,
    PRIMARY KEY (point_hash, solver_version)
);
CREATE INDEX results_thrust ON results (mean_thrust_gf);
