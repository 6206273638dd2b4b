-- Job records of the redres planning service (shared PostgreSQL store).
-- Same columns and meaning as migrations/sqlite/0001_jobs.sql, in PostgreSQL types: ids are UUID
-- (v7, so id order = acceptance order; the uuid type compares bytewise, no collation involved),
-- times are Unix milliseconds (UTC) as BIGINT. Lease times are taken from the database clock, so
-- replicas with skewed clocks still agree on when a lease expired.
CREATE TABLE jobs (
    id                     UUID PRIMARY KEY,
    status                 TEXT NOT NULL CHECK (status IN ('queued','running','succeeded','failed','cancelled')),
    strategy               TEXT NOT NULL,
    request                TEXT NOT NULL,
    created_by             TEXT NOT NULL,
    created_at             BIGINT NOT NULL,
    started_at             BIGINT,
    finished_at            BIGINT,
    progress               DOUBLE PRECISION NOT NULL DEFAULT 0,
    attempts               INTEGER NOT NULL DEFAULT 0,
    error                  TEXT,
    plan                   TEXT,
    plan_sha256            TEXT,
    feasible               BOOLEAN,
    lease_owner            TEXT,
    lease_expires_at       BIGINT,
    -- the worker (replica instance + thread) whose result was stored: audit of scale-out runs
    completed_by           TEXT,
    approval               TEXT,
    approval_rig           TEXT,
    approved_at            BIGINT,
    agent_lease_owner      TEXT,
    agent_lease_expires_at BIGINT,
    executed               BOOLEAN NOT NULL DEFAULT FALSE
);
CREATE INDEX jobs_status_id ON jobs (status, id);
-- the claim scan: only unfinished jobs, in id order
CREATE INDEX jobs_claimable ON jobs (id) WHERE status IN ('queued', 'running');
CREATE INDEX jobs_rig ON jobs (approval_rig, executed, approved_at);

CREATE TABLE idempotency (
    key         TEXT PRIMARY KEY,
    job_id      UUID NOT NULL REFERENCES jobs (id),
    fingerprint TEXT NOT NULL,
    created_at  BIGINT NOT NULL
);

CREATE TABLE executions (
    id          UUID PRIMARY KEY,
    job_id      UUID NOT NULL REFERENCES jobs (id),
    recorded_by TEXT NOT NULL,
    recorded_at BIGINT NOT NULL,
    report      TEXT NOT NULL
);
CREATE INDEX executions_job ON executions (job_id, recorded_at);
