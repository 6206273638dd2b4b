-- Issue 23: an approval is spent when an agent starts executing it. `execution_id` is the id the
-- agent chose (and spooled) before its first motion frame; its record carries the same id. A job
-- with an execution start is never leased again; without a final record by the (renewed) agent
-- lease expiry the service writes a `failed` record with that id ("agent lost during execution").
ALTER TABLE jobs ADD COLUMN execution_id TEXT;
ALTER TABLE jobs ADD COLUMN execution_started_at INTEGER;
ALTER TABLE jobs ADD COLUMN execution_started_by TEXT;
