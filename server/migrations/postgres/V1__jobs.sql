-- Version 1 of the PostgreSQL store: the tables of the SQLite store's version 1, in
-- PostgreSQL's types (BIGSERIAL, BIGINT, BYTEA). Never edit a migration that has shipped: add
-- the next version instead, additive only, so that replicas of two releases share the database
-- during a rolling upgrade.
CREATE TABLE jobs (
    seq BIGSERIAL PRIMARY KEY,
    id TEXT NOT NULL UNIQUE,
    kind TEXT NOT NULL,
    state TEXT NOT NULL,
    spec TEXT NOT NULL,
    content_hash TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,
    progress_done BIGINT NOT NULL DEFAULT 0,
    progress_total BIGINT NOT NULL,
    error TEXT,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    summary TEXT,
    columns TEXT
);
CREATE INDEX jobs_state ON jobs(state, seq);
CREATE TABLE artifacts (
    job_seq BIGINT NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    name TEXT NOT NULL,
    content BYTEA NOT NULL,
    PRIMARY KEY (job_seq, name)
);
CREATE TABLE samples (
    job_seq BIGINT NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    chunk BIGINT NOT NULL,
    n_rows BIGINT NOT NULL,
    vals BYTEA NOT NULL,
    PRIMARY KEY (job_seq, chunk)
);
CREATE TABLE sweep_rows (
    job_seq BIGINT NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    idx BIGINT NOT NULL,
    point BIGINT NOT NULL,
    parameters BYTEA NOT NULL,
    status TEXT NOT NULL,
    stop_time_s BYTEA,
    warnings BIGINT NOT NULL,
    error TEXT,
    final_values BYTEA NOT NULL,
    parameters_json TEXT,
    PRIMARY KEY (job_seq, idx)
);
CREATE TABLE job_events (
    job_seq BIGINT NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    id BIGINT NOT NULL,
    is_final BOOLEAN NOT NULL,
    message TEXT NOT NULL,
    PRIMARY KEY (job_seq, id)
);
