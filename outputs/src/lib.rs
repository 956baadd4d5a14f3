//! What a run leaves behind, one code path for the command line, the service, the wasm bindings
//! and the Python package: the record of a run ([`record`]), its JSON summary with stable keys
//! and its text form ([`summary`]), the samples CSV ([`csv`]), a sweep's rows
//! ([`sweep_rows`]) and the predicted equilibrium's document ([`equilibrium`]).
//!
//! Pure like sim-core (`scripts/check-deps.sh` holds it to the same rule): no I/O, no clock, no
//! threads, no async; it builds for `wasm32-unknown-unknown`. The CSV writers take any
//! `std::io::Write` (a file is the caller's business).

pub mod csv;
pub mod equilibrium;
pub mod record;
pub mod summary;
pub mod sweep_rows;
pub mod sweep_shards;
