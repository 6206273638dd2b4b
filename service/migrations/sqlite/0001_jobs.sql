-- Job records of the redres planning service (embedded SQLite store).
-- Times are Unix milliseconds (UTC). Ids are UUID v7 text: id order = acceptance order.
CREATE TABLE jobs (
    id                     TEXT PRIMARY KEY NOT NULL,
    status                 TEXT NOT NULL CHECK (status IN ('queued','running','succeeded','failed','cancelled')),
    strategy               TEXT NOT NULL,
    request                TEXT NOT NULL,
    created_by             TEXT NOT NULL,
    created_at             INTEGER NOT NULL,
    started_at             INTEGER,
    finished_at            INTEGER,
    progress               REAL NOT NULL DEFAULT 0,
    attempts               INTEGER NOT NULL DEFAULT 0,
    error                  TEXT,
    plan                   TEXT,
    plan_sha256            TEXT,
    feasible               INTEGER,
    lease_owner            TEXT,
    lease_expires_at       INTEGER,
    approval               TEXT,
    approval_rig           TEXT,
    approved_at            INTEGER,
    agent_lease_owner      TEXT,
    agent_lease_expires_at INTEGER,
    executed               INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX jobs_status_id ON jobs (status, id);
CREATE INDEX jobs_rig ON jobs (approval_rig, executed, approved_at);

CREATE TABLE idempotency (
    key         TEXT PRIMARY KEY NOT NULL,
    job_id      TEXT NOT NULL REFERENCES jobs (id),
    fingerprint TEXT NOT NULL,
    created_at  INTEGER NOT NULL
);

CREATE TABLE executions (
    id          TEXT PRIMARY KEY NOT NULL,
    job_id      TEXT NOT NULL REFERENCES jobs (id),
    recorded_by TEXT NOT NULL,
    recorded_at INTEGER NOT NULL,
    report      TEXT NOT NULL
);
CREATE INDEX executions_job ON executions (job_id, recorded_at);
