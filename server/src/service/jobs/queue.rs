//! The queue's settings and the lease heartbeat. The queue itself is the store: workers claim
//! jobs from it ([`crate::service::store::JobStore::claim`]) under a lease named by this
//! replica's id, and renew the lease by heartbeat while they run, storing the job's progress
//! with it. Invariant: a worker runs a job only while its lease is its own; a renewal that fails
//! (the job was canceled, possibly on another replica, or claimed again after the lease ended)
//! stops the run at once, and its outcome is not stored (the fencing token refuses it anyway).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::service::store::{JobStore, Lease, StoreResult};

/// How this replica takes work from the shared queue.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QueueConfig {
    /// This replica's id: the owner of its leases.
    pub replica_id: String,
    /// How long a claim or a renewal holds a job.
    pub lease: Duration,
    /// How often a running job's lease is renewed (shorter than the lease).
    pub heartbeat: Duration,
    /// How often an idle worker looks for work that another replica queued (a submission to
    /// this replica wakes one at once).
    pub poll: Duration,
    /// Runs per chunk of a sweep (the unit of work that any worker claims).
    pub sweep_chunk_runs: u64,
}

impl Default for QueueConfig {
    fn default() -> Self {
        Self {
            replica_id: default_replica_id(),
            lease: Duration::from_secs(15),
            heartbeat: Duration::from_secs(5),
            poll: Duration::from_millis(250),
            sweep_chunk_runs: 25,
        }
    }
}

impl QueueConfig {
    /// The lease of this replica's claims.
    pub fn lease(&self) -> Lease {
        Lease {
            owner: self.replica_id.clone(),
            duration: self.lease,
        }
    }
}

/// The default replica id: the host's name and 8 random hex digits, so that two processes on
/// one host (or two containers of one name) never share one, and a restarted process gets a
/// new one (its previous process's leases then end by themselves).
pub fn default_replica_id() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "grasplab".to_owned());
    let suffix = super::random_id().map_or_else(
        |_| format!("{:08x}", std::process::id()),
        |id| id[..8].to_owned(),
    );
    format!("{host}-{suffix}")
}

/// A lease's renewal: a job's or a sweep chunk's, with its progress read at each beat.
pub(super) type Renewal = dyn Fn(&dyn JobStore) -> StoreResult<bool> + Send + Sync;

/// Renews a lease every `every` with `renew` (a job's or a sweep chunk's renewal, which reads
/// its progress), until the task is aborted (the run ended) or a renewal is refused: then the
/// run is told to stop (`lost`). A renewal that fails for the database's sake is logged and
/// tried again at the next beat (the lease may end meanwhile; the fencing token keeps the
/// job's outcome right).
pub(super) async fn heartbeat(
    store: Arc<dyn JobStore>,
    id: String,
    every: Duration,
    renew: Arc<Renewal>,
    lost: Arc<AtomicBool>,
) {
    let mut beat = tokio::time::interval(every);
    beat.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    beat.tick().await;
    loop {
        beat.tick().await;
        let (store, renew) = (Arc::clone(&store), Arc::clone(&renew));
        let renewed = tokio::task::spawn_blocking(move || renew(store.as_ref())).await;
        match renewed {
            Ok(Ok(true)) => {}
            Ok(Ok(false)) => {
                tracing::info!(job = %id, "lease lost (canceled or claimed again): stopping");
                lost.store(true, Ordering::Relaxed);
                return;
            }
            Ok(Err(e)) => tracing::warn!(job = %id, error = %e, "cannot renew the job's lease"),
            Err(e) => tracing::warn!(job = %id, error = %e, "the lease renewal task failed"),
        }
    }
}
