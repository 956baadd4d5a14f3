//! The `grasplab` application on top of sim-core (which holds all the physics): the command
//! line's subcommands ([`cli`]), the outputs of a run ([`outputs`]: record, summary, CSV,
//! figures, Rerun) and the service ([`service`]: REST jobs, live WebSocket sessions, the job
//! store). The arrows point one way: `cli → outputs ← service`; [`fuzz`] (the fuzz targets
//! over the parsers of outside input) uses the service's parsers, and nothing uses it.

pub mod cli;
pub mod fuzz;
pub mod outputs;
pub mod service;
