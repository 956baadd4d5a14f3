//! `grasplab serve`: the router ([`app`]) over the shared [`state`], the running service
//! ([`server`]), its configuration, the one error type of its responses ([`error::ApiError`],
//! where the job, store and live errors become responses), metrics, load shedding and the run
//! token ([`shed`]), the REST handlers ([`api`]), live WebSocket sessions ([`live`]), batch
//! jobs ([`jobs`]) and their store ([`store`]).

pub mod api;
pub mod app;
pub mod config;
pub mod error;
pub mod jobs;
pub mod live;
pub mod metrics;
pub mod ready;
pub mod retention;
pub mod server;
pub mod shed;
pub mod state;
pub mod store;
