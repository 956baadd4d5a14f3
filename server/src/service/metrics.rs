//! Prometheus metrics of the service, kept in atomics and written in the text exposition format
//! (version 0.0.4). Invariant: every counter only grows; histograms are cumulative.

use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use crate::service::store::JobState;

/// Upper bounds (s) of the latency and duration histograms.
const BUCKETS_SECS: [f64; 12] = [
    0.000_5, 0.001, 0.002_5, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 5.0,
];

/// A cumulative histogram of durations.
#[derive(Default)]
struct Histogram {
    counts: [AtomicU64; BUCKETS_SECS.len()],
    count: AtomicU64,
    /// Sum in microseconds (integer, so it can be an atomic).
    sum_us: AtomicU64,
}

impl Histogram {
    fn observe(&self, d: Duration) {
        let secs = d.as_secs_f64();
        for (bound, c) in BUCKETS_SECS.iter().zip(&self.counts) {
            if secs <= *bound {
                c.fetch_add(1, Ordering::Relaxed);
            }
        }
        self.count.fetch_add(1, Ordering::Relaxed);
        let us = u64::try_from(d.as_micros()).unwrap_or(u64::MAX);
        self.sum_us.fetch_add(us, Ordering::Relaxed);
    }

    fn write(&self, out: &mut String, name: &str, labels: &str) {
        let sep = if labels.is_empty() { "" } else { "," };
        for (bound, c) in BUCKETS_SECS.iter().zip(&self.counts) {
            let _ = writeln!(
                out,
                "{name}_bucket{{{labels}{sep}le=\"{bound}\"}} {}",
                c.load(Ordering::Relaxed)
            );
        }
        let count = self.count.load(Ordering::Relaxed);
        let _ = writeln!(out, "{name}_bucket{{{labels}{sep}le=\"+Inf\"}} {count}");
        let sum = self.sum_us.load(Ordering::Relaxed) as f64 * 1e-6;
        let braces = if labels.is_empty() {
            String::new()
        } else {
            format!("{{{labels}}}")
        };
        let _ = writeln!(out, "{name}_sum{braces} {sum}");
        let _ = writeln!(out, "{name}_count{braces} {count}");
    }
}

/// The service's counters and histograms.
#[derive(Default)]
pub struct Metrics {
    submitted: AtomicU64,
    claimed: AtomicU64,
    lease_expiries: AtomicU64,
    run_durations: [Histogram; 3],
    requests: [Histogram; 5],
}

/// The final states whose run durations are recorded.
const FINISHED: [JobState; 3] = [JobState::Succeeded, JobState::Failed, JobState::Canceled];

/// What the metrics page needs from the rest of the service at scrape time.
pub struct Gauges {
    /// Jobs in the store by state.
    pub jobs_by_state: Vec<(JobState, u64)>,
    /// Jobs waiting in the store's queue, and running on this replica.
    pub queue: (usize, usize),
    /// Open live WebSocket sessions.
    pub live_sessions: usize,
    /// Live frames sent, and merged into a later frame for a slow client, since the start.
    pub live_frames: (u64, u64),
    /// Live samples that slow clients missed since the start.
    pub live_samples_missed: u64,
}

impl Metrics {
    /// Counts a submitted job.
    pub fn job_submitted(&self) {
        self.submitted.fetch_add(1, Ordering::Relaxed);
    }

    /// Counts a job this replica's workers claimed; `expired`: it was claimed because its
    /// lease had ended (a lease expiry).
    pub fn job_claimed(&self, expired: bool) {
        self.claimed.fetch_add(1, Ordering::Relaxed);
        if expired {
            self.lease_expiries.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Records how long a job ran before reaching `state`.
    pub fn job_finished(&self, state: JobState, d: Duration) {
        if let Some(i) = FINISHED.iter().position(|s| *s == state) {
            self.run_durations[i].observe(d);
        }
    }

    /// Records an HTTP request's latency by its status class (1xx … 5xx).
    pub fn request(&self, status: u16, d: Duration) {
        let class = usize::from(status / 100).clamp(1, 5) - 1;
        self.requests[class].observe(d);
    }

    /// The exposition text.
    pub fn render(&self, g: &Gauges) -> String {
        let mut out = String::new();
        out.push_str(
            "# HELP grasplab_jobs Jobs in the database by state (shared by the replicas on it: aggregate with max).\n# TYPE grasplab_jobs gauge\n",
        );
        for (state, n) in &g.jobs_by_state {
            let _ = writeln!(out, "grasplab_jobs{{state=\"{}\"}} {n}", state.key());
        }
        let _ = writeln!(
            out,
            "# HELP grasplab_jobs_queued Jobs waiting for a worker.\n# TYPE grasplab_jobs_queued gauge\ngrasplab_jobs_queued {}",
            g.queue.0
        );
        let _ = writeln!(
            out,
            "# HELP grasplab_jobs_running Jobs a worker runs now.\n# TYPE grasplab_jobs_running gauge\ngrasplab_jobs_running {}",
            g.queue.1
        );
        let _ = writeln!(
            out,
            "# HELP grasplab_jobs_submitted_total Jobs accepted since the start.\n# TYPE grasplab_jobs_submitted_total counter\ngrasplab_jobs_submitted_total {}",
            self.submitted.load(Ordering::Relaxed)
        );
        let _ = writeln!(
            out,
            "# HELP grasplab_jobs_claimed_total Jobs this replica's workers claimed since the start.\n# TYPE grasplab_jobs_claimed_total counter\ngrasplab_jobs_claimed_total {}",
            self.claimed.load(Ordering::Relaxed)
        );
        let _ = writeln!(
            out,
            "# HELP grasplab_lease_expiries_total Jobs this replica claimed because their lease had ended (their replica died or stalled).\n# TYPE grasplab_lease_expiries_total counter\ngrasplab_lease_expiries_total {}",
            self.lease_expiries.load(Ordering::Relaxed)
        );
        out.push_str("# HELP grasplab_job_run_seconds Wall time of a job's run, by final state.\n# TYPE grasplab_job_run_seconds histogram\n");
        for (state, h) in FINISHED.iter().zip(&self.run_durations) {
            h.write(
                &mut out,
                "grasplab_job_run_seconds",
                &format!("state=\"{}\"", state.key()),
            );
        }
        let _ = writeln!(
            out,
            "# HELP grasplab_live_sessions Open live WebSocket sessions.\n# TYPE grasplab_live_sessions gauge\ngrasplab_live_sessions {}",
            g.live_sessions
        );
        let _ = writeln!(
            out,
            "# HELP grasplab_live_frames_total Live frames sent, and merged into a later frame for slow clients.\n# TYPE grasplab_live_frames_total counter\ngrasplab_live_frames_total{{outcome=\"sent\"}} {}\ngrasplab_live_frames_total{{outcome=\"merged\"}} {}",
            g.live_frames.0, g.live_frames.1
        );
        let _ = writeln!(
            out,
            "# HELP grasplab_live_samples_missed_total Live samples that slow clients missed (beyond their bounded buffer).\n# TYPE grasplab_live_samples_missed_total counter\ngrasplab_live_samples_missed_total {}",
            g.live_samples_missed
        );
        out.push_str("# HELP grasplab_http_request_seconds HTTP request latency by status class.\n# TYPE grasplab_http_request_seconds histogram\n");
        for (k, h) in self.requests.iter().enumerate() {
            h.write(
                &mut out,
                "grasplab_http_request_seconds",
                &format!("status=\"{}xx\"", k + 1),
            );
        }
        out
    }
}

/// The exposition text with every sample labelled `replica="<id>"` (first among its labels),
/// so that Prometheus tells the replicas apart and aggregates them: `sum without (replica)`
/// for this replica's own counters, `max without (replica)` for what each reads from the
/// shared database (`grasplab_jobs`). The id is escaped as the format requires.
pub fn label_replica(text: &str, replica: &str) -> String {
    let escaped = replica
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n");
    let mut out = String::with_capacity(text.len() + text.len() / 4);
    for line in text.lines() {
        if line.starts_with('#') || line.is_empty() {
            out.push_str(line);
        } else if let Some((name, rest)) = line.split_once('{') {
            let _ = write!(out, "{name}{{replica=\"{escaped}\",{rest}");
        } else if let Some((name, value)) = line.split_once(' ') {
            let _ = write!(out, "{name}{{replica=\"{escaped}\"}} {value}");
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// A memory field of `/proc/self/status` (`VmRSS`, the resident set now, or `VmHWM`, its peak)
/// in KiB; `None` where there is no such file (not Linux) or field. For the load tools and
/// the memory checks of the tests.
pub fn process_memory_kib(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| {
        l.strip_prefix(field)
            .is_some_and(|rest| rest.starts_with(':'))
    })?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histograms_are_cumulative_and_the_text_has_every_family() {
        let m = Metrics::default();
        m.request(200, Duration::from_micros(700));
        m.request(404, Duration::from_millis(30));
        m.job_finished(JobState::Succeeded, Duration::from_millis(20));
        m.job_claimed(false);
        m.job_claimed(true);
        let text = m.render(&Gauges {
            jobs_by_state: vec![(JobState::Queued, 2)],
            queue: (2, 1),
            live_sessions: 3,
            live_frames: (10, 1),
            live_samples_missed: 7,
        });
        assert!(text.contains("grasplab_jobs{state=\"queued\"} 2"));
        assert!(text.contains("grasplab_live_sessions 3"));
        assert!(text.contains("grasplab_jobs_claimed_total 2"));
        assert!(text.contains("grasplab_lease_expiries_total 1"));
        assert!(text.contains("grasplab_live_frames_total{outcome=\"merged\"} 1"));
        assert!(text.contains("grasplab_live_samples_missed_total 7"));
        assert!(
            text.contains("grasplab_http_request_seconds_bucket{status=\"2xx\",le=\"0.001\"} 1")
        );
        assert!(
            text.contains("grasplab_http_request_seconds_bucket{status=\"2xx\",le=\"0.0005\"} 0")
        );
        assert!(text.contains("grasplab_http_request_seconds_count{status=\"4xx\"} 1"));
        assert!(
            text.contains("grasplab_job_run_seconds_bucket{state=\"succeeded\",le=\"0.025\"} 1")
        );
    }

    #[test]
    fn every_sample_is_labelled_with_the_replica() {
        let m = Metrics::default();
        m.request(200, Duration::from_micros(700));
        let text = m.render(&Gauges {
            jobs_by_state: vec![(JobState::Queued, 2), (JobState::Running, 1)],
            queue: (2, 1),
            live_sessions: 3,
            live_frames: (10, 1),
            live_samples_missed: 7,
        });
        let labelled = label_replica(&text, "node-1\"x");
        assert_eq!(labelled.lines().count(), text.lines().count());
        for line in labelled.lines().filter(|l| !l.starts_with('#')) {
            assert!(
                line.contains("{replica=\"node-1\\\"x\""),
                "unlabelled sample: {line}"
            );
        }
        assert!(labelled.contains("grasplab_jobs{replica=\"node-1\\\"x\",state=\"running\"} 1"));
        assert!(labelled.contains("grasplab_live_sessions{replica=\"node-1\\\"x\"} 3"));
        assert!(labelled.contains("# TYPE grasplab_jobs gauge"));
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn the_process_memory_is_read_from_proc() {
        let rss = process_memory_kib("VmRSS").expect("VmRSS");
        let peak = process_memory_kib("VmHWM").expect("VmHWM");
        assert!(rss > 0 && peak >= rss, "VmRSS {rss} KiB, VmHWM {peak} KiB");
        assert_eq!(process_memory_kib("Vm"), None, "a prefix is no field");
        assert_eq!(process_memory_kib("NoSuchField"), None);
    }
}
