//! The checks of the store suite (tests/store.rs runs each against both stores, on a fresh
//! database): one function per property, through the `JobStore` trait only.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

use grasplab::service::store::{
    Claim, Inserted, JobKind, JobResults, JobState, JobStore, Lease, NewJob, ResultRows,
    StoreError, SweepRecord,
};
use serde_json::json;

/// A check of the suite.
pub type Check = fn(&dyn JobStore);

/// Every check, by name (the name is also the check's database on PostgreSQL).
pub const CHECKS: [(&str, Check); 20] = [
    (
        "life",
        a_job_goes_through_its_life_and_its_results_land_with_succeeded,
    ),
    ("idempotency", the_idempotency_key_returns_the_first_job),
    (
        "idempotency_at_once",
        one_key_inserted_at_once_makes_one_job,
    ),
    ("paging", lists_page_in_insertion_order_and_filter_by_state),
    ("cancel", cancel_stops_queued_and_running_jobs_only),
    (
        "recovery",
        recovery_and_requeue_put_running_jobs_back_in_order,
    ),
    ("samples", samples_come_back_bit_for_bit_from_any_range),
    ("sweep", sweep_rows_come_back_bit_for_bit),
    ("mismatch", results_that_do_not_fit_their_job_are_refused),
    ("fail", a_failed_job_keeps_its_error),
    (
        "delete",
        delete_removes_finished_jobs_with_their_results_only,
    ),
    ("unknown", an_unknown_job_has_nothing),
    (
        "events",
        events_are_numbered_per_job_and_read_back_after_an_id,
    ),
    (
        "events_at_once",
        events_appended_at_once_get_distinct_ids_in_order,
    ),
    ("events_delete", deleting_a_job_deletes_its_event_log),
    (
        "fence",
        a_stale_worker_cannot_store_over_a_restarted_or_canceled_job,
    ),
    ("claims", claims_take_the_oldest_job_and_never_one_twice),
    (
        "claims_at_once",
        claimers_at_once_get_every_job_exactly_once,
    ),
    (
        "renew",
        a_renewal_keeps_the_lease_and_stores_progress_until_canceled,
    ),
    (
        "retention",
        retention_deletes_jobs_finished_before_the_cutoff_only,
    ),
];

/// A lease of `owner` for `millis` ms.
pub fn lease_of(owner: &str, millis: u64) -> Lease {
    Lease {
        owner: owner.into(),
        duration: Duration::from_millis(millis),
    }
}

/// Runs per chunk of a sweep in the claims of these checks.
pub const CHUNK_RUNS: u64 = 25;

/// This replica's lease: long enough never to end in a check.
pub fn lease() -> Lease {
    lease_of("replica-a", 60_000)
}

/// A run job of 10 progress units.
pub fn new_job(id: &str, key: Option<&str>) -> NewJob {
    NewJob {
        id: id.into(),
        kind: JobKind::Run,
        spec: format!("{{\"preset\":\"{id}\"}}"),
        content_hash: format!("hash-{id}"),
        idempotency_key: key.map(str::to_owned),
        total: 10,
        created_at: "2026-01-01T00:00:00Z".into(),
    }
}

fn inserted(store: &dyn JobStore, job: &NewJob) -> grasplab::service::store::StoredJob {
    match store.insert(job).expect("insert") {
        Inserted::New(j) => j,
        Inserted::Existing(j) => panic!("{} already existed as {}", job.id, j.id),
    }
}

fn state(store: &dyn JobStore, id: &str) -> JobState {
    store.get(id).expect("get").expect("the job").state
}

fn samples(rows: Vec<Vec<f64>>, width: usize) -> JobResults {
    JobResults {
        summary: "{\"status\":\"finished\"}".into(),
        columns: (0..width).map(|k| format!("c{k}")).collect(),
        rows: ResultRows::Samples(rows),
    }
}

/// The bits of every value (NaN payloads, `-0.0` kept apart).
fn bits(rows: &ResultRows) -> Vec<Vec<u64>> {
    match rows {
        ResultRows::Samples(rows) => rows
            .iter()
            .map(|r| r.iter().map(|v| v.to_bits()).collect())
            .collect(),
        ResultRows::Sweep(rows) => rows
            .iter()
            .map(|r| {
                let mut b = vec![r.index, r.warnings];
                b.extend(r.stop_time_s.map(f64::to_bits));
                b.extend(r.values.iter().map(|v| v.to_bits()));
                b
            })
            .collect(),
    }
}

/// Values that text formats lose or bend.
const SPECIAL: [f64; 10] = [
    f64::NAN,
    -f64::NAN,
    f64::from_bits(0x7ff8_0000_dead_beef),
    f64::INFINITY,
    f64::NEG_INFINITY,
    -0.0,
    5e-324,
    f64::MIN_POSITIVE / 3.0,
    f64::MAX,
    -0.1,
];

fn a_job_goes_through_its_life_and_its_results_land_with_succeeded(store: &dyn JobStore) {
    let job = inserted(store, &new_job("a", None));
    assert_eq!(job.state, JobState::Queued);
    assert_eq!(job.progress, (0, 10));
    assert_eq!(
        (job.spec.as_str(), job.content_hash.as_str()),
        ("{\"preset\":\"a\"}", "hash-a")
    );
    assert_eq!(job.started_at, None);
    assert_eq!(store.get("a").expect("get"), Some(job));
    assert!(store.start("a", &lease(), "t1").expect("start").is_some());
    assert!(
        store.start("a", &lease(), "t1").expect("start").is_none(),
        "only a queued job starts"
    );
    let running = store.get("a").expect("get").expect("job");
    assert_eq!(
        (running.state, running.started_at.as_deref()),
        (JobState::Running, Some("t1"))
    );
    assert_eq!(store.summary("a").expect("summary"), None);
    assert_eq!(store.columns("a").expect("columns"), None);
    let rows: Vec<Vec<f64>> = (0..5).map(|i| vec![f64::from(i), 4.0]).collect();
    store
        .succeed("a", 1, "t2", &samples(rows, 2))
        .expect("succeed");
    let done = store.get("a").expect("get").expect("job");
    assert_eq!(done.state, JobState::Succeeded);
    assert_eq!(done.progress, (10, 10));
    assert_eq!(done.finished_at.as_deref(), Some("t2"));
    assert_eq!(
        store.summary("a").expect("summary").as_deref(),
        Some("{\"status\":\"finished\"}")
    );
    assert_eq!(
        store.columns("a").expect("columns"),
        Some(vec!["c0".to_owned(), "c1".to_owned()])
    );
    assert_eq!(
        store.rows("a", 3, 10).expect("rows"),
        ResultRows::Samples(vec![vec![3.0, 4.0], vec![4.0, 4.0]])
    );
    assert!(
        !store.cancel("a", "t3").expect("cancel"),
        "a finished job is not canceled"
    );
    assert_eq!(state(store, "a"), JobState::Succeeded);
    assert_eq!(store.artifact("a", "fig.svg").expect("artifact"), None);
    store.put_artifact("a", "fig.svg", b"<svg/>").expect("put");
    assert_eq!(
        store.artifact("a", "fig.svg").expect("artifact").as_deref(),
        Some(&b"<svg/>"[..])
    );
    store
        .put_artifact("a", "fig.svg", b"<svg>2</svg>")
        .expect("replace");
    assert_eq!(
        store.artifact("a", "fig.svg").expect("artifact").as_deref(),
        Some(&b"<svg>2</svg>"[..]),
        "an artifact put again replaces the first"
    );
}

fn the_idempotency_key_returns_the_first_job(store: &dyn JobStore) {
    let first = inserted(store, &new_job("a", Some("k")));
    let Inserted::Existing(again) = store.insert(&new_job("b", Some("k"))).expect("insert") else {
        panic!("the key's job expected");
    };
    assert_eq!(again, first);
    assert!(store.get("b").expect("get").is_none(), "no second job");
    inserted(store, &new_job("c", Some("other")));
    inserted(store, &new_job("d", None));
    inserted(store, &new_job("e", None));
    assert_eq!(store.list(None, 0, 100).expect("list").len(), 4);
}

fn one_key_inserted_at_once_makes_one_job(store: &dyn JobStore) {
    // The store is borrowed; the threads share it through a scope.
    let results: Vec<Inserted> = std::thread::scope(|s| {
        let barrier = Arc::new(std::sync::Barrier::new(8));
        let handles: Vec<_> = (0..8)
            .map(|k| {
                let barrier = Arc::clone(&barrier);
                s.spawn(move || {
                    barrier.wait();
                    store
                        .insert(&new_job(&format!("j{k}"), Some("same")))
                        .expect("insert")
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("thread"))
            .collect()
    });
    let new: Vec<&str> = results
        .iter()
        .filter_map(|r| match r {
            Inserted::New(j) => Some(j.id.as_str()),
            Inserted::Existing(_) => None,
        })
        .collect();
    assert_eq!(new.len(), 1, "one job is new: {new:?}");
    let ids: BTreeSet<&str> = results
        .iter()
        .map(|r| match r {
            Inserted::New(j) | Inserted::Existing(j) => j.id.as_str(),
        })
        .collect();
    assert_eq!(
        ids,
        BTreeSet::from([new[0]]),
        "every insert answers the one job"
    );
    assert_eq!(store.list(None, 0, 100).expect("list").len(), 1);
}

fn lists_page_in_insertion_order_and_filter_by_state(store: &dyn JobStore) {
    let ids: Vec<String> = (0..7).map(|k| format!("p{k}")).collect();
    for id in &ids {
        inserted(store, &new_job(id, None));
    }
    let mut seen = Vec::new();
    let mut after = 0;
    loop {
        let page = store.list(None, after, 3).expect("list");
        assert!(page.len() <= 3);
        let Some(last) = page.last() else { break };
        after = last.seq;
        seen.extend(page.into_iter().map(|j| j.id));
    }
    assert_eq!(seen, ids, "pages of 3 cover every job once, oldest first");
    assert!(store.start("p1", &lease(), "t").expect("start").is_some());
    assert!(store.start("p4", &lease(), "t").expect("start").is_some());
    assert!(store.cancel("p5", "t").expect("cancel"));
    let running: Vec<String> = store
        .list(Some(JobState::Running), 0, 10)
        .expect("list")
        .into_iter()
        .map(|j| j.id)
        .collect();
    assert_eq!(running, ["p1", "p4"]);
    let first = store.list(Some(JobState::Queued), 0, 2).expect("list");
    let rest = store
        .list(Some(JobState::Queued), first[1].seq, 10)
        .expect("list");
    let queued: Vec<&str> = first.iter().chain(&rest).map(|j| j.id.as_str()).collect();
    assert_eq!(queued, ["p0", "p2", "p3", "p6"]);
    assert!(store.list(None, 0, 0).expect("list").is_empty());
    let counts = store.count_by_state().expect("counts");
    assert_eq!(
        counts,
        vec![
            (JobState::Queued, 4),
            (JobState::Running, 2),
            (JobState::Succeeded, 0),
            (JobState::Failed, 0),
            (JobState::Canceled, 1),
        ]
    );
}

fn cancel_stops_queued_and_running_jobs_only(store: &dyn JobStore) {
    for id in ["q", "r", "s"] {
        inserted(store, &new_job(id, None));
    }
    assert!(
        store.cancel("q", "t1").expect("cancel"),
        "a queued job is canceled"
    );
    assert!(
        store.start("q", &lease(), "t2").expect("start").is_none(),
        "a canceled job does not start"
    );
    assert!(store.start("r", &lease(), "t").expect("start").is_some());
    assert!(
        store.cancel("r", "t3").expect("cancel"),
        "a running job is canceled"
    );
    let r = store.get("r").expect("get").expect("job");
    assert_eq!(
        (r.state, r.finished_at.as_deref()),
        (JobState::Canceled, Some("t3"))
    );
    assert!(
        !store.cancel("r", "t4").expect("cancel"),
        "twice is a no-op"
    );
    assert!(!store.cancel("nobody", "t").expect("cancel"));
    assert_eq!(state(store, "s"), JobState::Queued);
}

fn recovery_and_requeue_put_running_jobs_back_in_order(store: &dyn JobStore) {
    for id in ["a", "b", "c", "d"] {
        inserted(store, &new_job(id, None));
    }
    assert!(store.start("b", &lease(), "t").expect("start").is_some());
    assert!(store.requeue("b", 1).expect("requeue"));
    let b = store.get("b").expect("get").expect("job");
    assert_eq!((b.state, b.started_at), (JobState::Queued, None));
    assert!(
        !store
            .requeue("a", 0)
            .expect("requeueing a queued job is a no-op")
    );
    assert_eq!(state(store, "a"), JobState::Queued);
    assert!(store.start("b", &lease(), "t").expect("start").is_some());
    assert!(
        !store.delete("b").expect("delete"),
        "a running job is not deleted"
    );
    assert!(store.cancel("c", "t").expect("cancel"));
    assert!(store.start("d", &lease(), "t").expect("start").is_some());
    store
        .succeed("d", 1, "t", &samples(Vec::new(), 1))
        .expect("succeed");
    assert_eq!(
        store.recover(&lease()).expect("recover"),
        1,
        "the job this replica ran goes back"
    );
    let queued: Vec<String> = store
        .list(Some(JobState::Queued), 0, 10)
        .expect("list")
        .into_iter()
        .map(|j| j.id)
        .collect();
    assert_eq!(queued, ["a", "b"], "oldest first");
    let b = store.get("b").expect("get").expect("job");
    assert_eq!((b.state, b.started_at), (JobState::Queued, None));
    assert_eq!(state(store, "c"), JobState::Canceled);
    assert_eq!(state(store, "d"), JobState::Succeeded);
}

fn samples_come_back_bit_for_bit_from_any_range(store: &dyn JobStore) {
    inserted(store, &new_job("a", None));
    store.start("a", &lease(), "t").expect("start");
    // More rows than two chunks of 100, each a rotation of the special values.
    let n = 207;
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut r = SPECIAL.to_vec();
            r.rotate_left(i % SPECIAL.len());
            r.push(i as f64);
            r
        })
        .collect();
    store
        .succeed("a", 1, "t", &samples(rows.clone(), SPECIAL.len() + 1))
        .expect("succeed");
    let all = ResultRows::Samples(rows.clone());
    assert_eq!(bits(&store.rows("a", 0, 10_000).expect("rows")), bits(&all));
    for (from, limit) in [(0, 1), (99, 2), (100, 100), (150, 500), (n as u64 - 1, 9)] {
        let start = usize::try_from(from).expect("index");
        let end = (start + limit as usize).min(n);
        let want = ResultRows::Samples(rows[start..end].to_vec());
        let got = store.rows("a", from, limit).expect("rows");
        assert_eq!(bits(&got), bits(&want), "rows {from} +{limit}");
    }
    assert!(store.rows("a", n as u64, 10).expect("rows").is_empty());
    assert!(store.rows("a", 5, 0).expect("rows").is_empty());
}

fn sweep_rows_come_back_bit_for_bit(store: &dyn JobStore) {
    let mut job = new_job("s", None);
    job.kind = JobKind::Sweep;
    inserted(store, &job);
    store.start("s", &lease(), "t").expect("start");
    let rows: Vec<SweepRecord> = (0..4_usize)
        .map(|i| SweepRecord {
            index: i as u64,
            parameters: if i == 3 {
                vec![json!(-0.0), json!({"law": "tactile", "kv": [1, 2]})]
            } else {
                vec![json!(-0.0), json!(i as f64 * 0.5)]
            },
            status: if i == 1 { "error" } else { "stopped" }.into(),
            stop_time_s: (i != 1).then_some(SPECIAL[i + 4]),
            warnings: i as u64 * 1000,
            error: (i == 1).then(|| "cannot \"start\", here".to_owned()),
            values: SPECIAL.to_vec(),
        })
        .collect();
    let mut columns = vec![
        "index",
        "p",
        "q",
        "status",
        "stop_time_s",
        "warnings",
        "error",
    ];
    columns.extend(["v"; SPECIAL.len()]);
    let results = JobResults {
        summary: "{\"runs\":[]}".into(),
        columns: columns.iter().map(|c| (*c).to_owned()).collect(),
        rows: ResultRows::Sweep(rows.clone()),
    };
    store.succeed("s", 1, "t", &results).expect("succeed");
    let got = store.rows("s", 0, 100).expect("rows");
    assert_eq!(bits(&got), bits(&ResultRows::Sweep(rows.clone())));
    let ResultRows::Sweep(got) = got else {
        panic!("sweep rows expected")
    };
    for (g, r) in got.iter().zip(&rows) {
        assert_eq!((&g.status, &g.error), (&r.status, &r.error));
        assert_eq!(g.parameters, r.parameters);
    }
    assert!(
        got[0].parameters[0]
            .as_f64()
            .is_some_and(f64::is_sign_negative)
    );
    assert_eq!(got[1].stop_time_s, None);
    assert_eq!(
        bits(&store.rows("s", 2, 1).expect("rows")),
        bits(&ResultRows::Sweep(rows[2..3].to_vec()))
    );
    assert_eq!(store.columns("s").expect("columns"), Some(results.columns));
}

fn results_that_do_not_fit_their_job_are_refused(store: &dyn JobStore) {
    inserted(store, &new_job("a", None));
    store.start("a", &lease(), "t").expect("start");
    let wrong_width = JobResults {
        summary: "{}".into(),
        columns: vec!["t_s".into()],
        rows: ResultRows::Samples(vec![vec![0.0], vec![1.0, 2.0]]),
    };
    let e = store
        .succeed("a", 1, "t", &wrong_width)
        .expect_err("refused");
    assert!(
        matches!(e, StoreError::Mismatch { .. }) && e.to_string().contains("row 1"),
        "{e}"
    );
    let wrong_kind = JobResults {
        summary: "{}".into(),
        columns: Vec::new(),
        rows: ResultRows::Sweep(Vec::new()),
    };
    assert!(matches!(
        store.succeed("a", 1, "t", &wrong_kind),
        Err(StoreError::Mismatch { .. })
    ));
    assert_eq!(state(store, "a"), JobState::Running);
    assert!(
        store.rows("a", 0, 10).expect("rows").is_empty(),
        "no row landed"
    );
    assert!(matches!(
        store.succeed("gone", 1, "t", &samples(Vec::new(), 1)),
        Err(StoreError::Vanished { .. })
    ));
}

fn a_failed_job_keeps_its_error(store: &dyn JobStore) {
    inserted(store, &new_job("a", None));
    store.start("a", &lease(), "t").expect("start");
    assert!(
        store
            .fail("a", 1, "t2", "{\"code\":\"bad\"}")
            .expect("fail")
    );
    let a = store.get("a").expect("get").expect("job");
    assert_eq!(a.state, JobState::Failed);
    assert_eq!(a.error.as_deref(), Some("{\"code\":\"bad\"}"));
    assert_eq!(a.finished_at.as_deref(), Some("t2"));
    assert_eq!(store.summary("a").expect("summary"), None);
}

fn delete_removes_finished_jobs_with_their_results_only(store: &dyn JobStore) {
    for id in ["done", "queued"] {
        inserted(store, &new_job(id, None));
    }
    store.start("done", &lease(), "t").expect("start");
    store
        .succeed("done", 1, "t", &samples(vec![vec![1.0]; 150], 1))
        .expect("succeed");
    store
        .put_artifact("done", "fig.svg", b"<svg/>")
        .expect("put");
    assert!(
        !store.delete("queued").expect("delete"),
        "a queued job is not deleted"
    );
    assert!(store.delete("done").expect("delete"));
    assert!(!store.delete("done").expect("delete"), "twice is a no-op");
    assert!(store.get("done").expect("get").is_none());
    assert!(store.rows("done", 0, 1000).expect("rows").is_empty());
    assert_eq!(store.artifact("done", "fig.svg").expect("artifact"), None);
    // A new job of the same id starts empty: nothing of the deleted one is left behind.
    inserted(store, &new_job("done", None));
    assert!(store.rows("done", 0, 1000).expect("rows").is_empty());
    assert_eq!(store.artifact("done", "fig.svg").expect("artifact"), None);
    assert_eq!(state(store, "queued"), JobState::Queued);
}

fn an_unknown_job_has_nothing(store: &dyn JobStore) {
    assert!(store.get("x").expect("get").is_none());
    assert!(store.start("x", &lease(), "t").expect("start").is_none());
    assert_eq!(store.summary("x").expect("summary"), None);
    assert_eq!(store.columns("x").expect("columns"), None);
    assert!(store.rows("x", 0, 10).expect("rows").is_empty());
    assert_eq!(store.artifact("x", "a").expect("artifact"), None);
    store
        .put_artifact("x", "a", b"1")
        .expect("an artifact of no job is dropped");
    assert_eq!(store.artifact("x", "a").expect("artifact"), None);
    assert_eq!(store.recover(&lease()).expect("recover"), 0);
    assert!(
        store
            .claim(&lease(), "t", CHUNK_RUNS)
            .expect("claim")
            .is_none()
    );
    assert!(!store.renew("x", 1, &lease(), 1).expect("renew"));
    assert_eq!(
        store
            .append_event("x", true, &mut |id| id.to_string())
            .expect("append"),
        None,
        "no event for no job"
    );
    assert!(store.events_after("x", 0, 10).expect("events").is_empty());
    assert_eq!(store.event_log_end("x").expect("end"), (0, false));
    assert!(
        store
            .count_by_state()
            .expect("counts")
            .iter()
            .all(|(_, n)| *n == 0)
    );
}

/// The `(id, text, is_final)` of the job's events after `after`.
fn events(store: &dyn JobStore, id: &str, after: u64, limit: u32) -> Vec<(u64, String, bool)> {
    store
        .events_after(id, after, limit)
        .expect("events")
        .into_iter()
        .map(|e| (e.id, e.text, e.is_final))
        .collect()
}

fn events_are_numbered_per_job_and_read_back_after_an_id(store: &dyn JobStore) {
    for id in ["a", "b"] {
        inserted(store, &new_job(id, None));
    }
    assert_eq!(store.event_log_end("a").expect("end"), (0, false), "empty");
    let text = |job: &'static str| move |id: u64| format!("{{\"{job}\":{id}}}");
    for want in 1..=3 {
        assert_eq!(
            store
                .append_event("a", false, &mut text("a"))
                .expect("append"),
            Some(want)
        );
    }
    assert_eq!(
        store
            .append_event("b", false, &mut text("b"))
            .expect("append"),
        Some(1),
        "each job's log is numbered from 1"
    );
    assert_eq!(
        store
            .append_event("a", true, &mut text("a"))
            .expect("append"),
        Some(4)
    );
    assert_eq!(
        events(store, "a", 1, 10),
        [
            (2, "{\"a\":2}".to_owned(), false),
            (3, "{\"a\":3}".to_owned(), false),
            (4, "{\"a\":4}".to_owned(), true)
        ]
    );
    assert_eq!(events(store, "a", 0, 2).len(), 2, "a page");
    assert_eq!(events(store, "a", 0, 2)[1].0, 2);
    assert!(events(store, "a", 4, 10).is_empty());
    assert_eq!(store.event_log_end("a").expect("end"), (4, true));
    assert_eq!(store.event_log_end("b").expect("end"), (1, false));
    assert_eq!(
        events(store, "b", 0, 10),
        [(1, "{\"b\":1}".to_owned(), false)]
    );
}

fn events_appended_at_once_get_distinct_ids_in_order(store: &dyn JobStore) {
    inserted(store, &new_job("a", None));
    let (threads, each) = (8_u64, 10_u64);
    let ids: Vec<u64> = std::thread::scope(|s| {
        let barrier = Arc::new(std::sync::Barrier::new(8));
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let barrier = Arc::clone(&barrier);
                s.spawn(move || {
                    barrier.wait();
                    (0..each)
                        .map(|k| {
                            store
                                .append_event("a", false, &mut |id| format!("{t}.{k}@{id}"))
                                .expect("append")
                                .expect("the job")
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("thread"))
            .collect()
    });
    let distinct: BTreeSet<u64> = ids.iter().copied().collect();
    assert_eq!(
        distinct,
        (1..=threads * each).collect::<BTreeSet<_>>(),
        "every append got its own id, with no gap"
    );
    let logged = events(store, "a", 0, 1000);
    assert_eq!(
        logged.iter().map(|e| e.0).collect::<Vec<_>>(),
        (1..=threads * each).collect::<Vec<_>>()
    );
    for (id, text, _) in &logged {
        assert!(
            text.ends_with(&format!("@{id}")),
            "event {id}'s text was made from its id: {text}"
        );
    }
}

fn deleting_a_job_deletes_its_event_log(store: &dyn JobStore) {
    inserted(store, &new_job("a", None));
    store
        .append_event("a", false, &mut |id| id.to_string())
        .expect("append");
    assert!(store.cancel("a", "t").expect("cancel"));
    store
        .append_event("a", true, &mut |id| id.to_string())
        .expect("append");
    assert!(store.delete("a").expect("delete"));
    // A new job of the same id starts a log of its own, from 1.
    inserted(store, &new_job("a", None));
    assert_eq!(store.event_log_end("a").expect("end"), (0, false));
    assert!(events(store, "a", 0, 10).is_empty());
    assert_eq!(
        store
            .append_event("a", false, &mut |id| id.to_string())
            .expect("append"),
        Some(1)
    );
}

fn a_stale_worker_cannot_store_over_a_restarted_or_canceled_job(store: &dyn JobStore) {
    for id in ["a", "b"] {
        inserted(store, &new_job(id, None));
    }
    let first = store
        .start("a", &lease_of("stalled", 1), "t1")
        .expect("start")
        .expect("queued");
    // The stalled replica's lease ends: another claims the job again, a newer fencing token.
    std::thread::sleep(Duration::from_millis(20));
    let again = store
        .claim(&lease(), "t2", CHUNK_RUNS)
        .expect("claim")
        .expect("the job whose lease ended");
    assert_eq!(
        again,
        Claim {
            id: "a".into(),
            fence: first + 1,
            expired: true,
            started: false,
            chunk: None,
        },
        "the oldest claimable job, its token one more, counted as a lease expiry"
    );
    let second = again.fence;
    assert!(
        !store
            .renew("a", first, &lease_of("stalled", 1), 5)
            .expect("renew"),
        "the stalled replica's heartbeat is refused: it stops"
    );
    let results = samples(vec![vec![1.0, 2.0]; 3], 2);
    assert!(
        !store.succeed("a", first, "t3", &results).expect("succeed"),
        "the stale worker's results are refused"
    );
    assert!(!store.fail("a", first, "t3", "{}").expect("fail"));
    assert!(!store.requeue("a", first).expect("requeue"));
    let a = store.get("a").expect("get").expect("job");
    assert_eq!(
        (a.state, a.started_at.as_deref()),
        (JobState::Running, Some("t2"))
    );
    assert!(
        store.rows("a", 0, 10).expect("rows").is_empty(),
        "no row landed"
    );
    assert_eq!(store.summary("a").expect("summary"), None);
    assert!(store.succeed("a", second, "t4", &results).expect("succeed"));
    assert_eq!(state(store, "a"), JobState::Succeeded);
    assert_eq!(store.rows("a", 0, 10).expect("rows").len(), 3);
    // A job canceled while it ran keeps its cancel.
    let fence = store
        .start("b", &lease(), "t")
        .expect("start")
        .expect("queued");
    assert!(store.cancel("b", "t").expect("cancel"));
    assert!(!store.succeed("b", fence, "t", &results).expect("succeed"));
    assert!(!store.fail("b", fence, "t", "{}").expect("fail"));
    assert_eq!(state(store, "b"), JobState::Canceled);
    assert!(store.rows("b", 0, 10).expect("rows").is_empty());
}

fn claims_take_the_oldest_job_and_never_one_twice(store: &dyn JobStore) {
    for id in ["a", "b", "c"] {
        inserted(store, &new_job(id, None));
    }
    assert!(store.cancel("a", "t").expect("cancel"));
    let b = store
        .claim(&lease(), "t1", CHUNK_RUNS)
        .expect("claim")
        .expect("b");
    assert_eq!((b.id.as_str(), b.fence, b.expired), ("b", 1, false));
    let running = store.get("b").expect("get").expect("job");
    assert_eq!(
        (
            running.state,
            running.started_at.as_deref(),
            running.progress.0
        ),
        (JobState::Running, Some("t1"), 0)
    );
    let other = lease_of("replica-b", 60_000);
    let c = store
        .claim(&other, "t2", CHUNK_RUNS)
        .expect("claim")
        .expect("c");
    assert_eq!(c.id, "c", "a running job under a live lease is not claimed");
    assert!(
        store
            .claim(&other, "t3", CHUNK_RUNS)
            .expect("claim")
            .is_none(),
        "none left"
    );
    // Requeued at a shutdown: its lease released, another replica claims it at once.
    assert!(store.requeue("c", c.fence).expect("requeue"));
    let again = store
        .claim(&other, "t4", CHUNK_RUNS)
        .expect("claim")
        .expect("c again");
    assert_eq!(
        (again.id.as_str(), again.fence, again.expired),
        ("c", 2, false)
    );
    assert!(
        store
            .succeed("c", again.fence, "t5", &samples(Vec::new(), 1))
            .expect("succeed")
    );
    assert!(
        store
            .claim(&other, "t6", CHUNK_RUNS)
            .expect("claim")
            .is_none()
    );
}

fn claimers_at_once_get_every_job_exactly_once(store: &dyn JobStore) {
    let n = 40;
    for k in 0..n {
        inserted(store, &new_job(&format!("j{k:02}"), None));
    }
    let claimed: Vec<Claim> = std::thread::scope(|s| {
        let barrier = Arc::new(std::sync::Barrier::new(8));
        let handles: Vec<_> = (0..8)
            .map(|t| {
                let barrier = Arc::clone(&barrier);
                s.spawn(move || {
                    let lease = lease_of(&format!("replica-{t}"), 60_000);
                    barrier.wait();
                    let mut mine = Vec::new();
                    while let Some(c) = store.claim(&lease, "t", CHUNK_RUNS).expect("claim") {
                        mine.push(c);
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("thread"))
            .collect()
    });
    let ids: BTreeSet<&str> = claimed.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(claimed.len(), n, "{n} claims in all");
    assert_eq!(ids.len(), n, "each job claimed once");
    assert!(claimed.iter().all(|c| c.fence == 1 && !c.expired));
    assert_eq!(
        store
            .list(Some(JobState::Running), 0, 100)
            .expect("list")
            .len(),
        n
    );
}

fn a_renewal_keeps_the_lease_and_stores_progress_until_canceled(store: &dyn JobStore) {
    inserted(store, &new_job("a", None));
    let short = lease_of("replica-a", 300);
    let fence = store
        .start("a", &short, "t")
        .expect("start")
        .expect("queued");
    let other = lease_of("replica-b", 60_000);
    // Renewed every 100 ms for 0.6 s: its lease of 0.3 s never ends.
    for done in 1..=6 {
        std::thread::sleep(Duration::from_millis(100));
        assert!(store.renew("a", fence, &short, done).expect("renew"));
        assert!(
            store
                .claim(&other, "t", CHUNK_RUNS)
                .expect("claim")
                .is_none(),
            "a renewed lease is not claimed"
        );
    }
    let a = store.get("a").expect("get").expect("job");
    assert_eq!(a.progress, (6, 10), "the heartbeat stores the progress");
    assert!(store.cancel("a", "t").expect("cancel"));
    assert!(
        !store.renew("a", fence, &short, 7).expect("renew"),
        "a canceled job's renewal is refused: its worker stops"
    );
    assert_eq!(state(store, "a"), JobState::Canceled);
    std::thread::sleep(Duration::from_millis(400));
    assert!(
        store
            .claim(&other, "t", CHUNK_RUNS)
            .expect("claim")
            .is_none(),
        "a canceled job is never claimed, its lease ended or not"
    );
}

fn retention_deletes_jobs_finished_before_the_cutoff_only(store: &dyn JobStore) {
    const OLD: &str = "2026-01-01T00:00:00.000Z";
    const CUTOFF: &str = "2026-02-01T00:00:00.000Z";
    const NEW: &str = "2026-03-01T00:00:00.000Z";
    for id in [
        "old_ok",
        "old_failed",
        "old_canceled",
        "new_ok",
        "queued",
        "running",
    ] {
        inserted(store, &new_job(id, None));
        store
            .append_event(id, false, &mut |e| e.to_string())
            .expect("append");
    }
    let fence = store
        .start("old_ok", &lease(), OLD)
        .expect("start")
        .expect("queued");
    let results = samples(vec![vec![1.0, 2.0]; 3], 2);
    assert!(
        store
            .succeed("old_ok", fence, OLD, &results)
            .expect("succeed")
    );
    store
        .put_artifact("old_ok", "f.svg", b"<svg/>")
        .expect("artifact");
    let fence = store
        .start("old_failed", &lease(), OLD)
        .expect("start")
        .expect("queued");
    assert!(store.fail("old_failed", fence, OLD, "{}").expect("fail"));
    assert!(store.cancel("old_canceled", OLD).expect("cancel"));
    let fence = store
        .start("new_ok", &lease(), NEW)
        .expect("start")
        .expect("queued");
    assert!(
        store
            .succeed("new_ok", fence, NEW, &results)
            .expect("succeed")
    );
    // Unfinished jobs stay, however old: a running job started long ago included.
    store
        .start("running", &lease(), OLD)
        .expect("start")
        .expect("queued");

    assert_eq!(store.delete_finished_before(CUTOFF).expect("retention"), 3);
    for id in ["old_ok", "old_failed", "old_canceled"] {
        assert_eq!(store.get(id).expect("get"), None, "{id} is deleted");
        assert!(
            events(store, id, 0, 10).is_empty(),
            "{id}'s events are deleted"
        );
    }
    assert_eq!(store.summary("old_ok").expect("summary"), None);
    assert_eq!(store.artifact("old_ok", "f.svg").expect("artifact"), None);
    for (id, want) in [
        ("new_ok", JobState::Succeeded),
        ("queued", JobState::Queued),
        ("running", JobState::Running),
    ] {
        assert_eq!(state(store, id), want, "{id} stays");
        assert_eq!(events(store, id, 0, 10).len(), 1, "{id}'s events stay");
    }
    assert!(store.summary("new_ok").expect("summary").is_some());
    // Again: nothing more to delete (a second replica running it at the same time finds none).
    assert_eq!(store.delete_finished_before(CUTOFF).expect("retention"), 0);
}
