//! The configuration of `grasplab serve`: flags with `GRASPLAB_*` environment variables and
//! defaults. Invariant: every limit is a positive number once parsed.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use crate::service::jobs::{JobLimits, QueueConfig, default_replica_id};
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
    /// This replica's id, the owner of its workers' leases on jobs (default: the host's name
    /// and 8 random hex digits, new at each start). Give each replica its own; a stable one
    /// lets a restarted replica on PostgreSQL give back its previous process's jobs at once
    /// instead of when their leases end.
    #[arg(long, env = "GRASPLAB_REPLICA_ID")]
    pub replica_id: Option<String>,
    /// How long a worker's claim on a job lasts without a heartbeat (ms): a replica that dies
    /// has its jobs claimed again by another this long after its last heartbeat.
    #[arg(long, env = "GRASPLAB_LEASE_MS", default_value_t = 15_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub lease_ms: u64,
    /// How often a running job's lease is renewed, with its progress (ms; less than
    /// `--lease-ms`). A job canceled on another replica stops here within one heartbeat.
    #[arg(long, env = "GRASPLAB_HEARTBEAT_MS", default_value_t = 5_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub heartbeat_ms: u64,
    /// How often an idle worker looks for jobs that other replicas queued (ms; a submission
    /// here wakes one at once).
    #[arg(long, env = "GRASPLAB_POLL_MS", default_value_t = 250, value_parser = clap::value_parser!(u64).range(1..))]
    pub poll_ms: u64,
    /// Runs per chunk of a sweep: the first claim of a sweep splits it into chunks of this
    /// many runs, which any worker of any replica claims (a sweep uses several workers).
    #[arg(long, env = "GRASPLAB_SWEEP_CHUNK_RUNS", default_value_t = 25, value_parser = clap::value_parser!(u64).range(1..))]
    pub sweep_chunk_runs: u64,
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

    /// How this replica takes jobs from the queue.
    ///
    /// # Errors
    /// A heartbeat not shorter than the lease, or an empty replica id.
    pub fn queue(&self) -> Result<QueueConfig, ConfigError> {
        if self.heartbeat_ms >= self.lease_ms {
            return Err(ConfigError {
                flag: "heartbeat-ms",
                reason: format!(
                    "must be less than --lease-ms ({}), got {}",
                    self.lease_ms, self.heartbeat_ms
                ),
            });
        }
        let replica_id = match &self.replica_id {
            Some(id) if id.trim().is_empty() => {
                return Err(ConfigError {
                    flag: "replica-id",
                    reason: "must not be empty".into(),
                });
            }
            Some(id) => id.clone(),
            None => default_replica_id(),
        };
        Ok(QueueConfig {
            replica_id,
            lease: Duration::from_millis(self.lease_ms),
            heartbeat: Duration::from_millis(self.heartbeat_ms),
            poll: Duration::from_millis(self.poll_ms),
            sweep_chunk_runs: self.sweep_chunk_runs,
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
