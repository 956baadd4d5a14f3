//! A throw-away PostgreSQL cluster for the tests (../shared/RECIPES.md): `initdb` in a temporary
//! folder (as the `postgres` user when the tests run as root: initdb refuses root), started on
//! a free 127.0.0.1 port with its own socket folder, stopped on drop (`pg_ctl stop -m
//! immediate`). Without PostgreSQL's binaries a test is skipped with a message, unless `GRASPLAB_REQUIRE_POSTGRES=1` (the README's
//! test command sets it and installs Debian's `postgresql` when missing): then it fails.
//! [`Cluster::start_tls`] starts one with `ssl=on` and a certificate of a CA made for it by
//! `openssl` (`certs.rs`); [`Cluster::stop`] and [`Cluster::restart`] take it down and bring it
//! back on the same port.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::TempDir;

#[path = "certs.rs"]
pub mod certs;
use certs::Certificates;

/// A running cluster; stopped (and its folder removed) on drop.
pub struct Cluster {
    bin: PathBuf,
    dir: TempDir,
    /// `pg_ctl start`'s `-o` (port, socket folder, TLS files).
    options: String,
    /// Its port on 127.0.0.1.
    pub port: u16,
    /// The CA and server certificate of a cluster started with TLS.
    pub tls: Option<Certificates>,
}

/// The newest `/usr/lib/postgresql/<version>/bin` with an `initdb`.
fn binaries() -> Option<PathBuf> {
    let mut found: Vec<(u32, PathBuf)> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .filter_map(Result::ok)
        .filter_map(|e| {
            let version = e.file_name().to_str()?.parse().ok()?;
            let bin = e.path().join("bin");
            bin.join("initdb").exists().then_some((version, bin))
        })
        .collect();
    found.sort();
    found.pop().map(|(_, bin)| bin)
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// A PostgreSQL program with its arguments, run as the `postgres` user when we are root.
fn command(program: &Path, args: &[&str]) -> Command {
    if is_root() {
        let line = std::iter::once(program.display().to_string())
            .chain(args.iter().map(|a| format!("'{a}'")))
            .collect::<Vec<_>>()
            .join(" ");
        let mut c = Command::new("su");
        c.args(["postgres", "-s", "/bin/sh", "-c", &line]);
        c
    } else {
        let mut c = Command::new(program);
        c.args(args);
        c
    }
}

/// Runs a PostgreSQL program; panics with its output if it fails.
fn run(program: &Path, args: &[&str]) {
    let out = command(program, args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", program.display()));
    assert!(
        out.status.success(),
        "{} {args:?} failed: {}{}",
        program.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_or_else(|e| panic!("no free port: {e}"), |a| a.port())
}

impl Cluster {
    /// A new cluster, started; `None` (with a message) when PostgreSQL is not installed and
    /// not required.
    pub fn start(label: &str) -> Option<Self> {
        Self::start_with(label, false)
    }

    /// A new cluster with `ssl=on`, its server certificate (for `127.0.0.1`) signed by a CA
    /// made for it (`tls`); plain connections are still accepted.
    pub fn start_tls(label: &str) -> Option<Self> {
        Self::start_with(label, true)
    }

    fn start_with(label: &str, tls: bool) -> Option<Self> {
        let Some(bin) = binaries() else {
            assert!(
                std::env::var("GRASPLAB_REQUIRE_POSTGRES").as_deref() != Ok("1"),
                "GRASPLAB_REQUIRE_POSTGRES=1 but no /usr/lib/postgresql/*/bin/initdb \
                 (apt-get install postgresql)"
            );
            eprintln!("skipped: PostgreSQL is not installed (apt-get install postgresql)");
            return None;
        };
        let dir = TempDir::new(&format!("pg-{label}"));
        let tls = tls.then(|| Certificates::make(&dir.path().join("tls"), "127.0.0.1"));
        if is_root() {
            let ok = Command::new("chown")
                .args(["-R", "postgres:postgres"])
                .arg(dir.path())
                .status()
                .is_ok_and(|s| s.success());
            assert!(ok, "chown postgres {}", dir.path().display());
        }
        let data = dir.path().join("data").display().to_string();
        run(
            &bin.join("initdb"),
            &["-D", &data, "-A", "trust", "-U", "postgres", "--no-sync"],
        );
        let port = free_port();
        let tls_options = tls.as_ref().map_or_else(String::new, |tls| {
            format!(
                " -c ssl=on -c ssl_cert_file={} -c ssl_key_file={}",
                tls.server_cert.display(),
                tls.server_key.display()
            )
        });
        let options = format!(
            "-p {port} -k {} -c listen_addresses=127.0.0.1 -c fsync=off{tls_options}",
            dir.path().display()
        );
        let cluster = Self {
            bin,
            dir,
            options,
            port,
            tls,
        };
        cluster.restart();
        Some(cluster)
    }

    fn data(&self) -> String {
        self.dir.path().join("data").display().to_string()
    }

    /// Stops the server at once (`pg_ctl stop -m immediate`: connections are cut).
    pub fn stop(&self) {
        run(
            &self.bin.join("pg_ctl"),
            &["-D", &self.data(), "-m", "immediate", "-w", "stop"],
        );
    }

    /// Starts the (stopped) server again, on the same port; returns when it accepts
    /// connections.
    pub fn restart(&self) {
        let log = self.dir.path().join("log").display().to_string();
        run(
            &self.bin.join("pg_ctl"),
            &[
                "-D",
                &self.data(),
                "-l",
                &log,
                "-o",
                &self.options,
                "-w",
                "start",
            ],
        );
    }

    /// The URL of database `name` (user `postgres`, no password: the cluster trusts local
    /// connections).
    pub fn url(&self, name: &str) -> String {
        format!("postgres://postgres@127.0.0.1:{}/{name}", self.port)
    }

    /// Creates database `name`; its URL.
    pub fn create_database(&self, name: &str) -> String {
        let mut client = postgres::Client::connect(&self.url("postgres"), postgres::NoTls)
            .unwrap_or_else(|e| panic!("connect to the test cluster: {e}"));
        client
            .batch_execute(&format!("CREATE DATABASE {name}"))
            .unwrap_or_else(|e| panic!("create database {name}: {e}"));
        self.url(name)
    }

    /// A client of database `name`.
    pub fn client(&self, name: &str) -> postgres::Client {
        postgres::Client::connect(&self.url(name), postgres::NoTls)
            .unwrap_or_else(|e| panic!("connect to {name}: {e}"))
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = command(
            &self.bin.join("pg_ctl"),
            &["-D", &self.data(), "-m", "immediate", "stop"],
        )
        .output();
    }
}
