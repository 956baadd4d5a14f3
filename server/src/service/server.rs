//! The running service: [`Service::start`] opens the store, gives back the interrupted jobs it
//! may know to be dead (the others come back when their lease ends), starts the workers and
//! listens; a shutdown stops accepting, closes WebSockets, lets jobs finish or
//! requeues them. [`serve`] is `grasplab serve`: it runs until SIGTERM or Ctrl-C.

use axum::serve::ListenerExt as _;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;

use crate::service::app::{AppOptions, app};
use crate::service::config::ServeConfig;
use crate::service::jobs::Jobs;
use crate::service::live::{Live, LiveLimits};
use crate::service::metrics::Metrics;
use crate::service::retention;
use crate::service::state::AppState;
use crate::service::store::JobStore;

/// SIGTERM or Ctrl-C, registered when made: a signal that arrives after [`Signals::new`] is
/// never lost to the default action, even before [`Signals::recv`] is first polled.
struct Signals {
    #[cfg(unix)]
    terminate: tokio::signal::unix::Signal,
    #[cfg(unix)]
    interrupt: tokio::signal::unix::Signal,
}

impl Signals {
    fn new() -> std::io::Result<Self> {
        #[cfg(unix)]
        {
            use tokio::signal::unix::{SignalKind, signal};
            Ok(Self {
                terminate: signal(SignalKind::terminate())?,
                interrupt: signal(SignalKind::interrupt())?,
            })
        }
        #[cfg(not(unix))]
        Ok(Self {})
    }

    /// Waits for the first of the signals.
    async fn recv(&mut self) {
        #[cfg(unix)]
        tokio::select! {
            _ = self.terminate.recv() => {},
            _ = self.interrupt.recv() => {},
        }
        #[cfg(not(unix))]
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// A running service (for tests and `grasplab serve`).
pub struct Service {
    /// The address it listens on.
    pub addr: SocketAddr,
    shutdown: watch::Sender<bool>,
    done: tokio::task::JoinHandle<()>,
}

impl Service {
    /// Starts the service: opens the store, recovers interrupted jobs, starts the workers and
    /// listens.
    ///
    /// # Errors
    /// Bad configuration, the store cannot be opened, or the address cannot be bound.
    pub async fn start(config: &ServeConfig) -> anyhow::Result<Self> {
        let limits = config.job_limits()?;
        let queue = config.queue()?;
        let database = config.database()?;
        let opened = database.clone();
        let store: Arc<dyn JobStore> = tokio::task::spawn_blocking(move || opened.open()).await??;
        tracing::info!(database = %database.redacted(), "job store opened");
        let metrics = Arc::new(Metrics::default());
        tracing::info!(replica = %queue.replica_id, "replica id");
        let queue_replica = queue.replica_id.clone();
        let jobs = Jobs::with_queue(store, limits, queue, Arc::clone(&metrics));
        let recovered = jobs.recover().await?;
        if recovered > 0 {
            tracing::info!(jobs = recovered, "interrupted jobs back in the queue");
        }
        let (shutdown_tx, shutdown_rx) = watch::channel(false);
        let live = Live::new(
            LiveLimits {
                max_sessions: config.max_live_sessions(),
                max_message_bytes: config.max_ws_message_bytes(),
                max_duration_secs: config.max_duration_secs,
                ..LiveLimits::default()
            },
            shutdown_rx.clone(),
        );
        let state = AppState {
            jobs: Arc::clone(&jobs),
            live,
            metrics,
            token: config.token.as_deref().map(Arc::from),
            max_body_bytes: config.max_body_bytes(),
            max_ws_message_bytes: config.max_ws_message_bytes(),
            shutdown: shutdown_rx.clone(),
            database: Arc::from(database.redacted()),
            replica_id: Arc::from(queue_replica.as_str()),
        };
        let router = app(
            &state,
            &AppOptions {
                web_dir: config.web_dir.clone(),
                cors_origins: config.cors_origins.clone(),
                request_timeout: config.request_timeout(),
                shed: config.shed_limits(),
                anonymous_live: config.anonymous_live,
            },
        );
        let listener = tokio::net::TcpListener::bind(config.addr).await?;
        let addr = listener.local_addr()?;
        // No Nagle: a live frame (or any response) goes out when written, not when the
        // client's delayed acknowledgement of the previous one comes (up to 40 ms later).
        let listener = listener.tap_io(|tcp| {
            if let Err(e) = tcp.set_nodelay(true) {
                tracing::debug!(error = %e, "TCP_NODELAY not set on a connection");
            }
        });
        if let Some(days) = config.retention_days {
            drop(retention::spawn(jobs.store(), days, shutdown_rx.clone()));
        }
        let mut workers = jobs.spawn_workers(config.workers(), &shutdown_rx);
        let grace = Duration::from_secs(config.shutdown_grace_secs);
        let mut server_shutdown = shutdown_rx.clone();
        let done = tokio::spawn(async move {
            let server = axum::serve(listener, router).with_graceful_shutdown(async move {
                let _ = server_shutdown.wait_for(|s| *s).await;
            });
            let mut drain_signal = shutdown_rx.clone();
            let drain = async move {
                let _ = drain_signal.wait_for(|s| *s).await;
                jobs.drain(grace).await;
                while workers.join_next().await.is_some() {}
            };
            // Open connections get the grace period plus a little to finish after the signal.
            let mut hard_stop = shutdown_rx.clone();
            let deadline = async move {
                let _ = hard_stop.wait_for(|s| *s).await;
                tokio::time::sleep(grace + Duration::from_secs(2)).await;
            };
            let serve = async {
                tokio::select! {
                    r = server => if let Err(e) = r { tracing::error!(error = %e, "server error") },
                    () = deadline => tracing::warn!("connections still open after the grace period; closing"),
                }
            };
            tokio::join!(serve, drain);
            tracing::info!("stopped");
        });
        Ok(Self {
            addr,
            shutdown: shutdown_tx,
            done,
        })
    }

    /// Starts the shutdown: stop accepting, close WebSockets, let jobs finish or requeue them.
    pub fn shutdown(&self) {
        let _ = self.shutdown.send(true);
    }

    /// Waits until the service has stopped.
    ///
    /// # Errors
    /// The service task panicked.
    pub async fn stopped(self) -> anyhow::Result<()> {
        self.done.await?;
        Ok(())
    }
}

/// `grasplab serve`: runs until SIGTERM or Ctrl-C.
///
/// # Errors
/// Startup failures (see [`Service::start`]).
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    // Before the URL is printed: whoever reads it may send SIGTERM at once.
    let mut signals = Signals::new()?;
    let service = Service::start(&config).await?;
    let host = if service.addr.ip().is_unspecified() {
        "127.0.0.1".to_owned()
    } else {
        service.addr.ip().to_string()
    };
    let url = format!("http://{host}:{}/", service.addr.port());
    println!("grasplab is serving the playground at {url} (API: {url}api/v1/openapi.json)");
    tracing::info!(%url, workers = config.workers(), data_dir = %config.data_dir.display(), "listening");
    signals.recv().await;
    tracing::info!("shutting down");
    service.shutdown();
    service.stopped().await
}
