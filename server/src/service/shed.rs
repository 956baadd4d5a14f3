//! Load shedding and the run token: the endpoints that spend CPU on the request path (the
//! equilibrium predictor, figure and plot rendering, Rerun recordings, opening a live session)
//! each have a bound on requests in flight, and a request beyond it is refused at once with
//! 503 and `Retry-After` (tower's `LoadShed` over a `GlobalConcurrencyLimit`), so `/healthz`,
//! job submission and every other request keep their speed however many of those arrive.
//! When the server has a token, the run endpoints (`/live`, `POST /equilibrium`) require it as
//! writes do, unless the operator lets them be anonymous.

use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::Arc;

use axum::error_handling::HandleErrorLayer;
use axum::extract::{Query, Request, State};
use axum::middleware::{self, Next};
use axum::response::Response;
use axum::routing::MethodRouter;
use tokio::sync::Semaphore;
use tower::limit::GlobalConcurrencyLimitLayer;
use tower::load_shed::LoadShedLayer;
use tower::{BoxError, ServiceBuilder};

use crate::service::api::bearer_matches;
use crate::service::error::ApiError;

/// Seconds a shed client should wait: these requests take milliseconds to a few seconds.
pub const RETRY_AFTER_SECS: u32 = 1;

/// The bounds on requests in flight, by kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShedLimits {
    /// `POST /equilibrium`.
    pub equilibrium: usize,
    /// A run's figures, a sweep's plots and a run's `recording.rrd`, together.
    pub renders: usize,
    /// `/live` upgrades being opened (sessions themselves have their own pool).
    pub live_opening: usize,
}

impl Default for ShedLimits {
    fn default() -> Self {
        Self {
            equilibrium: 4,
            renders: 4,
            live_opening: 64,
        }
    }
}

/// A kind of costly request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Costly {
    /// `POST /equilibrium`.
    Equilibrium,
    /// Figures, plots, recordings.
    Render,
    /// Opening a live session.
    LiveOpening,
}

impl Costly {
    fn what(self) -> &'static str {
        match self {
            Self::Equilibrium => "the equilibrium predictor",
            Self::Render => "rendering",
            Self::LiveOpening => "opening live sessions",
        }
    }
}

/// A request shed: its kind is at its bound.
#[derive(Debug, thiserror::Error)]
#[error("{} is at its limit of {max} requests at once", kind.what())]
pub struct Overloaded {
    /// The kind.
    pub kind: Costly,
    /// Its bound.
    pub max: usize,
}

impl Overloaded {
    /// What is full, as `ApiError::Busy` says it.
    pub fn what(&self) -> String {
        format!("{} ({} requests at once)", self.kind.what(), self.max)
    }
}

/// The shared bounds of the server (one semaphore per kind, for every route of the kind).
#[derive(Clone, Debug)]
pub struct Shedding {
    limits: ShedLimits,
    equilibrium: Arc<Semaphore>,
    renders: Arc<Semaphore>,
    live_opening: Arc<Semaphore>,
}

impl Shedding {
    /// Bounds of `limits` (each at least 1).
    pub fn new(limits: ShedLimits) -> Self {
        let semaphore = |n: usize| Arc::new(Semaphore::new(n.max(1)));
        Self {
            equilibrium: semaphore(limits.equilibrium),
            renders: semaphore(limits.renders),
            live_opening: semaphore(limits.live_opening),
            limits,
        }
    }

    /// `route` with the bound of `kind`: beyond it, a 503 at once.
    pub fn limit<S: Clone + Send + Sync + 'static>(
        &self,
        kind: Costly,
        route: MethodRouter<S, Infallible>,
    ) -> MethodRouter<S, Infallible> {
        let (semaphore, max) = match kind {
            Costly::Equilibrium => (&self.equilibrium, self.limits.equilibrium),
            Costly::Render => (&self.renders, self.limits.renders),
            Costly::LiveOpening => (&self.live_opening, self.limits.live_opening),
        };
        let max = max.max(1);
        route.route_layer(
            ServiceBuilder::new()
                .layer(HandleErrorLayer::new(move |_: BoxError| async move {
                    ApiError::from(Overloaded { kind, max })
                }))
                .layer(LoadShedLayer::new())
                .layer(GlobalConcurrencyLimitLayer::with_semaphore(Arc::clone(
                    semaphore,
                ))),
        )
    }
}

/// Who may start runs (`/live`, `POST /equilibrium`): the token's holders when the server has
/// one, unless `anonymous` (the operator's `--anonymous-live`).
#[derive(Clone, Debug)]
pub struct RunAccess {
    /// The server's token.
    pub token: Option<Arc<str>>,
    /// Runs without the token.
    pub anonymous: bool,
}

impl RunAccess {
    /// Open to anyone (a server without a token).
    pub fn open() -> Self {
        Self {
            token: None,
            anonymous: true,
        }
    }

    /// `route`, requiring the token if this access says so (before the bound, so a refused
    /// client takes no place).
    pub fn guard<S: Clone + Send + Sync + 'static>(
        &self,
        route: MethodRouter<S, Infallible>,
    ) -> MethodRouter<S, Infallible> {
        match (&self.token, self.anonymous) {
            (Some(token), false) => route.route_layer(middleware::from_fn_with_state(
                Arc::clone(token),
                require_token,
            )),
            _ => route,
        }
    }
}

/// The bearer token in `Authorization`, or, for a WebSocket upgrade (browsers cannot set its
/// headers), the `access_token` query parameter (RFC 6750, section 2.3).
async fn require_token(
    State(token): State<Arc<str>>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let header = req
        .headers()
        .get(axum::http::header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(str::to_owned);
    let given = header.or_else(|| {
        Query::<HashMap<String, String>>::try_from_uri(req.uri())
            .ok()
            .and_then(|Query(mut q)| q.remove("access_token"))
    });
    match given {
        Some(given) if bearer_matches(&given, &token) => Ok(next.run(req).await),
        _ => Err(ApiError::Unauthorized),
    }
}

/// The URI as logged: an `access_token` query parameter's value hidden.
pub fn logged_uri(uri: &axum::http::Uri) -> String {
    let Some(query) = uri.query() else {
        return uri.to_string();
    };
    let query: Vec<&str> = query
        .split('&')
        .map(|pair| {
            if pair.starts_with("access_token=") {
                "access_token=[hidden]"
            } else {
                pair
            }
        })
        .collect();
    format!("{}?{}", uri.path(), query.join("&"))
}

#[cfg(test)]
mod tests {
    use axum::Router;
    use axum::body::Body;
    use axum::http::{Request, StatusCode, header};
    use axum::routing::get;
    use tower::ServiceExt as _;

    use super::*;

    /// A route whose requests wait at `gate` until the test opens it; each says when it is in.
    fn gated(
        shed: &Shedding,
        gate: &Arc<Semaphore>,
        entered: &tokio::sync::mpsc::UnboundedSender<()>,
    ) -> Router {
        let (gate, entered) = (Arc::clone(gate), entered.clone());
        let handler = move || {
            let (gate, entered) = (Arc::clone(&gate), entered.clone());
            async move {
                let _ = entered.send(());
                let _permit = gate.acquire().await;
                "done"
            }
        };
        Router::new().route("/costly", shed.limit(Costly::Equilibrium, get(handler)))
    }

    #[tokio::test]
    async fn requests_beyond_the_bound_are_refused_at_once_with_retry_after() {
        let shed = Shedding::new(ShedLimits {
            equilibrium: 2,
            ..ShedLimits::default()
        });
        let gate = Arc::new(Semaphore::new(0));
        let (entered_tx, mut entered) = tokio::sync::mpsc::unbounded_channel();
        let app = gated(&shed, &gate, &entered_tx);
        let call = |app: Router| async move {
            app.oneshot(Request::get("/costly").body(Body::empty()).unwrap())
                .await
                .unwrap()
        };
        let first: Vec<_> = (0..2).map(|_| tokio::spawn(call(app.clone()))).collect();
        for _ in 0..2 {
            entered.recv().await.unwrap();
        }
        // Both places taken: three more are shed without waiting.
        for _ in 0..3 {
            let response = call(app.clone()).await;
            assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
            assert_eq!(response.headers()[header::RETRY_AFTER], "1");
            let body = axum::body::to_bytes(response.into_body(), 1 << 16)
                .await
                .unwrap();
            let body: serde_json::Value = serde_json::from_slice(&body).unwrap();
            assert_eq!(body["error"]["code"], "busy");
            let message = body["error"]["message"].as_str().unwrap();
            assert!(
                message.contains("equilibrium predictor (2 requests at once)"),
                "{message}"
            );
        }
        gate.add_permits(10);
        for task in first {
            assert_eq!(task.await.unwrap().status(), StatusCode::OK);
        }
        // The places are free again.
        assert_eq!(call(app).await.status(), StatusCode::OK);
    }

    fn guarded(access: &RunAccess) -> Router {
        Router::new().route("/run", access.guard(get(|| async { "ok" })))
    }

    async fn status(app: &Router, uri: &str, bearer: Option<&str>) -> StatusCode {
        let mut req = Request::get(uri);
        if let Some(t) = bearer {
            req = req.header(header::AUTHORIZATION, format!("Bearer {t}"));
        }
        app.clone()
            .oneshot(req.body(Body::empty()).unwrap())
            .await
            .unwrap()
            .status()
    }

    #[test]
    fn the_log_hides_a_token_in_the_query() {
        let uri: axum::http::Uri = "/api/v1/live?a=1&access_token=s3cret&b=2".parse().unwrap();
        assert_eq!(
            logged_uri(&uri),
            "/api/v1/live?a=1&access_token=[hidden]&b=2"
        );
        let uri: axum::http::Uri = "/api/v1/jobs?limit=5".parse().unwrap();
        assert_eq!(logged_uri(&uri), "/api/v1/jobs?limit=5");
    }

    #[tokio::test]
    async fn with_a_token_runs_need_it_in_the_header_or_the_query_unless_anonymous() {
        let token = Some(Arc::from("s3cret"));
        let app = guarded(&RunAccess {
            token: token.clone(),
            anonymous: false,
        });
        assert_eq!(status(&app, "/run", None).await, StatusCode::UNAUTHORIZED);
        assert_eq!(
            status(&app, "/run", Some("wrong")).await,
            StatusCode::UNAUTHORIZED
        );
        assert_eq!(status(&app, "/run", Some("s3cret")).await, StatusCode::OK);
        assert_eq!(
            status(&app, "/run?access_token=s3cret", None).await,
            StatusCode::OK
        );
        assert_eq!(
            status(&app, "/run?access_token=s3cre", None).await,
            StatusCode::UNAUTHORIZED
        );
        let anonymous = guarded(&RunAccess {
            token,
            anonymous: true,
        });
        assert_eq!(status(&anonymous, "/run", None).await, StatusCode::OK);
        assert_eq!(
            status(&guarded(&RunAccess::open()), "/run", None).await,
            StatusCode::OK
        );
    }
}
