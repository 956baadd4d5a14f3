//! Which database holds the jobs: `grasplab serve --database URL`. `sqlite://PATH` is the
//! embedded store's file, `postgres://…` (or `postgresql://…`) a shared PostgreSQL database;
//! without the flag, the SQLite file in the data folder. Invariant: a URL is shown (in errors
//! and logs) only without its password.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{JobStore, PostgresStore, SqliteStore, StoreError, StoreResult};

/// A database for the jobs, as `--database` names it.
#[derive(Clone, PartialEq, Eq)]
pub enum Database {
    /// The embedded SQLite store in this file.
    Sqlite(PathBuf),
    /// A PostgreSQL database, by its connection URL.
    Postgres(String),
}

impl std::fmt::Debug for Database {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.redacted())
    }
}

impl Database {
    /// The default: `grasplab.sqlite3` in the data folder.
    pub fn in_data_dir(data_dir: &Path) -> Self {
        Self::Sqlite(data_dir.join(super::SQLITE_FILE_NAME))
    }

    /// The database of a URL.
    ///
    /// # Errors
    /// [`StoreError::Url`] for a scheme other than `sqlite`, `postgres` and `postgresql`, or a
    /// `sqlite://` without a path.
    pub fn parse(url: &str) -> StoreResult<Self> {
        let bad = |reason: &str| StoreError::Url {
            url: redact(url),
            reason: reason.to_owned(),
        };
        let Some((scheme, rest)) = url.split_once("://") else {
            return Err(bad(
                "not a database URL: use sqlite://PATH or postgres://USER@HOST:PORT/NAME",
            ));
        };
        match scheme.to_ascii_lowercase().as_str() {
            "sqlite" if rest.is_empty() => Err(bad("sqlite:// needs the database file's path")),
            "sqlite" => Ok(Self::Sqlite(PathBuf::from(rest))),
            "postgres" | "postgresql" => Ok(Self::Postgres(url.to_owned())),
            _ => Err(bad(&format!(
                "unknown scheme {scheme:?}: use sqlite://PATH or postgres://USER@HOST:PORT/NAME"
            ))),
        }
    }

    /// The URL without its password (for messages and logs).
    pub fn redacted(&self) -> String {
        match self {
            Self::Sqlite(path) => format!("sqlite://{}", path.display()),
            Self::Postgres(url) => redact(url),
        }
    }

    /// Opens the store (creating or migrating its tables). Blocking.
    ///
    /// # Errors
    /// The database cannot be opened, reached or migrated.
    pub fn open(&self) -> StoreResult<Arc<dyn JobStore>> {
        Ok(match self {
            Self::Sqlite(path) => Arc::new(SqliteStore::open_file(path)?),
            Self::Postgres(url) => Arc::new(PostgresStore::connect(url)?),
        })
    }
}

/// A URL with its password replaced by `***`: the one of `user:password@` and any
/// `password=` parameter.
pub fn redact(url: &str) -> String {
    let mut out = match url.split_once("://") {
        Some((scheme, rest)) => {
            let end = rest.find(['/', '?']).unwrap_or(rest.len());
            let (authority, tail) = rest.split_at(end);
            let authority = match authority.rsplit_once('@') {
                Some((userinfo, host)) => match userinfo.split_once(':') {
                    Some((user, _)) => format!("{user}:***@{host}"),
                    None => authority.to_owned(),
                },
                None => authority.to_owned(),
            };
            format!("{scheme}://{authority}{tail}")
        }
        None => url.to_owned(),
    };
    let mut from = 0;
    while let Some(k) = out[from..].find("password=").map(|k| k + from) {
        let start = k + "password=".len();
        let end = out[start..]
            .find(['&', ' '])
            .map_or(out.len(), |e| e + start);
        out.replace_range(start..end, "***");
        from = start + 3;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_name_their_store() {
        assert_eq!(
            Database::parse("sqlite:///var/lib/g/jobs.sqlite3").unwrap(),
            Database::Sqlite(PathBuf::from("/var/lib/g/jobs.sqlite3"))
        );
        assert_eq!(
            Database::parse("sqlite://data/g.sqlite3").unwrap(),
            Database::Sqlite(PathBuf::from("data/g.sqlite3"))
        );
        for url in ["postgres://u@h:5432/db", "postgresql://u:pw@h/db"] {
            assert_eq!(
                Database::parse(url).unwrap(),
                Database::Postgres(url.into())
            );
        }
        assert_eq!(
            Database::in_data_dir(Path::new("d")),
            Database::Sqlite(PathBuf::from("d/grasplab.sqlite3"))
        );
    }

    #[test]
    fn a_bad_url_is_refused_naming_it_without_its_password() {
        for (url, says) in [
            ("mysql://root:hunter2@h/db", "unknown scheme \"mysql\""),
            ("sqlite://", "needs the database file's path"),
            ("/var/lib/g.sqlite3", "not a database URL"),
        ] {
            let e = Database::parse(url).unwrap_err().to_string();
            assert!(e.contains(says), "{url}: {e}");
            assert!(!e.contains("hunter2"), "{e}");
        }
        let e = Database::parse("mysql://root:hunter2@h/db")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mysql://root:***@h/db"), "{e}");
    }

    #[test]
    fn passwords_are_redacted() {
        assert_eq!(
            redact("postgres://u:p@ss@h:1/db?sslmode=require"),
            "postgres://u:***@h:1/db?sslmode=require"
        );
        assert_eq!(redact("postgres://u@h/db"), "postgres://u@h/db");
        assert_eq!(
            redact("postgres://h/db?user=u&password=secret&sslmode=require"),
            "postgres://h/db?user=u&password=***&sslmode=require"
        );
        assert_eq!(
            format!("{:?}", Database::Postgres("postgres://u:pw@h/db".into())),
            "postgres://u:***@h/db"
        );
    }
}
