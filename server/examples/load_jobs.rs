//! Load test of the batch jobs (loopback only, bounded): starts the service in this process,
//! submits `--jobs` short runs as fast as `--clients` HTTP clients can, waits until every one
//! has succeeded and prints submissions per second, jobs per second and the peak resident
//! memory of the process.
//!
//! `cargo run --release -p grasplab --example load_jobs -- --jobs 1000`

#![expect(
    clippy::expect_used,
    reason = "a measuring tool: it stops at the first failure"
)]

use std::time::{Duration, Instant};

use clap::Parser;
use grasplab::service::config::ServeConfig;
use grasplab::service::server::Service;

#[derive(Parser)]
struct Args {
    /// Jobs to submit.
    #[arg(long, default_value_t = 1000)]
    jobs: usize,
    /// Concurrent submitting clients.
    #[arg(long, default_value_t = 8)]
    clients: usize,
    /// Simulated seconds per job.
    #[arg(long, default_value_t = 0.5)]
    duration_secs: f64,
    #[command(flatten)]
    serve: ServeConfig,
}

fn peak_rss_mib() -> f64 {
    grasplab::service::metrics::process_memory_kib("VmHWM")
        .map_or(f64::NAN, |kib| kib as f64 / 1024.0)
}

fn main() -> anyhow::Result<()> {
    let mut args =
        Args::parse_from(std::env::args().chain(["--addr".into(), "127.0.0.1:0".into()]));
    let data = std::env::temp_dir().join(format!("grasplab-load-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&data);
    args.serve.data_dir.clone_from(&data);
    let runtime = tokio::runtime::Runtime::new()?;
    let service = runtime.block_on(Service::start(&args.serve))?;
    let base = format!("http://{}/api/v1", service.addr);

    let mut scenario: serde_json::Value = serde_json::from_str(
        &sim_core::scenario::presets::get("fig7_shaping_90")
            .expect("preset")
            .to_json_pretty(),
    )?;
    scenario["duration_secs"] = args.duration_secs.into();
    scenario["sample_interval_secs"] = 0.01.into();
    let body = serde_json::json!({ "scenario": scenario }).to_string();

    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into();
    let start = Instant::now();
    let per_client = args.jobs.div_ceil(args.clients);
    let ids: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..args.clients)
            .map(|c| {
                let (agent, body, base) = (agent.clone(), &body, &base);
                let n = per_client.min(args.jobs.saturating_sub(c * per_client));
                s.spawn(move || {
                    (0..n)
                        .map(|_| {
                            let mut r = agent
                                .post(&format!("{base}/jobs"))
                                .send(body.as_str())
                                .expect("submit");
                            assert_eq!(r.status().as_u16(), 202);
                            let job: serde_json::Value =
                                serde_json::from_str(&r.body_mut().read_to_string().expect("body"))
                                    .expect("job");
                            job["id"].as_str().expect("id").to_owned()
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("client"))
            .collect()
    });
    let submitted = start.elapsed();
    let deadline = Instant::now() + Duration::from_mins(10);
    loop {
        let mut r = agent
            .get(&format!("{base}/jobs?state=succeeded&limit=1000"))
            .call()
            .expect("list");
        let page: serde_json::Value =
            serde_json::from_str(&r.body_mut().read_to_string().expect("body"))?;
        let done = page["jobs"].as_array().map_or(0, Vec::len);
        if done >= ids.len() {
            break;
        }
        assert!(Instant::now() < deadline, "jobs did not finish in time");
        std::thread::sleep(Duration::from_millis(20));
    }
    let all = start.elapsed();
    println!(
        "{} jobs of {} s simulated time, {} clients, {} workers",
        ids.len(),
        args.duration_secs,
        args.clients,
        args.serve.workers()
    );
    println!(
        "submitted in {:.2} s ({:.0} submissions/s); all succeeded after {:.2} s ({:.0} jobs/s)",
        submitted.as_secs_f64(),
        ids.len() as f64 / submitted.as_secs_f64(),
        all.as_secs_f64(),
        ids.len() as f64 / all.as_secs_f64()
    );
    println!(
        "peak resident memory of the process: {:.0} MiB",
        peak_rss_mib()
    );
    service.shutdown();
    runtime.block_on(service.stopped())?;
    let _ = std::fs::remove_dir_all(&data);
    Ok(())
}
