//! TLS to PostgreSQL: the `sslmode` and `sslrootcert` parameters of a `postgres://` URL, as
//! libpq reads them, made into the connection's configuration and a rustls connector (the ring
//! provider; no OpenSSL). tokio-postgres knows `disable`, `prefer` and `require` only, and no
//! root certificates, so both parameters are taken out of the URL here and the rest is
//! tokio-postgres's to read.
//!
//! | `sslmode` | TLS | the server's certificate |
//! | --- | --- | --- |
//! | `disable` | never | — |
//! | `prefer` (the default) | if the server offers it | not checked |
//! | `require` | always | not checked; with `sslrootcert`, its chain (as `verify-ca`, as libpq does) |
//! | `verify-ca` | always | its chain up to a certificate of `sslrootcert` |
//! | `verify-full` | always | its chain, and its name (DNS or IP address) against the URL's host |
//!
//! `sslrootcert=PATH` is a PEM file of the certificates to trust; `verify-ca` and
//! `verify-full` need it (this binary has no default trust store). Client certificates
//! (`sslcert`, `sslkey`) are refused as not supported.

use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;

use ::postgres::Config;
use ::postgres::config::SslMode;
use rustls::client::WebPkiServerVerifier;
use rustls::client::danger::{HandshakeSignatureValid, ServerCertVerified, ServerCertVerifier};
use rustls::crypto::{CryptoProvider, WebPkiSupportedAlgorithms};
use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, ServerName, UnixTime};
use rustls::{
    CertificateError, ClientConfig, DigitallySignedStruct, RootCertStore, SignatureScheme,
};
use tokio_postgres_rustls::MakeRustlsConnect;

use super::database::redact;
use super::postgres::chain;
use super::{StoreError, StoreResult};

/// How a connection uses TLS: the URL's `sslmode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TlsMode {
    /// `disable`: plain TCP.
    Disable,
    /// `prefer`: TLS when the server offers it, the certificate not checked.
    Prefer,
    /// `require`: TLS, the certificate not checked (its chain if a root is given).
    Require,
    /// `verify-ca`: TLS, the certificate's chain checked.
    VerifyCa,
    /// `verify-full`: TLS, the certificate's chain and name checked.
    VerifyFull,
}

impl TlsMode {
    /// The names of the URL, in order.
    pub const NAMES: [&str; 5] = ["disable", "prefer", "require", "verify-ca", "verify-full"];

    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "disable" => Self::Disable,
            "prefer" => Self::Prefer,
            "require" => Self::Require,
            "verify-ca" => Self::VerifyCa,
            "verify-full" => Self::VerifyFull,
            _ => return None,
        })
    }

    /// Its name in a URL.
    pub fn name(self) -> &'static str {
        match self {
            Self::Disable => Self::NAMES[0],
            Self::Prefer => Self::NAMES[1],
            Self::Require => Self::NAMES[2],
            Self::VerifyCa => Self::NAMES[3],
            Self::VerifyFull => Self::NAMES[4],
        }
    }

    /// The mode tokio-postgres is given: the verifying modes require TLS; the checks are the
    /// connector's.
    fn negotiation(self) -> SslMode {
        match self {
            Self::Disable => SslMode::Disable,
            Self::Prefer => SslMode::Prefer,
            Self::Require | Self::VerifyCa | Self::VerifyFull => SslMode::Require,
        }
    }
}

/// A refused TLS parameter: its name and why.
#[derive(Debug, PartialEq, Eq)]
pub struct TlsParameterError {
    /// The URL parameter (`sslmode`, `sslrootcert`, …).
    pub parameter: &'static str,
    /// What is wrong with it.
    pub reason: String,
}

impl std::fmt::Display for TlsParameterError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.parameter, self.reason)
    }
}

/// A URL's TLS parameters, and the rest of the URL for tokio-postgres.
#[derive(Debug, PartialEq, Eq)]
struct Split {
    mode: TlsMode,
    root_cert: Option<PathBuf>,
    rest: String,
}

/// `%XX` escapes decoded (a URL's query value); `None` for a broken escape or bytes that are
/// not UTF-8.
fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            let hex = text.get(k + 1..k + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Takes `sslmode` and `sslrootcert` out of the URL's query.
fn split(url: &str) -> Result<Split, TlsParameterError> {
    let (base, query) = url.split_once('?').unwrap_or((url, ""));
    let mut mode = None;
    let mut root_cert = None;
    let mut kept = Vec::new();
    for pair in query.split('&').filter(|p| !p.is_empty()) {
        let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
        let decoded = |parameter: &'static str| {
            percent_decode(value).ok_or_else(|| TlsParameterError {
                parameter,
                reason: format!("{value:?} is not a well-formed URL value"),
            })
        };
        match key {
            "sslmode" => {
                let name = decoded("sslmode")?;
                mode = Some(TlsMode::from_name(&name).ok_or_else(|| TlsParameterError {
                    parameter: "sslmode",
                    reason: format!(
                        "unknown mode {name:?}: use one of {}",
                        TlsMode::NAMES.join(", ")
                    ),
                })?);
            }
            "sslrootcert" => {
                let path = decoded("sslrootcert")?;
                if path.is_empty() {
                    return Err(TlsParameterError {
                        parameter: "sslrootcert",
                        reason: "needs the path of a PEM file of CA certificates".into(),
                    });
                }
                root_cert = Some(PathBuf::from(path));
            }
            "sslcert" | "sslkey" => {
                return Err(TlsParameterError {
                    parameter: if key == "sslcert" {
                        "sslcert"
                    } else {
                        "sslkey"
                    },
                    reason: "client certificates are not supported: authenticate with a \
                             password (user:password@ or password=)"
                        .into(),
                });
            }
            _ => kept.push(pair),
        }
    }
    let mode = mode.unwrap_or(TlsMode::Prefer);
    if matches!(mode, TlsMode::VerifyCa | TlsMode::VerifyFull) && root_cert.is_none() {
        return Err(TlsParameterError {
            parameter: "sslrootcert",
            reason: format!(
                "sslmode={} needs sslrootcert=PATH, a PEM file of the CA certificates to trust",
                mode.name()
            ),
        });
    }
    let rest = if kept.is_empty() {
        base.to_owned()
    } else {
        format!("{base}?{}", kept.join("&"))
    };
    Ok(Split {
        mode,
        root_cert,
        rest,
    })
}

/// The certificates of a PEM file, as a root store.
fn roots(path: &std::path::Path) -> Result<RootCertStore, TlsParameterError> {
    let bad = |reason: String| TlsParameterError {
        parameter: "sslrootcert",
        reason: format!("{}: {reason}", path.display()),
    };
    let bytes = std::fs::read(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let mut store = RootCertStore::empty();
    for cert in CertificateDer::pem_slice_iter(&bytes) {
        let cert = cert.map_err(|e| bad(format!("not a PEM certificate file: {e}")))?;
        store
            .add(cert)
            .map_err(|e| bad(format!("a certificate in it is not usable: {e}")))?;
    }
    if store.is_empty() {
        return Err(bad("it holds no PEM certificate".into()));
    }
    Ok(store)
}

fn provider() -> Arc<CryptoProvider> {
    Arc::new(rustls::crypto::aws_lc_rs::default_provider())
}

/// Checks the handshake's signatures but not who the certificate is of (`prefer`,
/// `require`): encryption without authentication of the server, as libpq does.
#[derive(Debug)]
struct Unverified(WebPkiSupportedAlgorithms);

impl ServerCertVerifier for Unverified {
    fn verify_server_cert(
        &self,
        _end_entity: &CertificateDer<'_>,
        _intermediates: &[CertificateDer<'_>],
        _server_name: &ServerName<'_>,
        _ocsp_response: &[u8],
        _now: UnixTime,
    ) -> Result<ServerCertVerified, rustls::Error> {
        Ok(ServerCertVerified::assertion())
    }

    fn verify_tls12_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        rustls::crypto::verify_tls12_signature(message, cert, dss, &self.0)
    }

    fn verify_tls13_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        rustls::crypto::verify_tls13_signature(message, cert, dss, &self.0)
    }

    fn supported_verify_schemes(&self) -> Vec<SignatureScheme> {
        self.0.supported_schemes()
    }
}

/// The chain checked up to a root, the name not (`verify-ca`): webpki checks the name last,
/// so its name errors come only for a chain that is good.
#[derive(Debug)]
struct ChainOnly(Arc<WebPkiServerVerifier>);

impl ServerCertVerifier for ChainOnly {
    fn verify_server_cert(
        &self,
        end_entity: &CertificateDer<'_>,
        intermediates: &[CertificateDer<'_>],
        server_name: &ServerName<'_>,
        ocsp_response: &[u8],
        now: UnixTime,
    ) -> Result<ServerCertVerified, rustls::Error> {
        match self
            .0
            .verify_server_cert(end_entity, intermediates, server_name, ocsp_response, now)
        {
            Err(rustls::Error::InvalidCertificate(
                CertificateError::NotValidForName | CertificateError::NotValidForNameContext { .. },
            )) => Ok(ServerCertVerified::assertion()),
            other => other,
        }
    }

    fn verify_tls12_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        self.0.verify_tls12_signature(message, cert, dss)
    }

    fn verify_tls13_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        self.0.verify_tls13_signature(message, cert, dss)
    }

    fn supported_verify_schemes(&self) -> Vec<SignatureScheme> {
        self.0.supported_verify_schemes()
    }
}

/// The connection's configuration and connector for a `postgres://` URL.
///
/// # Errors
/// [`StoreError::Url`] naming the parameter: a TLS parameter malformed, unknown or unusable
/// (an unreadable `sslrootcert`), or any other parameter tokio-postgres refuses.
pub fn configure(url: &str) -> StoreResult<(Config, MakeRustlsConnect)> {
    let refused = |reason: String| StoreError::Url {
        url: redact(url),
        reason,
    };
    let (config, tls) = connector(url).map_err(|e| refused(e.to_string()))?;
    let mut config = Config::from_str(&config).map_err(|e| refused(chain(&e)))?;
    config.ssl_mode(tls.1.negotiation());
    Ok((config, tls.0))
}

/// The URL without its TLS parameters, and the connector with the mode.
fn connector(url: &str) -> Result<(String, (MakeRustlsConnect, TlsMode)), TlsParameterError> {
    let split = split(url)?;
    let roots = split.root_cert.as_deref().map(roots).transpose()?;
    let provider = provider();
    let verifier: Arc<dyn ServerCertVerifier> = match (split.mode, roots) {
        (TlsMode::VerifyFull, Some(roots)) => verifier(roots, &provider)?,
        (TlsMode::VerifyCa | TlsMode::Require, Some(roots)) => {
            Arc::new(ChainOnly(verifier(roots, &provider)?))
        }
        _ => Arc::new(Unverified(provider.signature_verification_algorithms)),
    };
    let tls = ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|e| TlsParameterError {
            parameter: "sslmode",
            reason: format!("no TLS version available: {e}"),
        })?
        .dangerous()
        .with_custom_certificate_verifier(verifier)
        .with_no_client_auth();
    Ok((split.rest, (MakeRustlsConnect::new(tls), split.mode)))
}

/// webpki's verifier over `roots`: chain and name.
fn verifier(
    roots: RootCertStore,
    provider: &Arc<CryptoProvider>,
) -> Result<Arc<WebPkiServerVerifier>, TlsParameterError> {
    WebPkiServerVerifier::builder_with_provider(Arc::new(roots), Arc::clone(provider))
        .build()
        .map_err(|e| TlsParameterError {
            parameter: "sslrootcert",
            reason: format!("cannot verify with it: {e}"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split_ok(url: &str) -> Split {
        split(url).unwrap_or_else(|e| panic!("{url}: {e}"))
    }

    #[test]
    fn the_tls_parameters_are_taken_out_and_the_rest_kept() {
        let s = split_ok("postgres://u@h:5/db");
        assert_eq!(
            (s.mode, s.root_cert, s.rest.as_str()),
            (TlsMode::Prefer, None, "postgres://u@h:5/db")
        );
        let s = split_ok(
            "postgres://u@h/db?application_name=g&sslmode=verify-full&sslrootcert=%2Fetc%2Fca%20x.pem&connect_timeout=3",
        );
        assert_eq!(s.mode, TlsMode::VerifyFull);
        assert_eq!(s.root_cert, Some(PathBuf::from("/etc/ca x.pem")));
        assert_eq!(
            s.rest,
            "postgres://u@h/db?application_name=g&connect_timeout=3"
        );
        for (name, mode) in TlsMode::NAMES.iter().zip([
            TlsMode::Disable,
            TlsMode::Prefer,
            TlsMode::Require,
            TlsMode::VerifyCa,
            TlsMode::VerifyFull,
        ]) {
            let s = split_ok(&format!(
                "postgres://h/db?sslrootcert=ca.pem&sslmode={name}"
            ));
            assert_eq!(s.mode, mode);
            assert_eq!(s.rest, "postgres://h/db");
            assert_eq!(mode.name(), *name);
        }
    }

    #[test]
    fn a_bad_tls_parameter_is_refused_by_name() {
        for (url, parameter, says) in [
            (
                "postgres://h/db?sslmode=verify",
                "sslmode",
                "unknown mode \"verify\": use one of disable, prefer, require, verify-ca, verify-full",
            ),
            (
                "postgres://h/db?sslmode=%zz",
                "sslmode",
                "not a well-formed URL value",
            ),
            (
                "postgres://h/db?sslmode=verify-full",
                "sslrootcert",
                "sslmode=verify-full needs sslrootcert=PATH",
            ),
            (
                "postgres://h/db?sslmode=verify-ca",
                "sslrootcert",
                "sslmode=verify-ca needs sslrootcert=PATH",
            ),
            (
                "postgres://h/db?sslrootcert=",
                "sslrootcert",
                "needs the path",
            ),
            (
                "postgres://h/db?sslcert=c.pem",
                "sslcert",
                "client certificates are not supported",
            ),
            (
                "postgres://h/db?sslkey=k.pem",
                "sslkey",
                "client certificates are not supported",
            ),
        ] {
            let e = split(url).expect_err(url);
            assert_eq!(e.parameter, parameter, "{url}");
            assert!(e.reason.contains(says), "{url}: {e}");
        }
    }

    #[test]
    fn an_unusable_root_file_is_refused_naming_it() {
        let dir = std::env::temp_dir().join(format!("grasplab-tls-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let empty = dir.join("empty.pem");
        std::fs::write(&empty, "no certificate here\n").expect("write");
        let missing = dir.join("missing.pem");
        for (path, says) in [
            (&missing, "cannot read it"),
            (&empty, "holds no PEM certificate"),
        ] {
            let url = format!(
                "postgres://u:hunter2@h/db?sslmode=verify-full&sslrootcert={}",
                path.display()
            );
            let Err(e) = configure(&url) else {
                panic!("{url} was accepted")
            };
            let text = e.to_string();
            assert!(
                text.contains(&format!("sslrootcert: {}", path.display())) && text.contains(says),
                "{text}"
            );
            assert!(
                text.contains("u:***@h") && !text.contains("hunter2"),
                "{text}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_verifying_modes_make_tokio_postgres_require_tls() {
        for (url, mode) in [
            ("postgres://u@h/db?sslmode=require", SslMode::Require),
            ("postgres://u@h/db", SslMode::Prefer),
            ("postgres://u@h/db?sslmode=disable", SslMode::Disable),
        ] {
            let (config, _) = configure(url).expect("configure");
            assert_eq!(config.get_ssl_mode(), mode, "{url}");
        }
        let Err(e) = configure("postgres://u@h/db?bogus=1") else {
            panic!("an unknown parameter was accepted")
        };
        assert!(e.to_string().contains("unknown option `bogus`"), "{e}");
        let Err(e) = configure("postgres://u@h/db?sslmode=bogus") else {
            panic!("an unknown mode was accepted")
        };
        assert!(
            e.to_string().contains("sslmode: unknown mode \"bogus\""),
            "{e}"
        );
    }
}
