//! Each job's event log in SQLite (`job_events`, schema version 4): its state changes and
//! progress, numbered from 1 per job, kept until the job is deleted, read back after an id by a
//! client that resumes (`GET /jobs/{id}/events?after=ID`).

use rusqlite::{Connection, OptionalExtension, params};

use super::{StoreResult, StoredEvent};

fn to_u64(v: i64) -> u64 {
    u64::try_from(v).unwrap_or(0)
}

fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

fn seq_of(conn: &Connection, job: &str) -> StoreResult<Option<i64>> {
    Ok(conn
        .query_row("SELECT seq FROM jobs WHERE id = ?1", [job], |r| r.get(0))
        .optional()?)
}

/// Appends the job's next event: its id is one more than the last one's; `message` makes the
/// text from the id. `None` for an unknown job.
pub(super) fn append(
    conn: &Connection,
    job: &str,
    is_final: bool,
    message: &mut dyn FnMut(u64) -> String,
) -> StoreResult<Option<u64>> {
    let Some(seq) = seq_of(conn, job)? else {
        return Ok(None);
    };
    let last: i64 = conn.query_row(
        "SELECT COALESCE(MAX(id), 0) FROM job_events WHERE job_seq = ?1",
        [seq],
        |r| r.get(0),
    )?;
    let id = to_u64(last) + 1;
    conn.prepare_cached(
        "INSERT INTO job_events (job_seq, id, is_final, message) VALUES (?1, ?2, ?3, ?4)",
    )?
    .execute(params![seq, to_i64(id), is_final, message(id)])?;
    Ok(Some(id))
}

/// Up to `limit` events of the job with an id above `after`, in order.
pub(super) fn after(
    conn: &Connection,
    job: &str,
    after: u64,
    limit: u32,
) -> StoreResult<Vec<StoredEvent>> {
    let mut stmt = conn.prepare_cached(
        "SELECT e.id, e.is_final, e.message FROM job_events e JOIN jobs j ON e.job_seq = j.seq \
         WHERE j.id = ?1 AND e.id > ?2 ORDER BY e.id LIMIT ?3",
    )?;
    let rows = stmt.query_map(params![job, to_i64(after), limit], |r| {
        Ok(StoredEvent {
            id: to_u64(r.get(0)?),
            is_final: r.get(1)?,
            text: r.get(2)?,
        })
    })?;
    Ok(rows.collect::<Result<_, _>>()?)
}

/// The id of the job's last event (0 for none) and whether its final state is in the log.
pub(super) fn end(conn: &Connection, job: &str) -> StoreResult<(u64, bool)> {
    let (last, any_final): (i64, bool) = conn.query_row(
        "SELECT COALESCE(MAX(e.id), 0), COALESCE(MAX(e.is_final), 0) FROM job_events e \
         JOIN jobs j ON e.job_seq = j.seq WHERE j.id = ?1",
        [job],
        |r| Ok((r.get(0)?, r.get(1)?)),
    )?;
    Ok((to_u64(last), any_final))
}

#[cfg(test)]
mod tests {
    use crate::service::store::{JobKind, JobStore, NewJob, SqliteStore};

    fn store_with(ids: &[&str]) -> SqliteStore {
        let store = SqliteStore::in_memory().unwrap();
        for id in ids {
            store
                .insert(&NewJob {
                    id: (*id).into(),
                    kind: JobKind::Run,
                    spec: "{}".into(),
                    content_hash: "h".into(),
                    idempotency_key: None,
                    total: 1,
                    created_at: "t".into(),
                })
                .unwrap();
        }
        store
    }

    #[test]
    fn events_are_numbered_per_job_and_read_back_after_an_id() {
        let store = store_with(&["a", "b"]);
        let text = |job: &'static str| move |id: u64| format!("{job}{id}");
        for _ in 0..3 {
            store.append_event("a", false, &mut text("a")).unwrap();
        }
        assert_eq!(
            store.append_event("b", false, &mut text("b")).unwrap(),
            Some(1)
        );
        assert_eq!(
            store.append_event("a", true, &mut text("a")).unwrap(),
            Some(4)
        );
        assert_eq!(store.append_event("x", true, &mut text("x")).unwrap(), None);
        let after_1: Vec<(u64, String, bool)> = store
            .events_after("a", 1, 10)
            .unwrap()
            .into_iter()
            .map(|e| (e.id, e.text, e.is_final))
            .collect();
        assert_eq!(
            after_1,
            [
                (2, "a2".to_owned(), false),
                (3, "a3".to_owned(), false),
                (4, "a4".to_owned(), true)
            ]
        );
        assert_eq!(store.events_after("a", 1, 1).unwrap().len(), 1, "a page");
        assert!(store.events_after("a", 4, 10).unwrap().is_empty());
        assert_eq!(store.event_log_end("a").unwrap(), (4, true));
        assert_eq!(store.event_log_end("b").unwrap(), (1, false));
        assert_eq!(store.event_log_end("x").unwrap(), (0, false));
    }

    #[test]
    fn deleting_a_job_deletes_its_log() {
        let store = store_with(&["a"]);
        store
            .append_event("a", false, &mut |id| id.to_string())
            .unwrap();
        store.cancel("a", "t").unwrap();
        assert!(store.delete("a").unwrap());
        let left: i64 = store
            .conn()
            .unwrap()
            .query_row("SELECT COUNT(*) FROM job_events", [], |r| r.get(0))
            .unwrap();
        assert_eq!(left, 0);
    }
}
