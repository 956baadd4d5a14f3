-- Version 1 of the SQLite store: the schema of the hand-rolled version 4 (PRAGMA user_version
-- 4, which this migration also sets, so a binary from before migrations opens the database as
-- its own). Never edit a migration that has shipped: refinery keeps its checksum and refuses a
-- database whose applied migration differs; add the next version instead (additive only).
CREATE TABLE jobs (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT NOT NULL UNIQUE,
    kind TEXT NOT NULL,
    state TEXT NOT NULL,
    spec TEXT NOT NULL,
    content_hash TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,
    progress_done INTEGER NOT NULL DEFAULT 0,
    progress_total INTEGER NOT NULL,
    error TEXT,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    summary TEXT,
    columns TEXT
);
CREATE INDEX jobs_state ON jobs(state, seq);
CREATE TABLE artifacts (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    name TEXT NOT NULL,
    content BLOB NOT NULL,
    PRIMARY KEY (job_seq, name)
) WITHOUT ROWID;
CREATE TABLE samples (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    chunk INTEGER NOT NULL,
    n_rows INTEGER NOT NULL,
    vals BLOB NOT NULL,
    PRIMARY KEY (job_seq, chunk)
);
CREATE TABLE sweep_rows (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    point INTEGER NOT NULL,
    parameters BLOB NOT NULL,
    status TEXT NOT NULL,
    stop_time_s BLOB,
    warnings INTEGER NOT NULL,
    error TEXT,
    final_values BLOB NOT NULL,
    parameters_json TEXT,
    PRIMARY KEY (job_seq, idx)
) WITHOUT ROWID;
CREATE TABLE job_events (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    id INTEGER NOT NULL,
    is_final INTEGER NOT NULL,
    message TEXT NOT NULL,
    PRIMARY KEY (job_seq, id)
) WITHOUT ROWID;
PRAGMA user_version = 4;
