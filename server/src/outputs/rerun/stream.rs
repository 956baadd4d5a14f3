//! Where a recording goes: an `.rrd` file, or a viewer's gRPC proxy (checked to be listening
//! first); and the wait for the last messages to arrive.

use std::time::Duration;

use rerun::{RecordingStream, RecordingStreamBuilder};

use super::{APPLICATION_ID, DELIVER_TIMEOUT, RerunError, Target};

/// Opens a recording stream to `target`; `recording_id` names the recording (a random one
/// when `None`).
///
/// # Errors
/// The file cannot be created; the URL is not a gRPC proxy URL, or nothing listens there.
pub fn open(target: &Target, recording_id: Option<&str>) -> Result<RecordingStream, RerunError> {
    let builder = builder(recording_id);
    match target {
        Target::File(path) => builder.save(path).map_err(|e| RerunError::File {
            path: path.clone(),
            reason: root_cause(&e),
        }),
        Target::Connect(url) => {
            check_listening(url)?;
            builder
                .connect_grpc_opts(url.clone())
                .map_err(|e| RerunError::Url {
                    url: url.clone(),
                    reason: root_cause(&e),
                })
        }
    }
}

/// The innermost error of a chain (the SDK nests its own, each repeating the next).
pub(super) fn root_cause(e: &(dyn std::error::Error + 'static)) -> String {
    let mut e = e;
    while let Some(inner) = e.source() {
        e = inner;
    }
    e.to_string()
}

/// How long to try to reach a viewer before the run.
pub(super) const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);

/// Refuses a URL that is not a gRPC proxy URL, or where nothing accepts a TCP connection:
/// the SDK would retry such a connection for ever, and block once its queue is full.
pub(super) fn check_listening(url: &str) -> Result<(), RerunError> {
    use rerun::external::re_uri::RedapUri;
    use std::net::{TcpStream, ToSocketAddrs as _};
    let bad = |reason: String| RerunError::Url {
        url: url.to_owned(),
        reason,
    };
    let origin = match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => uri.origin,
        Ok(_) => return Err(bad("the path must be /proxy".into())),
        Err(e) => return Err(bad(root_cause(&e))),
    };
    let host = origin.format_host();
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let no_viewer = |reason: String| RerunError::NoViewer {
        url: url.to_owned(),
        reason,
    };
    let addrs: Vec<_> = (host, origin.port)
        .to_socket_addrs()
        .map_err(|e| no_viewer(e.to_string()))?
        .collect();
    let mut last = format!("{host} has no address");
    for addr in addrs {
        match TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT) {
            Ok(_) => return Ok(()),
            Err(e) => last = format!("{addr}: {e}"),
        }
    }
    Err(no_viewer(last))
}

pub(super) fn builder(recording_id: Option<&str>) -> RecordingStreamBuilder {
    let builder = RecordingStreamBuilder::new(APPLICATION_ID);
    match recording_id {
        Some(id) => builder.recording_id(id.to_owned()),
        None => builder,
    }
}

/// Waits until `rec`'s messages have reached `target`, then closes the stream.
///
/// # Errors
/// They did not within 10 s (for a URL: no viewer listens there), or writing the file failed.
pub fn deliver(rec: RecordingStream, target: &Target) -> Result<(), RerunError> {
    let flushed = rec.flush_with_timeout(DELIVER_TIMEOUT);
    // Dropping the last handle closes the sink (a file gets its footer).
    drop(rec);
    flushed.map_err(|e| RerunError::Deliver {
        target: target.to_string(),
        reason: e.to_string(),
    })
}
