//! The SQLite store's hand-rolled schema versions from before versioned migrations (`PRAGMA
//! user_version`), and the conversion of such a database when it is opened. Invariant: a
//! database of these versions is brought to the last of them ([`VERSION`], which is migration 1
//! of `migrate.rs`); a conversion happens in one transaction (a failure leaves the database as
//! it was), and a database newer than this binary is refused, untouched.
//!
//! Versions: 1 is the store of the binaries before typed results (they left `user_version` at 0;
//! results as CSV text, one line per row in `rows`, the CSV header in `jobs.header`). 2 stores
//! results as typed data: the column keys once per job (`jobs.columns`, a JSON array), a run's
//! samples as little-endian `f64` in chunks of [`CHUNK_ROWS`] rows (`samples`), a sweep's points
//! one row each (`sweep_rows`). 3 adds `sweep_rows.parameters_json`, the parameters of a row
//! whose swept values are not all numbers (NULL otherwise): additive, so a version-2 binary's
//! rows read as they are. 4 adds `job_events`, each job's log of state changes and progress
//! (additive: older databases gain the empty table; their jobs' logs start when they are next
//! followed, `jobs/events.rs`).

use rusqlite::{Connection, OptionalExtension, TransactionBehavior};
use sim_core::columns::{Renamed, current_sample_key, current_sweep_key};

use super::migrate::sqlite_has_history;
use super::sqlite::insert_rows;
#[cfg(test)]
use super::table::Row;
use super::table::{ResultRows, SweepLayout, SweepRecord};
use super::{JobKind, StoreError, StoreResult};
use crate::outputs::csv::{cells as csv_cells, json_number};

/// The schema this binary writes and reads.
pub const VERSION: i64 = 4;

/// Rows of a run's samples per stored chunk (a range of rows reads a few chunks). Part of
/// schema version 2: another value needs another version.
pub const CHUNK_ROWS: usize = 100;

/// The result tables of version 2. `samples.vals`: `n_rows` rows of little-endian `f64`, one
/// per column, row after row; chunk `k` holds rows `k * CHUNK_ROWS ..`. `sweep_rows`: the
/// parameters and final values as little-endian `f64`, `stop_time_s` as one (or NULL);
/// `parameters_json` (version 3) the parameters as a JSON array when one is not a number.
const RESULTS: &str = "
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
";

/// The event log of version 4: per job, its events numbered from 1 (`id`), the JSON text sent
/// to a client that resumes (`message`), and whether it is the job's final state (`is_final`).
const EVENTS: &str = "
CREATE TABLE job_events (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    id INTEGER NOT NULL,
    is_final INTEGER NOT NULL,
    message TEXT NOT NULL,
    PRIMARY KEY (job_seq, id)
) WITHOUT ROWID;
";

/// Old column key → current key, with the factor that converts its old values (sim-core's
/// list of renamed keys: a run's samples kept their units; a sweep's angles were degrees and are
/// now radians). Every column key of a converted database passes through here once, when its
/// results are converted to typed data.
pub fn current_key(kind: JobKind, old: &str) -> Renamed {
    match kind {
        JobKind::Run => current_sample_key(old),
        JobKind::Sweep => current_sweep_key(old),
    }
}

/// The schema version of a database: its `user_version`, except that version 1 left it at 0,
/// so 0 with a `jobs` table is version 1 (and 0 without one is an empty database).
fn version_of(conn: &Connection) -> StoreResult<i64> {
    let version: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0))?;
    if version != 0 {
        return Ok(version);
    }
    let has_jobs = conn
        .query_row(
            "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'jobs'",
            [],
            |_| Ok(()),
        )
        .optional()?
        .is_some();
    Ok(i64::from(has_jobs))
}

/// Brings a database of the hand-rolled versions (before migrations, `migrate.rs`) to the last
/// of them, [`VERSION`]: converts an older one or refuses a newer one, in one transaction that
/// holds the write lock from the start. Returns true for a database of the hand-rolled versions
/// (its migration 1 is then to be marked applied: the baseline); false for an empty database
/// or one that migrations manage. Opening again is a no-op.
///
/// # Errors
/// [`StoreError::TooNew`] for a newer database, [`StoreError::Convert`] for results that do not
/// read as their version's, or SQLite's failure; the database is then unchanged.
pub(super) fn upgrade(conn: &mut Connection, database: &str) -> StoreResult<bool> {
    if sqlite_has_history(conn)? {
        return Ok(false);
    }
    let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
    match version_of(&tx)? {
        0 => return Ok(false),
        VERSION => return Ok(true),
        1 => convert_v1(&tx)?,
        2 => tx.execute_batch("ALTER TABLE sweep_rows ADD COLUMN parameters_json TEXT;")?,
        3 => {}
        found => {
            return Err(StoreError::TooNew {
                database: database.to_owned(),
                found,
                supported: VERSION,
            });
        }
    }
    tx.execute_batch(EVENTS)?;
    tx.pragma_update(None, "user_version", VERSION)?;
    tx.commit()?;
    Ok(true)
}

/// Version 1 → 2: each succeeded job's CSV header and lines are read once into typed rows.
fn convert_v1(tx: &Connection) -> StoreResult<()> {
    tx.execute_batch("ALTER TABLE jobs ADD COLUMN columns TEXT;")?;
    tx.execute_batch(RESULTS)?;
    let jobs: Vec<(i64, String, String, String)> = {
        let mut stmt =
            tx.prepare("SELECT seq, id, kind, header FROM jobs WHERE header IS NOT NULL")?;
        stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))?
            .collect::<Result<_, _>>()?
    };
    for (seq, id, kind, header) in jobs {
        let failed = |reason: String| StoreError::Convert {
            id: id.clone(),
            to: VERSION,
            reason,
        };
        let kind = JobKind::from_key(&kind).ok_or_else(|| failed(format!("kind {kind:?}")))?;
        let old_keys = csv_cells(&header);
        let layout = match kind {
            JobKind::Run => OldLayout::Samples(old_keys.len()),
            JobKind::Sweep => OldLayout::Sweep(SweepLayout::of(&old_keys).map_err(failed)?),
        };
        let renamed: Vec<Renamed> = old_keys.iter().map(|k| current_key(kind, k)).collect();
        let factors: Vec<f64> = match layout {
            OldLayout::Samples(_) => Vec::new(),
            OldLayout::Sweep(l) => SweepLayout::value_keys(&renamed, l.parameters)
                .iter()
                .map(|r| r.factor)
                .collect(),
        };
        convert_rows(tx, seq, &id, layout, &factors)?;
        if kind == JobKind::Sweep {
            convert_sweep_summary(tx, seq, &id)?;
        }
        let keys: Vec<String> = renamed.into_iter().map(|r| r.key).collect();
        tx.execute(
            "UPDATE jobs SET columns = ?2 WHERE seq = ?1",
            rusqlite::params![seq, serde_json::Value::from(keys).to_string()],
        )?;
    }
    tx.execute_batch("DROP TABLE rows; ALTER TABLE jobs DROP COLUMN header;")?;
    Ok(())
}

/// How a job's lines of version 1 read: a run's samples (of this many columns) or a sweep's.
#[derive(Clone, Copy)]
enum OldLayout {
    Samples(usize),
    Sweep(SweepLayout),
}

impl OldLayout {
    /// Typed rows of lines; `first` is the index of the first line (for the error).
    fn parse(self, lines: &[(i64, String)], first: u64) -> Result<ResultRows, String> {
        let at = |k: usize| move |e: String| format!("row {}: {e}", first + k as u64);
        let lines = lines.iter().enumerate();
        Ok(match self {
            Self::Samples(width) => ResultRows::Samples(
                lines
                    .map(|(k, (_, line))| sample_of(line, width).map_err(at(k)))
                    .collect::<Result<_, _>>()?,
            ),
            Self::Sweep(layout) => ResultRows::Sweep(
                lines
                    .map(|(k, (_, line))| sweep_of(line, layout).map_err(at(k)))
                    .collect::<Result<_, _>>()?,
            ),
        })
    }
}

/// A sweep's summary of version 1: its `runs` rows get the current keys and values, as its
/// result rows do.
fn convert_sweep_summary(tx: &Connection, seq: i64, id: &str) -> StoreResult<()> {
    let text: Option<String> =
        tx.query_row("SELECT summary FROM jobs WHERE seq = ?1", [seq], |r| {
            r.get(0)
        })?;
    let Some(text) = text else {
        return Ok(());
    };
    let mut summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| StoreError::Convert {
            id: id.to_owned(),
            to: VERSION,
            reason: format!("its summary is not JSON: {e}"),
        })?;
    if let Some(runs) = summary
        .get_mut("runs")
        .and_then(serde_json::Value::as_array_mut)
    {
        for run in runs.iter_mut() {
            let Some(old) = run.as_object() else { continue };
            let mut new = serde_json::Map::new();
            for (k, v) in old {
                let r = current_key(JobKind::Sweep, k);
                let v = match v.as_f64() {
                    Some(x) if r.factor != 1.0 => json_number(x * r.factor),
                    _ => v.clone(),
                };
                new.insert(r.key, v);
            }
            *run = serde_json::Value::Object(new);
        }
    }
    tx.execute(
        "UPDATE jobs SET summary = ?2 WHERE seq = ?1",
        rusqlite::params![seq, summary.to_string()],
    )?;
    Ok(())
}

/// Converts one job's lines, a chunk at a time (memory stays bounded by a chunk); a sweep's
/// final values are multiplied by `factors` (old units → SI).
fn convert_rows(
    tx: &Connection,
    seq: i64,
    id: &str,
    layout: OldLayout,
    factors: &[f64],
) -> StoreResult<()> {
    let mut read = tx.prepare(
        "SELECT idx, line FROM rows WHERE job_seq = ?1 AND idx > ?2 ORDER BY idx LIMIT ?3",
    )?;
    let (mut after, mut done) = (-1_i64, 0_u64);
    loop {
        let lines: Vec<(i64, String)> = read
            .query_map(rusqlite::params![seq, after, CHUNK_ROWS], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })?
            .collect::<Result<_, _>>()?;
        let Some(&(last, _)) = lines.last() else {
            return Ok(());
        };
        let mut rows = layout
            .parse(&lines, done)
            .map_err(|reason| StoreError::Convert {
                id: id.to_owned(),
                to: VERSION,
                reason,
            })?;
        if let ResultRows::Sweep(points) = &mut rows {
            for p in points {
                for (v, f) in p.values.iter_mut().zip(factors) {
                    *v *= f;
                }
            }
        }
        insert_rows(tx, seq, done, &rows)?;
        done += lines.len() as u64;
        after = last;
    }
}

/// A number cell of version 1: the shortest decimal of an `f64`, or empty for NaN and
/// infinities (which it did not tell apart: they become NaN).
fn number_of(cell: &str) -> Result<f64, String> {
    if cell.is_empty() {
        Ok(f64::NAN)
    } else {
        cell.parse()
            .map_err(|_| format!("{cell:?} is not a number"))
    }
}

/// A run's sample line of version 1.
fn sample_of(line: &str, width: usize) -> Result<Vec<f64>, String> {
    let cells = csv_cells(line);
    if cells.len() != width {
        return Err(format!("{} cells for {width} columns", cells.len()));
    }
    cells.iter().map(|c| number_of(c)).collect()
}

/// A sweep's line of version 1: `index, <parameters>, status, stop_time_s, warnings, error,
/// <values>` (the error quoted, its `"` written `'`).
fn sweep_of(line: &str, layout: SweepLayout) -> Result<SweepRecord, String> {
    let width = csv_cells(line).len();
    if width != layout.width() {
        return Err(format!("{width} cells for {} columns", layout.width()));
    }
    SweepRecord::from_csv_line(line, layout.parameters)
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use super::*;
    use crate::service::store::{JobState, JobStore, SqliteStore};

    /// The committed folder of a schema-1 store, and that binary's answers (never modified:
    /// tests open copies).
    const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/datadir-v1");
    const ANSWERS: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/datadir-v1-responses"
    );

    /// A fresh folder, removed on drop.
    struct Folder(PathBuf);

    impl Folder {
        fn new(label: &str) -> Self {
            let dir = std::env::temp_dir()
                .join(format!("grasplab-schema-{label}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }

        /// A copy of the fixture's database.
        fn with_fixture(label: &str) -> Self {
            let folder = Self::new(label);
            std::fs::copy(
                Path::new(FIXTURE).join("grasplab.sqlite3"),
                folder.0.join("grasplab.sqlite3"),
            )
            .unwrap();
            folder
        }

        fn connection(&self) -> Connection {
            Connection::open(self.0.join("grasplab.sqlite3")).unwrap()
        }
    }

    impl Drop for Folder {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn answer(name: &str) -> String {
        std::fs::read_to_string(Path::new(ANSWERS).join(name)).unwrap()
    }

    fn ids() -> serde_json::Value {
        serde_json::from_str(&answer("ids.json")).unwrap()
    }

    fn has_table(conn: &Connection, name: &str) -> bool {
        conn.query_row(
            "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?1",
            [name],
            |_| Ok(()),
        )
        .optional()
        .unwrap()
        .is_some()
    }

    /// Every succeeded fixture job answers what the schema-1 binary answered, in the current
    /// vocabulary: its column keys through `current_key`, each JSON row value for value (a
    /// sweep's angles converted from degrees to radians by the key's factor, bit for bit as the
    /// conversion multiplies), a run's CSV lines byte for byte, and its summary (a sweep's
    /// `runs` rows renamed and converted alike).
    fn assert_serves_the_saved_answers(store: &SqliteStore) {
        let ids = ids();
        for (role, kind) in [("run", JobKind::Run), ("sweep", JobKind::Sweep)] {
            let id = ids[role].as_str().unwrap();
            let csv = answer(&format!("{role}.samples.csv"));
            let mut lines = csv.lines();
            let renamed: Vec<Renamed> = lines
                .next()
                .unwrap()
                .split(',')
                .map(|k| current_key(kind, k))
                .collect();
            let header: Vec<String> = renamed.iter().map(|r| r.key.clone()).collect();
            assert_eq!(
                store.columns(id).unwrap().unwrap(),
                header,
                "{role} columns"
            );
            let rows = store.rows(id, 0, 100_000).unwrap();
            if kind == JobKind::Run {
                assert_eq!(
                    store.summary(id).unwrap().unwrap(),
                    answer(&format!("{role}.summary.json")),
                    "{role} summary"
                );
                let served: Vec<String> = rows.iter().map(Row::csv_line).collect();
                let saved: Vec<&str> = lines.collect();
                assert_eq!(served, saved, "{role} rows as CSV");
            } else {
                let summary: serde_json::Value =
                    serde_json::from_str(&store.summary(id).unwrap().unwrap()).unwrap();
                let saved: serde_json::Value =
                    serde_json::from_str(&answer(&format!("{role}.summary.json"))).unwrap();
                let (runs, saved_runs) = (
                    summary["runs"].as_array().unwrap(),
                    saved["runs"].as_array().unwrap(),
                );
                assert_eq!(runs.len(), saved_runs.len());
                for (run, old) in runs.iter().zip(saved_runs) {
                    for (k, v) in old.as_object().unwrap() {
                        let r = current_key(kind, k);
                        let want = match v.as_f64() {
                            Some(x) if r.factor != 1.0 => json_number(x * r.factor),
                            _ => v.clone(),
                        };
                        assert_eq!(run[&r.key], want, "{role} summary {k} → {}", r.key);
                    }
                }
            }
            let json: serde_json::Value =
                serde_json::from_str(&answer(&format!("{role}.samples.json"))).unwrap();
            let saved = json["rows"].as_array().unwrap();
            assert_eq!(saved.len(), rows.len());
            for (k, (row, saved)) in rows.iter().zip(saved).enumerate() {
                let row = row.json();
                let (row, saved) = (row.as_array().unwrap(), saved.as_array().unwrap());
                assert_eq!(row.len(), saved.len(), "{role} row {k}");
                for ((a, b), r) in row.iter().zip(saved).zip(&renamed) {
                    match (a.as_f64(), b.as_f64()) {
                        (Some(a), Some(b)) => {
                            assert_eq!(
                                a.to_bits(),
                                (b * r.factor).to_bits(),
                                "{role} row {k} {}",
                                r.key
                            );
                        }
                        _ => assert_eq!(a, b, "{role} row {k}"),
                    }
                }
            }
        }
    }

    #[test]
    fn a_folder_of_schema_1_is_converted_once_and_serves_what_it_served() {
        let folder = Folder::with_fixture("convert");
        {
            let old = folder.connection();
            assert_eq!(version_of(&old).unwrap(), 1);
        }
        let store = SqliteStore::open(&folder.0).unwrap();
        let ids = ids();
        let states: Vec<(String, JobState)> = store
            .list(None, 0, 100)
            .unwrap()
            .into_iter()
            .map(|j| (j.id, j.state))
            .collect();
        assert_eq!(
            states,
            [
                ("run", JobState::Succeeded),
                ("sweep", JobState::Succeeded),
                ("canceled", JobState::Canceled)
            ]
            .map(|(role, state)| (ids[role].as_str().unwrap().to_owned(), state))
        );
        assert_serves_the_saved_answers(&store);
        let canceled = ids["canceled"].as_str().unwrap();
        assert_eq!(store.columns(canceled).unwrap(), None);
        assert!(store.rows(canceled, 0, 10).unwrap().is_empty());
        drop(store);

        let conn = folder.connection();
        assert_eq!(version_of(&conn).unwrap(), VERSION);
        assert_eq!(
            migrations(&conn),
            [1, 2, 3, 4],
            "the baseline: migration 1 marked applied, then 2 to 4 run"
        );
        assert!(!has_table(&conn, "rows"), "the CSV text is gone");
        assert!(
            conn.prepare("SELECT header FROM jobs").is_err(),
            "so is the CSV header"
        );
        drop(conn);
        // Opening again changes nothing.
        let store = SqliteStore::open(&folder.0).unwrap();
        assert_serves_the_saved_answers(&store);
        assert_eq!(store.list(None, 0, 100).unwrap().len(), 3);
    }

    /// The versions in refinery's history, oldest first.
    fn migrations(conn: &Connection) -> Vec<i64> {
        conn.prepare(&format!(
            "SELECT version FROM {} ORDER BY version",
            super::super::migrate::HISTORY
        ))
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
    }

    #[test]
    fn a_database_of_the_last_hand_rolled_version_gets_the_baseline_and_keeps_its_jobs() {
        let folder = Folder::with_fixture("baseline");
        drop(SqliteStore::open(&folder.0).unwrap());
        {
            // What the last binary before migrations left: version 4, no history, no fence.
            let conn = folder.connection();
            conn.execute_batch(&format!(
                "DROP TABLE sweep_chunks; ALTER TABLE jobs DROP COLUMN fence; ALTER TABLE jobs DROP COLUMN lease_owner; \
                 ALTER TABLE jobs DROP COLUMN lease_expires_ms; DROP TABLE {};",
                super::super::migrate::HISTORY
            ))
            .unwrap();
            assert_eq!(version_of(&conn).unwrap(), VERSION);
        }
        let store = SqliteStore::open(&folder.0).unwrap();
        assert_serves_the_saved_answers(&store);
        assert_eq!(store.list(None, 0, 100).unwrap().len(), 3);
        drop(store);
        let conn = folder.connection();
        assert_eq!(migrations(&conn), [1, 2, 3, 4]);
        assert_eq!(
            version_of(&conn).unwrap(),
            VERSION,
            "old binaries still open it"
        );
    }

    #[test]
    fn a_version_3_database_gains_the_event_log_and_keeps_its_jobs() {
        let folder = Folder::with_fixture("v3");
        drop(SqliteStore::open(&folder.0).unwrap());
        {
            // What a version-3 binary left: no `job_events`, and no migrations' history.
            let conn = folder.connection();
            conn.execute_batch(&format!(
                "DROP TABLE job_events; PRAGMA user_version = 3; DROP TABLE sweep_chunks; ALTER TABLE jobs DROP COLUMN fence; ALTER TABLE jobs DROP COLUMN lease_owner; \
                 ALTER TABLE jobs DROP COLUMN lease_expires_ms; \
                 DROP TABLE {};",
                super::super::migrate::HISTORY
            ))
            .unwrap();
        }
        let store = SqliteStore::open(&folder.0).unwrap();
        assert_serves_the_saved_answers(&store);
        let conn = folder.connection();
        assert_eq!(version_of(&conn).unwrap(), VERSION);
        assert!(has_table(&conn, "job_events"));
        let run = ids()["run"].as_str().unwrap().to_owned();
        assert_eq!(
            store.event_log_end(&run).unwrap(),
            (0, false),
            "an empty log"
        );
    }

    #[test]
    fn a_version_2_database_gains_the_json_parameters_and_keeps_its_rows() {
        let folder = Folder::with_fixture("v2");
        drop(SqliteStore::open(&folder.0).unwrap());
        {
            // What a version-2 binary left: no `parameters_json`, and no migrations' history.
            let conn = folder.connection();
            conn.execute_batch(&format!(
                "ALTER TABLE sweep_rows DROP COLUMN parameters_json; DROP TABLE job_events; \
                 PRAGMA user_version = 2; DROP TABLE sweep_chunks; ALTER TABLE jobs DROP COLUMN fence; ALTER TABLE jobs DROP COLUMN lease_owner; \
                 ALTER TABLE jobs DROP COLUMN lease_expires_ms; DROP TABLE {};",
                super::super::migrate::HISTORY
            ))
            .unwrap();
        }
        let store = SqliteStore::open(&folder.0).unwrap();
        assert_serves_the_saved_answers(&store);
        let conn = folder.connection();
        let version: i64 = conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .unwrap();
        assert_eq!(version, VERSION);
        assert!(
            conn.prepare("SELECT parameters_json FROM sweep_rows")
                .is_ok()
        );
        assert_eq!(migrations(&conn), [1, 2, 3, 4], "then the baseline");
    }

    #[test]
    fn a_database_newer_than_the_binary_is_refused_untouched() {
        let folder = Folder::new("newer");
        {
            let conn = folder.connection();
            conn.execute_batch(&format!(
                "CREATE TABLE jobs (x); PRAGMA user_version = {};",
                VERSION + 1
            ))
            .unwrap();
        }
        let Err(e) = SqliteStore::open(&folder.0) else {
            panic!("a newer database opened")
        };
        assert!(
            matches!(
                e,
                StoreError::TooNew {
                    found,
                    supported: VERSION,
                    ..
                } if found == VERSION + 1
            ),
            "{e:?}"
        );
        let message = e.to_string();
        assert!(
            message.contains(&format!("schema version {}", VERSION + 1))
                && message.contains(&format!("versions up to {VERSION}")),
            "{message}"
        );
        assert!(message.contains("grasplab.sqlite3"), "{message}");
        let conn = folder.connection();
        assert_eq!(version_of(&conn).unwrap(), VERSION + 1);
        assert!(!has_table(&conn, "samples"));
    }

    #[test]
    fn a_conversion_that_fails_leaves_the_database_as_it_was() {
        let folder = Folder::with_fixture("broken");
        let run = ids()["run"].as_str().unwrap().to_owned();
        {
            let conn = folder.connection();
            conn.execute(
                "UPDATE rows SET line = 'not,numbers' WHERE idx = 7 AND \
                 job_seq = (SELECT seq FROM jobs WHERE id = ?1)",
                [&run],
            )
            .unwrap();
        }
        let Err(e) = SqliteStore::open(&folder.0) else {
            panic!("a broken row converted")
        };
        let message = e.to_string();
        assert!(
            matches!(&e, StoreError::Convert { id, .. } if *id == run),
            "{e:?}"
        );
        assert!(message.contains("row 7"), "{message}");
        let conn = folder.connection();
        assert_eq!(version_of(&conn).unwrap(), 1);
        assert!(has_table(&conn, "rows") && !has_table(&conn, "samples"));
        assert!(conn.prepare("SELECT header FROM jobs").is_ok());
    }

    #[test]
    fn an_empty_database_gets_the_current_schema() {
        let folder = Folder::new("empty");
        drop(SqliteStore::open(&folder.0).unwrap());
        let conn = folder.connection();
        assert_eq!(version_of(&conn).unwrap(), VERSION);
        assert!(has_table(&conn, "samples") && has_table(&conn, "sweep_rows"));
        assert_eq!(
            migrations(&conn),
            [1, 2, 3, 4],
            "made by the migrations, not by the hand-rolled code"
        );
        assert!(has_table(&conn, "job_events"));
        drop(conn);
        drop(SqliteStore::open(&folder.0).unwrap());
    }

    #[test]
    fn old_csv_cells_respect_quotes() {
        assert_eq!(csv_cells("1,\"a, b\",,x"), vec!["1", "a, b", "", "x"]);
        assert_eq!(csv_cells("\"say \"\"hi\"\"\""), vec!["say \"hi\""]);
    }

    #[test]
    fn old_lines_read_as_typed_rows() {
        assert_eq!(
            sample_of("0.5,,-0.0,1e-310", 4).map(|v| v.iter().map(|x| x.to_bits()).collect()),
            Ok::<Vec<u64>, String>(
                [0.5, f64::NAN, -0.0, 1e-310]
                    .iter()
                    .map(|x| x.to_bits())
                    .collect()
            )
        );
        assert!(sample_of("0.5,x", 2).is_err());
        assert!(sample_of("0.5", 2).is_err());
        let layout = SweepLayout {
            parameters: 1,
            values: 2,
        };
        let row = sweep_of("2,90.0,error,,0,\"no, 'start'\",,", layout).unwrap();
        assert_eq!(row.index, 2);
        assert_eq!(row.parameters, vec![json_number(90.0)]);
        assert_eq!(row.status, "error");
        assert_eq!(row.stop_time_s, None);
        assert_eq!(row.error.as_deref(), Some("no, 'start'"));
        assert!(row.values.iter().all(|v| v.is_nan()));
        let row = sweep_of("0,0.0,stopped,1.25,3,,0.5,1.0", layout).unwrap();
        assert_eq!(
            (row.stop_time_s, row.warnings, row.error),
            (Some(1.25), 3, None)
        );
        assert!(sweep_of("x,0.0,stopped,1.25,3,,0.5,1.0", layout).is_err());
    }
}
