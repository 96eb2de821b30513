-- Two outputs that show the flexible wing's mechanism (docs/validation.md). Nullable: results of
-- solver versions that did not compute them have none.
ALTER TABLE results ADD COLUMN mid_stroke_geometric_aoa_deg DOUBLE PRECISION;
ALTER TABLE results ADD COLUMN tip_bending_velocity_m_s DOUBLE PRECISION;
