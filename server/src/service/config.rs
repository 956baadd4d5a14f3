//! The configuration of `grasplab serve`: flags with `GRASPLAB_*` environment variables and
//! defaults. Invariant: every limit is a positive number once parsed.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use crate::service::jobs::JobLimits;
use crate::service::shed::ShedLimits;
use crate::service::store::Database;

/// Options of `grasplab serve` (each also a `GRASPLAB_*` environment variable).
#[derive(Clone, Debug, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on (port 0: any free port; the URL is printed).
    #[arg(long, env = "GRASPLAB_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Folder of the embedded database (jobs and their results) unless `--database` names
    /// another.
    #[arg(long, env = "GRASPLAB_DATA_DIR", default_value = "grasplab-data")]
    pub data_dir: PathBuf,
    /// Database of the jobs: `sqlite://PATH` (a file of the embedded store) or
    /// `postgres://USER[:PASSWORD]@HOST:PORT/NAME` (a shared PostgreSQL database); default:
    /// `grasplab.sqlite3` in `--data-dir`.
    #[arg(long, env = "GRASPLAB_DATABASE_URL", hide_env_values = true)]
    pub database: Option<String>,
    /// Jobs run at once (default: the number of cores).
    #[arg(long, env = "GRASPLAB_WORKERS")]
    pub workers: Option<usize>,
    /// Bearer token required to create, cancel or delete jobs, to open live sessions and to
    /// call the equilibrium predictor (reading stays open).
    #[arg(long, env = "GRASPLAB_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// With a token: live sessions and the equilibrium predictor stay open to anyone (within
    /// their own limits); only jobs need the token.
    #[arg(long, env = "GRASPLAB_ANONYMOUS_LIVE")]
    pub anonymous_live: bool,
    /// Origins allowed by CORS, comma-separated (default: CORS off).
    #[arg(long, env = "GRASPLAB_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
    /// Folder of the playground's static files.
    #[arg(long, env = "GRASPLAB_WEB_DIR", default_value = "web")]
    pub web_dir: PathBuf,
    /// Largest request body (bytes).
    #[arg(long, env = "GRASPLAB_MAX_BODY_BYTES", default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_body_bytes: u64,
    /// Most jobs waiting for a worker.
    #[arg(long, env = "GRASPLAB_MAX_QUEUED_JOBS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_queued_jobs: u64,
    /// Longest simulated duration of a run (s).
    #[arg(long, env = "GRASPLAB_MAX_DURATION_SECS", default_value_t = 600.0)]
    pub max_duration_secs: f64,
    /// Most samples one run may record.
    #[arg(long, env = "GRASPLAB_MAX_SAMPLES", default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_samples: u64,
    /// Most runs in one sweep.
    #[arg(long, env = "GRASPLAB_MAX_SWEEP_RUNS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_sweep_runs: u64,
    /// Most live WebSocket sessions at once.
    #[arg(long, env = "GRASPLAB_MAX_LIVE_SESSIONS", default_value_t = 256, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_live_sessions: u64,
    /// Most `POST /api/v1/equilibrium` requests at once; more are refused with 503 and
    /// `Retry-After`.
    #[arg(long, env = "GRASPLAB_MAX_EQUILIBRIUM_REQUESTS", default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_equilibrium_requests: u64,
    /// Most figure, plot and `recording.rrd` requests at once; more are refused with 503 and
    /// `Retry-After`.
    #[arg(long, env = "GRASPLAB_MAX_RENDER_REQUESTS", default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_render_requests: u64,
    /// Most live sessions being opened at once (the upgrade); more are refused with 503 and
    /// `Retry-After`.
    #[arg(long, env = "GRASPLAB_MAX_LIVE_OPENING", default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_live_opening: u64,
    /// Largest WebSocket message from a client (bytes).
    #[arg(long, env = "GRASPLAB_MAX_WS_MESSAGE_BYTES", default_value_t = 256 << 10, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_ws_message_bytes: u64,
    /// Time limit of a request until its response starts (s).
    #[arg(long, env = "GRASPLAB_REQUEST_TIMEOUT_SECS", default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..))]
    pub request_timeout_secs: u64,
    /// On SIGTERM / Ctrl-C, how long running jobs may take to finish before they are put back
    /// in the queue (s).
    #[arg(long, env = "GRASPLAB_SHUTDOWN_GRACE_SECS", default_value_t = 10)]
    pub shutdown_grace_secs: u64,
    /// Delete jobs finished more than this many days ago, with their results, artifacts and
    /// events (checked at start-up and every hour; default: keep every job until deleted).
    #[arg(long, env = "GRASPLAB_RETENTION_DAYS", value_parser = clap::value_parser!(u64).range(1..=36_500))]
    pub retention_days: Option<u64>,
    /// This replica's name: the `replica` label of its `/metrics` (default: the host name
    /// and a short random suffix, new at each start). 1–64 letters, digits, `.`, `_`, `-`.
    #[arg(long, env = "GRASPLAB_REPLICA_ID")]
    pub replica_id: Option<String>,
    /// Log as JSON lines instead of text.
    #[arg(long, env = "GRASPLAB_LOG_JSON")]
    pub log_json: bool,
}

/// The error of a configuration value out of range.
#[derive(Debug, thiserror::Error)]
#[error("--{flag}: {reason}")]
pub struct ConfigError {
    /// The flag.
    pub flag: &'static str,
    /// What it must be.
    pub reason: String,
}

/// A character a replica id may have.
fn replica_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-')
}

fn usize_of(v: u64) -> usize {
    usize::try_from(v).unwrap_or(usize::MAX)
}

impl ServeConfig {
    /// Workers: the flag, or the number of cores.
    pub fn workers(&self) -> usize {
        self.workers.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(2, std::num::NonZero::get)
        })
    }

    /// The job limits.
    ///
    /// # Errors
    /// A duration that is not a positive finite number, or zero workers.
    pub fn job_limits(&self) -> Result<JobLimits, ConfigError> {
        if !(self.max_duration_secs.is_finite() && self.max_duration_secs > 0.0) {
            return Err(ConfigError {
                flag: "max-duration-secs",
                reason: format!("must be a positive number, got {}", self.max_duration_secs),
            });
        }
        if self.workers == Some(0) {
            return Err(ConfigError {
                flag: "workers",
                reason: "must be at least 1".into(),
            });
        }
        Ok(JobLimits {
            max_queued: usize_of(self.max_queued_jobs),
            max_duration_secs: self.max_duration_secs,
            max_samples: self.max_samples,
            max_sweep_runs: usize_of(self.max_sweep_runs),
        })
    }

    /// The database of the jobs: `--database`, or the SQLite file in `--data-dir`.
    ///
    /// # Errors
    /// A URL of no store this binary has (the message shows it without its password).
    pub fn database(&self) -> Result<Database, ConfigError> {
        match &self.database {
            None => Ok(Database::in_data_dir(&self.data_dir)),
            Some(url) => Database::parse(url).map_err(|e| ConfigError {
                flag: "database",
                reason: e.to_string(),
            }),
        }
    }

    /// The replica id: `--replica-id`, or `<host name>-<4 random hex digits>`.
    ///
    /// # Errors
    /// An id that is empty, longer than 64 characters or has other characters than letters,
    /// digits, `.`, `_` and `-`.
    pub fn replica_id(&self) -> Result<String, ConfigError> {
        let Some(id) = &self.replica_id else {
            let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
                .ok()
                .or_else(|| std::env::var("HOSTNAME").ok())
                .map(|h| h.trim().to_owned())
                .filter(|h| !h.is_empty() && h.len() <= 59 && h.chars().all(replica_char))
                .unwrap_or_else(|| "grasplab".to_owned());
            let mut suffix = [0u8; 2];
            getrandom::fill(&mut suffix).map_err(|e| ConfigError {
                flag: "replica-id",
                reason: format!("no random suffix for the default: {e}"),
            })?;
            return Ok(format!("{host}-{:02x}{:02x}", suffix[0], suffix[1]));
        };
        if id.is_empty() || id.len() > 64 || !id.chars().all(replica_char) {
            return Err(ConfigError {
                flag: "replica-id",
                reason: format!("must be 1 to 64 letters, digits, '.', '_' or '-', got {id:?}"),
            });
        }
        Ok(id.clone())
    }

    /// The request timeout.
    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs(self.request_timeout_secs)
    }

    /// The largest body, in bytes.
    pub fn max_body_bytes(&self) -> usize {
        usize_of(self.max_body_bytes)
    }

    /// Most live sessions.
    pub fn max_live_sessions(&self) -> usize {
        usize_of(self.max_live_sessions)
    }

    /// The bounds of the costly requests.
    pub fn shed_limits(&self) -> ShedLimits {
        ShedLimits {
            equilibrium: usize_of(self.max_equilibrium_requests),
            renders: usize_of(self.max_render_requests),
            live_opening: usize_of(self.max_live_opening),
        }
    }

    /// Largest WebSocket message.
    pub fn max_ws_message_bytes(&self) -> usize {
        usize_of(self.max_ws_message_bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Serve {
        #[command(flatten)]
        config: ServeConfig,
    }

    fn config(args: &[&str]) -> ServeConfig {
        Serve::try_parse_from(std::iter::once("serve").chain(args.iter().copied()))
            .unwrap()
            .config
    }

    #[test]
    fn the_replica_id_is_given_or_the_host_name_with_a_random_suffix() {
        assert_eq!(
            config(&["--replica-id", "web-2.eu_1"])
                .replica_id()
                .unwrap(),
            "web-2.eu_1"
        );
        let (a, b) = (
            config(&[]).replica_id().unwrap(),
            config(&[]).replica_id().unwrap(),
        );
        for id in [&a, &b] {
            let (host, suffix) = id.rsplit_once('-').unwrap();
            assert!(!host.is_empty(), "{id}");
            assert!(
                suffix.len() == 4 && suffix.chars().all(|c| c.is_ascii_hexdigit()),
                "{id}"
            );
        }
        for bad in ["", "a b", "x\"y", &"r".repeat(65)] {
            let e = config(&["--replica-id", bad])
                .replica_id()
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("--replica-id: must be 1 to 64 letters"),
                "{bad:?}: {e}"
            );
        }
    }
}
