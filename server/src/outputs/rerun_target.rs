//! Where a Rerun recording goes (`--rrd FILE` or `--rerun-connect URL`); compiled with or without the `rerun` feature, so that the command line can name the flag either way.

use std::path::PathBuf;

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// An `.rrd` file (created or truncated).
    File(PathBuf),
    /// A running viewer's gRPC proxy, e.g. `rerun+http://127.0.0.1:9876/proxy`.
    Connect(String),
}

impl Target {
    /// The command-line flag that names this target, as given: `--rrd out.rrd`.
    pub fn flag(&self) -> String {
        match self {
            Self::File(path) => format!("--rrd {}", path.display()),
            Self::Connect(url) => format!("--rerun-connect {url}"),
        }
    }
}

/// The file's path or the URL.
impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::File(path) => write!(f, "{}", path.display()),
            Self::Connect(url) => f.write_str(url),
        }
    }
}
