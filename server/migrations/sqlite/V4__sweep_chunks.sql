-- Version 4: a sweep job's chunks. The first claim of a sweep splits it into chunks of runs
-- (first_run, n_runs), each claimed like a job: its own state (queued, running, done),
-- fencing token and lease (owner and end, milliseconds since 1970 by the database's clock),
-- renewed by heartbeat with runs_done. A chunk's rows land in sweep_rows in the transaction
-- that marks it done, with its summary rows (runs, a JSON array); the transaction that
-- completes the last chunk marks the job succeeded with the whole summary. lease_owner stays
-- on a done chunk: the replica that ran it. Additive: a binary of version 3 ignores the table
-- (it runs a queued sweep whole, and never claims a chunked one: its lease stays NULL).
CREATE TABLE sweep_chunks (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    first_run INTEGER NOT NULL,
    n_runs INTEGER NOT NULL,
    state TEXT NOT NULL,
    fence INTEGER NOT NULL DEFAULT 0,
    lease_owner TEXT,
    lease_expires_ms INTEGER,
    runs_done INTEGER NOT NULL DEFAULT 0,
    runs TEXT,
    PRIMARY KEY (job_seq, idx)
);
CREATE INDEX sweep_chunks_state ON sweep_chunks(state, job_seq, idx);
