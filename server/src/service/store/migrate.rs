//! Versioned migrations of both stores, run by refinery at start-up (the SQL files in
//! `server/migrations/`, compiled in). Invariant: a store is used only once its database has
//! every migration of this binary; the migrations run under a lock, so stores opening one
//! database at once migrate it once (SQLite: an exclusive lock on a file beside the database,
//! taken by [`super::sqlite`]; PostgreSQL: a session's `pg_advisory_lock`); a database with a
//! migration newer than this binary's is refused, untouched.
//!
//! Version 1 is the schema of the hand-rolled SQLite version 4 (`schema.rs`), the last before
//! migrations: a SQLite database of the hand-rolled versions is converted to it by `schema.rs`
//! and then marked as having version 1 applied (the baseline) without running it. Version 2
//! adds `jobs.fence`, each job's fencing token (additive: a binary of version 1 ignores it).
//! Version 3 adds a running job's lease, `jobs.lease_owner` and `jobs.lease_expires_ms`
//! (additive: binaries of versions 1 and 2 ignore them). Version 4 adds `sweep_chunks`, the
//! chunks of runs of a sweep that workers claim one by one (additive: a binary of version 3
//! ignores the table).

use refinery::{Migration, Runner, Target};

use super::{StoreError, StoreResult};

/// The table where refinery records the migrations applied.
pub const HISTORY: &str = "refinery_schema_history";

/// The SQLite store's migrations, oldest first.
const SQLITE: [(&str, &str); 4] = [
    (
        "V1__jobs",
        include_str!("../../../migrations/sqlite/V1__jobs.sql"),
    ),
    (
        "V2__fence",
        include_str!("../../../migrations/sqlite/V2__fence.sql"),
    ),
    (
        "V3__leases",
        include_str!("../../../migrations/sqlite/V3__leases.sql"),
    ),
    (
        "V4__sweep_chunks",
        include_str!("../../../migrations/sqlite/V4__sweep_chunks.sql"),
    ),
];

/// The PostgreSQL store's migrations, oldest first (the same versions as SQLite's).
const POSTGRES: [(&str, &str); 4] = [
    (
        "V1__jobs",
        include_str!("../../../migrations/postgres/V1__jobs.sql"),
    ),
    (
        "V2__fence",
        include_str!("../../../migrations/postgres/V2__fence.sql"),
    ),
    (
        "V3__leases",
        include_str!("../../../migrations/postgres/V3__leases.sql"),
    ),
    (
        "V4__sweep_chunks",
        include_str!("../../../migrations/postgres/V4__sweep_chunks.sql"),
    ),
];

/// The newest migration this binary knows (both stores have the same versions, one per entry
/// of their lists).
pub const LATEST: i64 = 4;

/// The key of the PostgreSQL advisory lock held while migrating (any fixed number; this one
/// is "grasplab" in ASCII, as a big-endian `i64`).
const LOCK_KEY: i64 = 0x6772_6173_706c_6162;

/// A runner of these migrations that refuses a database whose applied migrations differ from
/// this binary's (edited after they shipped) or are missing from it.
fn runner(migrations: &[(&str, &str)]) -> StoreResult<Runner> {
    let migrations = migrations
        .iter()
        .map(|(name, sql)| Migration::unapplied(name, sql))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Runner::new(&migrations)
        .set_abort_divergent(true)
        .set_abort_missing(true))
}

/// Refuses a database whose newest applied migration is newer than [`LATEST`].
fn refuse_newer(applied: &[Migration], database: &str) -> StoreResult<()> {
    let found = applied
        .iter()
        .map(|m| i64::from(m.version()))
        .max()
        .unwrap_or(0);
    if found > LATEST {
        return Err(StoreError::MigrationTooNew {
            database: database.to_owned(),
            found,
            supported: LATEST,
        });
    }
    Ok(())
}

/// True if a SQLite database has refinery's history table.
///
/// # Errors
/// SQLite failure.
pub(super) fn sqlite_has_history(conn: &rusqlite::Connection) -> StoreResult<bool> {
    Ok(conn.query_row(
        "SELECT EXISTS (SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?1)",
        [HISTORY],
        |r| r.get(0),
    )?)
}

/// Brings a SQLite database to [`LATEST`]; with `baseline`, first marks version 1 applied
/// without running it (a database the hand-rolled versions made). Call it holding the
/// migration lock.
///
/// # Errors
/// [`StoreError::MigrationTooNew`], a migration that fails (its transaction is rolled back), or
/// SQLite's failure.
pub(super) fn sqlite(
    conn: &mut rusqlite::Connection,
    database: &str,
    baseline: bool,
) -> StoreResult<()> {
    if sqlite_has_history(conn)? {
        refuse_newer(&runner(&SQLITE)?.get_applied_migrations(conn)?, database)?;
    }
    if baseline {
        runner(&SQLITE)?
            .set_target(Target::FakeVersion(1))
            .run(conn)?;
    }
    runner(&SQLITE)?.run(conn)?;
    Ok(())
}

/// Brings a PostgreSQL database to [`LATEST`], holding the advisory lock meanwhile (a second
/// replica waits, then finds nothing to do).
///
/// # Errors
/// [`StoreError::MigrationTooNew`], a migration that fails, or PostgreSQL's failure.
pub(super) fn postgres(client: &mut postgres::Client, database: &str) -> StoreResult<()> {
    client.execute("SELECT pg_advisory_lock($1)", &[&LOCK_KEY])?;
    let migrated = (|| -> StoreResult<()> {
        let exists: bool = client
            .query_one("SELECT to_regclass($1) IS NOT NULL", &[&HISTORY])?
            .try_get(0)?;
        if exists {
            refuse_newer(
                &runner(&POSTGRES)?.get_applied_migrations(client)?,
                database,
            )?;
        }
        runner(&POSTGRES)?.run(client)?;
        Ok(())
    })();
    let unlocked = client.execute("SELECT pg_advisory_unlock($1)", &[&LOCK_KEY]);
    migrated?;
    unlocked?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_stores_have_the_same_versions_up_to_latest() {
        for list in [&SQLITE, &POSTGRES] {
            let versions: Vec<i64> = runner(list)
                .unwrap()
                .get_migrations()
                .iter()
                .map(|m| i64::from(m.version()))
                .collect();
            assert_eq!(versions, (1..=LATEST).collect::<Vec<_>>());
        }
    }
}
