-- The job queue and what jobs produce. Times are milliseconds since the Unix epoch.
CREATE TABLE jobs (
    -- Insertion order: the queue's FIFO order and the cursor of GET /jobs.
    seq         INTEGER PRIMARY KEY AUTOINCREMENT,
    id          TEXT    NOT NULL UNIQUE,
    process_id  TEXT    NOT NULL,
    -- 'leaf' jobs run on the simulation pool; 'composite' jobs (studies) fan out into leaf jobs.
    kind        TEXT    NOT NULL CHECK (kind IN ('leaf', 'composite')),
    status      TEXT    NOT NULL CHECK (status IN ('accepted', 'running', 'successful', 'failed', 'dismissed')),
    -- Content hash of the normalized request and the model version: the deduplication key.
    request_key TEXT    NOT NULL,
    -- The normalized request (JSON) a worker executes.
    inputs      TEXT    NOT NULL,
    -- OGC subscriber (JSON) or NULL.
    subscriber  TEXT,
    -- The study that created this job, if any.
    parent_id   TEXT,
    progress    INTEGER NOT NULL DEFAULT 0,
    message     TEXT,
    -- Incremented by every claim; fences heartbeats and completion of a stale worker.
    attempt     INTEGER NOT NULL DEFAULT 0,
    lease_until INTEGER,
    worker      TEXT,
    created     INTEGER NOT NULL,
    started     INTEGER,
    updated     INTEGER NOT NULL,
    finished    INTEGER
);
CREATE INDEX jobs_request_key ON jobs (request_key, status);
CREATE INDEX jobs_queue ON jobs (status, kind, seq);
CREATE INDEX jobs_process ON jobs (process_id, seq);
CREATE INDEX jobs_parent ON jobs (parent_id);

-- The results document of a successful job, or the problem document of a failed one.
CREATE TABLE results (
    job_id   TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    document TEXT NOT NULL,
    failed   INTEGER NOT NULL DEFAULT 0
);

-- A job's time series, columnar and compressed (see src/jobs/series.rs).
CREATE TABLE series (
    job_id     TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    interval_s REAL    NOT NULL,
    rows       INTEGER NOT NULL,
    columns    TEXT    NOT NULL,
    encoding   TEXT    NOT NULL,
    data       BLOB    NOT NULL
);

-- The cases of a study: case index -> the simulate job that answers it (deduplicated, so a
-- job may answer cases of several studies).
CREATE TABLE job_links (
    parent_id TEXT    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    idx       INTEGER NOT NULL,
    child_id  TEXT    NOT NULL,
    PRIMARY KEY (parent_id, idx)
);
