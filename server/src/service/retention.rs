//! `--retention-days N`: a task that deletes the jobs finished more than N days ago, with their
//! results, artifacts and events, at start-up and then every hour. Without the flag nothing is
//! ever deleted but by `DELETE /api/v1/jobs/{id}`. Each pass is one `DELETE … WHERE
//! finished_at < cutoff` ([`JobStore::delete_finished_before`]), so replicas that run it at the
//! same time delete each job once; queued and running jobs are never touched.

use std::sync::Arc;
use std::time::{Duration, SystemTime};

use tokio::sync::watch;

use crate::service::store::JobStore;

/// Time between two passes.
pub const INTERVAL: Duration = Duration::from_hours(1);

/// The RFC 3339 time `days` days before `now`, as jobs' timestamps are written.
pub fn cutoff(now: SystemTime, days: u64) -> String {
    let back = Duration::from_hours(days.saturating_mul(24));
    // Not before 1970: the timestamps' form has no earlier times.
    let at = now
        .checked_sub(back)
        .filter(|t| *t >= SystemTime::UNIX_EPOCH)
        .unwrap_or(SystemTime::UNIX_EPOCH);
    humantime::format_rfc3339_millis(at).to_string()
}

/// Runs the passes until the shutdown signal.
pub fn spawn(
    store: Arc<dyn JobStore>,
    days: u64,
    mut shutdown: watch::Receiver<bool>,
) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        let mut every = tokio::time::interval(INTERVAL);
        every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tokio::select! {
                _ = every.tick() => {}
                _ = shutdown.wait_for(|s| *s) => return,
            }
            let store = Arc::clone(&store);
            let before = cutoff(SystemTime::now(), days);
            let shown = before.clone();
            match tokio::task::spawn_blocking(move || store.delete_finished_before(&before)).await {
                Ok(Ok(0)) => {}
                Ok(Ok(n)) => {
                    tracing::info!(jobs = n, before = %shown, "retention: old jobs deleted");
                }
                Ok(Err(e)) => tracing::warn!(error = %e, "retention: pass failed; next in an hour"),
                Err(e) => tracing::warn!(error = %e, "retention: pass failed; next in an hour"),
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cutoff_is_days_before_now_in_the_jobs_form() {
        let now = SystemTime::UNIX_EPOCH + Duration::from_hours(20 * 24 + 1);
        assert_eq!(cutoff(now, 7), "1970-01-14T01:00:00.000Z");
        assert_eq!(cutoff(now, 365_000), "1970-01-01T00:00:00.000Z");
    }
}
