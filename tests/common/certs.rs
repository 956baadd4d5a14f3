//! Certificates for TLS tests, made by `openssl` in a folder: a CA of their own and a server
//! certificate it signs for one IP address (`subjectAltName=IP:…`, `CN` the same), EC P-256
//! keys, valid for two days. The server's key is mode 0600, as PostgreSQL requires.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A CA and the server certificate it signed.
pub struct Certificates {
    /// The CA's certificate (PEM): what a client trusts (`sslrootcert`).
    pub ca_cert: PathBuf,
    /// The server's certificate (PEM).
    pub server_cert: PathBuf,
    /// The server's private key (PEM).
    pub server_key: PathBuf,
}

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run openssl (apt-get install openssl): {e}"));
    assert!(
        out.status.success(),
        "openssl {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A self-signed CA certificate and its key in `dir` as `<name>.crt`, `<name>.key`.
pub fn make_ca(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("create {}: {e}", dir.display()));
    let (cert, key) = (format!("{name}.crt"), format!("{name}.key"));
    openssl(
        dir,
        &[
            "req",
            "-x509",
            "-new",
            "-nodes",
            "-newkey",
            "ec",
            "-pkeyopt",
            "ec_paramgen_curve:prime256v1",
            "-keyout",
            &key,
            "-out",
            &cert,
            "-days",
            "2",
            "-subj",
            &format!("/CN=grasplab test {name}"),
            "-addext",
            "basicConstraints=critical,CA:TRUE",
            "-addext",
            "keyUsage=critical,keyCertSign,cRLSign",
        ],
    );
    (dir.join(cert), dir.join(key))
}

impl Certificates {
    /// A CA (`ca.crt`) and a server certificate for `ip` (`server.crt`, `server.key`) in `dir`.
    pub fn make(dir: &Path, ip: &str) -> Self {
        let (ca_cert, ca_key) = make_ca(dir, "ca");
        let extensions = dir.join("server.ext");
        std::fs::write(
            &extensions,
            format!(
                "subjectAltName=IP:{ip}\nbasicConstraints=CA:FALSE\n\
                 keyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n"
            ),
        )
        .unwrap_or_else(|e| panic!("write {}: {e}", extensions.display()));
        openssl(
            dir,
            &[
                "req",
                "-new",
                "-nodes",
                "-newkey",
                "ec",
                "-pkeyopt",
                "ec_paramgen_curve:prime256v1",
                "-keyout",
                "server.key",
                "-out",
                "server.csr",
                "-subj",
                &format!("/CN={ip}"),
            ],
        );
        openssl(
            dir,
            &[
                "x509",
                "-req",
                "-in",
                "server.csr",
                "-CA",
                &ca_cert.display().to_string(),
                "-CAkey",
                &ca_key.display().to_string(),
                "-CAcreateserial",
                "-out",
                "server.crt",
                "-days",
                "2",
                "-extfile",
                "server.ext",
            ],
        );
        let server_key = dir.join("server.key");
        let ok = Command::new("chmod")
            .arg("600")
            .arg(&server_key)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "chmod 600 {}", server_key.display());
        Self {
            ca_cert,
            server_cert: dir.join("server.crt"),
            server_key,
        }
    }
}
