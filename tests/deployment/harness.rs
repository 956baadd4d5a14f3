//! A deployment as docs/deploy.md describes it, on one machine: a throw-away PostgreSQL
//! cluster (tests/common/postgres.rs), N `grasplab serve` replicas on it (the release binary,
//! each on a free loopback port and with a data folder of its own) and nginx with
//! `deploy/nginx.conf` in front (`nginx.rs`). Helpers for the tests and for a fault test:
//! submit jobs through nginx, wait for them, follow a job's events over WebSocket through
//! nginx, `kill -9` a replica and start it again on its port, count each job's result rows in
//! the database. Dropped in the order nginx, replicas, database.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use serde_json::Value;
use tokio_tungstenite::tungstenite::Message;

use crate::common::TempDir;
use crate::nginx::Nginx;
use crate::postgres_cluster::Cluster;
use crate::server::Server;

/// One replica: its id, port and data folder, and its process while it runs.
struct Replica {
    id: String,
    port: u16,
    dir: TempDir,
    server: Option<Server>,
}

/// nginx, the replicas and their database.
pub struct Deployment {
    /// nginx in front of the replicas.
    pub nginx: Nginx,
    replicas: Vec<Replica>,
    flags: Vec<String>,
    /// The replicas' database URL.
    pub database: String,
    name: String,
    /// The PostgreSQL cluster.
    pub cluster: Cluster,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_or_else(|e| panic!("no free port: {e}"), |a| a.port())
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(30)))
        .build()
        .into()
}

/// `GET url`: status and body.
pub fn get(url: &str) -> (u16, String) {
    match agent().get(url).call() {
        Ok(mut r) => {
            let status = r.status().as_u16();
            (status, r.body_mut().read_to_string().unwrap_or_default())
        }
        Err(e) => (0, e.to_string()),
    }
}

/// The JSON of a body.
pub fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// Submits a job body to `jobs_url` (an `…/api/v1/jobs`); its id.
pub fn submit_to(jobs_url: &str, body: &str) -> String {
    let mut r = agent()
        .post(jobs_url)
        .header("content-type", "application/json")
        .send(body)
        .unwrap_or_else(|e| panic!("POST {jobs_url}: {e}"));
    let text = r.body_mut().read_to_string().unwrap_or_default();
    assert_eq!(r.status().as_u16(), 202, "{text}");
    json(&text)["id"]
        .as_str()
        .unwrap_or_else(|| panic!("no id in {text}"))
        .to_owned()
}

/// The body of a run job: the Fig. 7 preset (`scenarios/fig7_shaping_90.json`) cut to
/// `duration_secs` of simulated time.
pub fn run_body(duration_secs: f64) -> String {
    let path = crate::common::repo().join("scenarios/fig7_shaping_90.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut scenario = json(&text);
    scenario["duration_secs"] = duration_secs.into();
    serde_json::json!({ "scenario": scenario }).to_string()
}

/// How many result rows a job has in the database.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ResultRows {
    /// Sample rows of a run (summed over its stored chunks).
    pub samples: i64,
    /// Rows of a sweep.
    pub sweep: i64,
}

impl Deployment {
    /// PostgreSQL, `replicas` replicas with `flags` (besides `--addr`, `--data-dir`,
    /// `--database`) and nginx; `None` (with a message) when PostgreSQL or nginx is missing
    /// and not required. Returns when every replica is ready and nginx listens.
    pub fn start(label: &str, replicas: usize, flags: &[&str]) -> Option<Self> {
        let cluster = Cluster::start(label)?;
        let name = format!("replicas_{}", label.replace('-', "_"));
        let database = cluster.create_database(&name);
        let flags: Vec<String> = flags.iter().map(|f| (*f).to_owned()).collect();
        let mut started: Vec<Replica> = (0..replicas)
            .map(|k| Replica {
                id: format!("replica-{k}"),
                port: free_port(),
                dir: TempDir::new(&format!("replica-{label}-{k}")),
                server: None,
            })
            .collect();
        for k in 0..replicas {
            started[k].server = Some(Self::spawn(&started[k], &database, &flags));
        }
        let ports: Vec<u16> = started.iter().map(|r| r.port).collect();
        let nginx = Nginx::start(&ports)?;
        let deployment = Self {
            nginx,
            replicas: started,
            flags,
            database,
            name,
            cluster,
        };
        for k in 0..replicas {
            deployment.wait_ready(k);
        }
        Some(deployment)
    }

    fn spawn(replica: &Replica, database: &str, flags: &[String]) -> Server {
        let mut args: Vec<&str> = vec!["--database", database, "--replica-id", &replica.id];
        args.extend(flags.iter().map(String::as_str));
        Server::start_at(
            &format!("127.0.0.1:{}", replica.port),
            replica.dir.path(),
            &args,
        )
    }

    /// The replicas' database's name in the cluster.
    pub fn database_name(&self) -> &str {
        &self.name
    }

    /// The number of replicas.
    pub fn len(&self) -> usize {
        self.replicas.len()
    }

    /// The URL of an API path through nginx (`/jobs` → `…/api/v1/jobs`).
    pub fn api(&self, path: &str) -> String {
        format!("{}/api/v1{path}", self.nginx.url())
    }

    /// The WebSocket URL of an API path through nginx.
    pub fn ws(&self, path: &str) -> String {
        self.api(path).replacen("http://", "ws://", 1)
    }

    /// Replica `k`'s own base URL (not through nginx).
    pub fn replica_url(&self, k: usize) -> String {
        format!("http://127.0.0.1:{}", self.replicas[k].port)
    }

    /// Replica `k`'s id (`--replica-id replica-K`).
    pub fn replica_id(&self, k: usize) -> &str {
        &self.replicas[k].id
    }

    /// Waits (10 s at most) until replica `k` answers `/readyz` with 200.
    pub fn wait_ready(&self, k: usize) {
        let url = format!("{}/readyz", self.replica_url(k));
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let (status, body) = get(&url);
            if status == 200 {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "replica {k} not ready: {status} {body}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// `kill -9` replica `k`.
    pub fn kill(&mut self, k: usize) {
        if let Some(server) = self.replicas[k].server.take() {
            server.crash();
        }
    }

    /// Starts replica `k` again (after [`Self::kill`]) on its port and data folder; returns
    /// when it is ready.
    pub fn restart(&mut self, k: usize) {
        assert!(self.replicas[k].server.is_none(), "replica {k} is running");
        let server = Self::spawn(&self.replicas[k], &self.database, &self.flags);
        self.replicas[k].server = Some(server);
        self.wait_ready(k);
    }

    /// Submits a job body through nginx; its id.
    pub fn submit(&self, body: &str) -> String {
        submit_to(&self.api("/jobs"), body)
    }

    /// Submits `n` copies of a job body through nginx; their ids.
    pub fn submit_many(&self, n: usize, body: &str) -> Vec<String> {
        (0..n).map(|_| self.submit(body)).collect()
    }

    /// The job as `GET /api/v1/jobs/{id}` through nginx shows it.
    pub fn job(&self, id: &str) -> Value {
        let (status, text) = get(&self.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200, "GET /jobs/{id}: {text}");
        json(&text)
    }

    /// Waits until every job has succeeded (panics on a failed or canceled one, or after
    /// `within`); the jobs as last read.
    pub fn wait_succeeded(&self, ids: &[String], within: Duration) -> Vec<Value> {
        let deadline = Instant::now() + within;
        let mut done: BTreeMap<&str, Value> = BTreeMap::new();
        while done.len() < ids.len() {
            for id in ids {
                if done.contains_key(id.as_str()) {
                    continue;
                }
                let job = self.job(id);
                match job["state"].as_str() {
                    Some("succeeded") => {
                        done.insert(id, job);
                    }
                    Some("failed" | "canceled") => panic!("job {id} did not succeed: {job}"),
                    _ => {}
                }
            }
            assert!(
                Instant::now() < deadline,
                "{} of {} jobs succeeded within {within:?}",
                done.len(),
                ids.len()
            );
            if done.len() < ids.len() {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        ids.iter().map(|id| done[id.as_str()].clone()).collect()
    }

    /// Each job's result rows, read from the database directly (jobs without results have
    /// none).
    pub fn result_rows(&self) -> BTreeMap<String, ResultRows> {
        self.cluster
            .client(&self.name)
            .query(
                "SELECT j.id, \
                 (SELECT COALESCE(SUM(s.n_rows), 0)::BIGINT FROM samples s WHERE s.job_seq = j.seq), \
                 (SELECT COUNT(*) FROM sweep_rows r WHERE r.job_seq = j.seq) \
                 FROM jobs j",
                &[],
            )
            .unwrap_or_else(|e| panic!("count result rows: {e}"))
            .iter()
            .map(|r| {
                (
                    r.get(0),
                    ResultRows {
                        samples: r.get(1),
                        sweep: r.get(2),
                    },
                )
            })
            .collect()
    }
}

/// A job's events followed over WebSocket on a thread of its own until the final state, as
/// the page follows them: a connection that drops without a normal close (its replica was
/// killed) is opened again after the last event's id (`?after=ID`), through the same URL.
pub struct Follower {
    thread: std::thread::JoinHandle<Followed>,
}

/// What a [`Follower`] saw: its text messages, the last close code and how many connections
/// it took.
pub type Followed = (Vec<Value>, Option<u16>, usize);

/// One connection: reads until the server closes it (`Some(code)`) or it drops (`None`),
/// appending the messages.
async fn follow_once(url: &str, messages: &mut Vec<Value>) -> Option<u16> {
    let connect = tokio::time::timeout(
        Duration::from_secs(10),
        tokio_tungstenite::connect_async(url),
    );
    let Ok(Ok((mut ws, _))) = connect.await else {
        return None;
    };
    while let Some(message) = ws.next().await {
        match message {
            Ok(Message::Text(text)) => messages.push(json(&text)),
            Ok(Message::Close(frame)) => return frame.map(|f| u16::from(f.code)),
            Ok(_) => {}
            Err(_) => return None,
        }
    }
    None
}

impl Follower {
    /// Follows the events WebSocket `url` (without a query; e.g. through nginx) until the
    /// server closes it after the job's final state, for `within` at most.
    pub fn start(url: String, within: Duration) -> Self {
        let thread = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap_or_else(|e| panic!("runtime: {e}"));
            runtime.block_on(async move {
                let mut messages: Vec<Value> = Vec::new();
                let mut connections = 0;
                let read = async {
                    loop {
                        connections += 1;
                        let last = messages.iter().rev().find_map(|m| m["id"].as_u64());
                        let at = last.map_or_else(|| url.clone(), |id| format!("{url}?after={id}"));
                        let code = follow_once(&at, &mut messages).await;
                        let finished = messages.last().is_some_and(|m| {
                            m["type"] == "job"
                                && matches!(
                                    m["job"]["state"].as_str(),
                                    Some("succeeded" | "failed" | "canceled")
                                )
                        });
                        if finished || code == Some(1000) {
                            return code;
                        }
                        tokio::time::sleep(Duration::from_millis(100)).await;
                    }
                };
                let code = tokio::time::timeout(within, read)
                    .await
                    .unwrap_or_else(|_| panic!("{url}: no final state within {within:?}"));
                (messages, code, connections)
            })
        });
        Self { thread }
    }

    /// Waits for the final state: the messages, the close code and the connections.
    pub fn join(self) -> Followed {
        self.thread
            .join()
            .unwrap_or_else(|_| panic!("the events follower panicked"))
    }
}
