//! The store suite's checks of sweep chunks (tests/store.rs runs each against both stores,
//! on a fresh database): a sweep's first claim splits it, its chunks go to different claimers,
//! their rows land in run order whatever order they commit in, the job succeeds with its last
//! chunk only and in that chunk's transaction, a stale chunk commit is refused, and a cancel
//! refuses every chunk's renewal.

use std::time::Duration;

use grasplab::service::store::{
    ChunkResults, ChunkSpan, JobKind, JobState, JobStore, ResultRows, StoreError, SweepRecord,
};
use serde_json::{Value, json};

use super::suite::{Check, lease, lease_of, new_job};

/// Every check, by name (the name is also the check's database on PostgreSQL).
pub const CHECKS: [(&str, Check); 4] = [
    (
        "chunks_order",
        chunks_go_to_different_claimers_and_land_in_run_order,
    ),
    (
        "chunks_last",
        the_job_succeeds_in_the_transaction_of_its_last_chunk_only,
    ),
    ("chunks_stale", a_stale_chunk_commit_is_refused),
    ("chunks_cancel", a_cancel_refuses_every_chunks_renewal),
];

/// A sweep job `id` of `total` runs, inserted.
pub fn sweep(store: &dyn JobStore, id: &str, total: u64) {
    let mut job = new_job(id, None);
    job.kind = JobKind::Sweep;
    job.total = total;
    store.insert(&job).expect("insert");
}

/// Run `k`'s typed row and summary row (distinct for every run).
fn run_rows(k: u64) -> (SweepRecord, Value) {
    let record = SweepRecord {
        index: k,
        parameters: vec![json!(k as f64 * 0.5)],
        status: "stopped".into(),
        stop_time_s: Some(k as f64 + 0.25),
        warnings: k,
        error: None,
        values: vec![-0.0, k as f64 / 3.0],
    };
    (record, json!({"index": k, "p": k as f64 * 0.5}))
}

/// The results of a chunk's runs.
fn results(span: ChunkSpan) -> ChunkResults {
    let (rows, runs) = (span.first..span.first + span.runs).map(run_rows).unzip();
    ChunkResults {
        columns: vec!["index".into(), "p".into()],
        parameters: vec!["p".into()],
        runs,
        rows,
    }
}

/// Commits a chunk, its events' texts `"<event id>:<done>:<k>"`; `None` if refused.
pub fn commit(
    store: &dyn JobStore,
    id: &str,
    span: ChunkSpan,
    fence: u64,
) -> Option<(bool, Vec<String>)> {
    let committed = store
        .commit_chunk(
            id,
            span.index,
            fence,
            "t9",
            &results(span),
            &mut |n, done, k| format!("{n}:{done}:{k}"),
        )
        .expect("commit");
    committed.map(|c| (c.finished, c.events.into_iter().map(|e| e.text).collect()))
}

fn state(store: &dyn JobStore, id: &str) -> JobState {
    store.get(id).expect("get").expect("the job").state
}

fn chunks_go_to_different_claimers_and_land_in_run_order(store: &dyn JobStore) {
    sweep(store, "s", 10);
    let (a, b) = (lease_of("replica-a", 60_000), lease_of("replica-b", 60_000));
    let first = store.claim(&a, "t1", 4).expect("claim").expect("chunk 0");
    assert!(first.started && !first.expired, "{first:?}");
    assert_eq!(
        first.chunk,
        Some(ChunkSpan {
            index: 0,
            first: 0,
            runs: 4
        })
    );
    let job = store.get("s").expect("get").expect("job");
    assert_eq!(job.state, JobState::Running);
    assert_eq!(
        job.started_at.as_deref(),
        Some("t1"),
        "started at the first claim"
    );
    let second = store.claim(&b, "t2", 4).expect("claim").expect("chunk 1");
    let third = store.claim(&a, "t3", 4).expect("claim").expect("chunk 2");
    assert!(!second.started && !third.started);
    let spans: Vec<ChunkSpan> = [&first, &second, &third]
        .iter()
        .map(|c| c.chunk.expect("a chunk"))
        .collect();
    assert_eq!(
        spans.iter().map(|s| (s.first, s.runs)).collect::<Vec<_>>(),
        [(0, 4), (4, 4), (8, 2)]
    );
    assert!(
        store.claim(&b, "t4", 4).expect("claim").is_none(),
        "every chunk is taken"
    );
    assert_eq!(
        store
            .get("s")
            .expect("get")
            .expect("job")
            .started_at
            .as_deref(),
        Some("t1"),
        "a later chunk's claim keeps the start"
    );

    // Out of order: the last chunk, then the first, then the middle one.
    let (done, events) = commit(store, "s", spans[2], third.fence).expect("chunk 2");
    assert!(!done && state(store, "s") == JobState::Running);
    assert_eq!(
        events,
        ["1:1:0", "2:2:1"],
        "events count the runs done over all chunks"
    );
    assert_eq!(store.get("s").expect("get").expect("job").progress, (2, 10));
    assert!(store.summary("s").expect("summary").is_none());
    let (done, events) = commit(store, "s", spans[0], first.fence).expect("chunk 0");
    assert!(!done);
    assert_eq!(events, ["3:3:0", "4:4:1", "5:5:2", "6:6:3"]);
    let (done, events) = commit(store, "s", spans[1], second.fence).expect("chunk 1");
    assert!(done, "the last chunk completes the job");
    assert_eq!(events.last().map(String::as_str), Some("10:10:3"));
    let job = store.get("s").expect("get").expect("job");
    assert_eq!((job.state, job.progress), (JobState::Succeeded, (10, 10)));
    assert_eq!(job.finished_at.as_deref(), Some("t9"));

    let ResultRows::Sweep(rows) = store.rows("s", 0, 100).expect("rows") else {
        panic!("a sweep's rows");
    };
    let (expected, runs): (Vec<SweepRecord>, Vec<Value>) = (0..10).map(run_rows).unzip();
    assert_eq!(rows, expected, "every run once, in run order");
    let summary = store.summary("s").expect("summary").expect("a summary");
    assert_eq!(
        summary,
        json!({"runs": runs, "parameters": ["p"]}).to_string(),
        "the summary of the runs in run order"
    );
    assert_eq!(
        store.columns("s").expect("columns"),
        Some(vec!["index".to_owned(), "p".to_owned()])
    );
    let logged: Vec<u64> = store
        .events_after("s", 0, 100)
        .expect("events")
        .iter()
        .map(|e| e.id)
        .collect();
    assert_eq!(logged, (1..=10).collect::<Vec<_>>());
}

fn the_job_succeeds_in_the_transaction_of_its_last_chunk_only(store: &dyn JobStore) {
    sweep(store, "s", 3);
    let claim = store
        .claim(&lease(), "t", 2)
        .expect("claim")
        .expect("chunk 0");
    let span = claim.chunk.expect("a chunk");
    assert!(commit(store, "s", span, claim.fence).is_some_and(|(done, _)| !done));
    let last = store
        .claim(&lease(), "t", 2)
        .expect("claim")
        .expect("chunk 1");
    let last_span = last.chunk.expect("a chunk");
    // A commit that fails midway (rows that do not fit the chunk) writes nothing at all.
    let mut short = results(last_span);
    short.rows.clear();
    let refused = store.commit_chunk(
        "s",
        last_span.index,
        last.fence,
        "t",
        &short,
        &mut |_, _, _| String::new(),
    );
    assert!(
        matches!(refused, Err(StoreError::Mismatch { .. })),
        "{refused:?}"
    );
    let job = store.get("s").expect("get").expect("job");
    assert_eq!((job.state, job.progress.0), (JobState::Running, 2));
    assert!(store.summary("s").expect("summary").is_none());
    assert_eq!(store.event_log_end("s").expect("end"), (2, false));
    // The chunk still runs under its token: its worker renews it and commits it whole.
    assert!(
        store
            .renew_chunk("s", last_span.index, last.fence, &lease(), 1)
            .expect("renew")
    );
    assert_eq!(store.get("s").expect("get").expect("job").progress, (3, 3));
    let (done, _) = commit(store, "s", last_span, last.fence).expect("committed");
    assert!(done && state(store, "s") == JobState::Succeeded);
    let ResultRows::Sweep(rows) = store.rows("s", 0, 100).expect("rows") else {
        panic!("a sweep's rows");
    };
    assert_eq!(rows.len(), 3);
    // A commit after the job's end is refused.
    assert!(commit(store, "s", last_span, last.fence).is_none());
}

fn a_stale_chunk_commit_is_refused(store: &dyn JobStore) {
    sweep(store, "s", 4);
    let stalled = store
        .claim(&lease_of("stalled", 1), "t", 2)
        .expect("claim")
        .expect("chunk 0");
    std::thread::sleep(Duration::from_millis(20));
    let again = store
        .claim(&lease(), "t", 2)
        .expect("claim")
        .expect("again");
    assert_eq!(
        again.chunk, stalled.chunk,
        "the oldest claimable chunk: its lease ended"
    );
    assert!(again.expired && !again.started, "{again:?}");
    assert_eq!(again.fence, stalled.fence + 1);
    let span = again.chunk.expect("a chunk");
    assert!(
        !store
            .renew_chunk("s", span.index, stalled.fence, &lease(), 1)
            .expect("renew"),
        "the stalled worker's renewal is refused"
    );
    assert!(
        commit(store, "s", span, stalled.fence).is_none(),
        "and so is its commit"
    );
    assert!(
        !store
            .fail_chunk("s", span.index, stalled.fence, "t", "{}")
            .expect("fail")
    );
    assert!(
        !store
            .requeue_chunk("s", span.index, stalled.fence)
            .expect("requeue")
    );
    assert!(commit(store, "s", span, again.fence).is_some());
    let other = store
        .claim(&lease(), "t", 2)
        .expect("claim")
        .expect("chunk 1");
    assert!(commit(store, "s", other.chunk.expect("a chunk"), other.fence).is_some_and(|c| c.0));
    let ResultRows::Sweep(rows) = store.rows("s", 0, 100).expect("rows") else {
        panic!("a sweep's rows");
    };
    assert_eq!(
        rows.iter().map(|r| r.index).collect::<Vec<_>>(),
        [0, 1, 2, 3],
        "no run twice"
    );
}

fn a_cancel_refuses_every_chunks_renewal(store: &dyn JobStore) {
    sweep(store, "s", 6);
    let claims: Vec<_> = (0..2)
        .map(|_| {
            store
                .claim(&lease(), "t", 2)
                .expect("claim")
                .expect("a chunk")
        })
        .collect();
    assert!(store.cancel("s", "t").expect("cancel"));
    for c in &claims {
        let span = c.chunk.expect("a chunk");
        assert!(
            !store
                .renew_chunk("s", span.index, c.fence, &lease(), 1)
                .expect("renew"),
            "chunk {} keeps no lease",
            span.index
        );
        assert!(commit(store, "s", span, c.fence).is_none());
    }
    assert!(
        store.claim(&lease(), "t", 2).expect("claim").is_none(),
        "a canceled sweep's queued chunk is not claimed"
    );
    assert_eq!(state(store, "s"), JobState::Canceled);
    let ResultRows::Sweep(rows) = store.rows("s", 0, 100).expect("rows") else {
        panic!("a sweep's rows");
    };
    assert!(rows.is_empty());
}
