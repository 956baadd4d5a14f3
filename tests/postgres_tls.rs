//! TLS to PostgreSQL (`sslmode` and `sslrootcert` in the database URL, rustls), against a
//! throw-away cluster with `ssl=on` and a server certificate for 127.0.0.1 signed by a CA that
//! `openssl` makes in the test (tests/common/postgres.rs, certs.rs): `require` and
//! `verify-full` with the right root connect over TLS; `verify-full` with another CA or
//! another host name, and `require` against a server without TLS, are refused with a clear
//! error; `grasplab serve` refuses an untrusted server at once.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[expect(dead_code, reason = "these tests use only part of the shared helpers")]
mod common;
#[path = "common/postgres.rs"]
#[expect(dead_code, reason = "these tests use only part of the cluster helper")]
mod postgres_cluster;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "these tests use only part of the server helper")]
mod server;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::TempDir;
use grasplab::service::store::{JobStore, PostgresStore};
use postgres_cluster::Cluster;
use postgres_cluster::certs::make_ca;

/// The URL of database `name` at `host` with TLS parameters.
fn url(cluster: &Cluster, host: &str, name: &str, params: &str) -> String {
    format!(
        "postgres://postgres@{host}:{}/{name}?{params}",
        cluster.port
    )
}

fn root_param(path: &Path) -> String {
    format!("sslrootcert={}", path.display())
}

/// How many connections to database `name` use TLS, and how many do not (the store keeps one
/// open at least).
fn tls_connections(cluster: &Cluster, name: &str) -> (i64, i64) {
    let row = cluster
        .client("postgres")
        .query_one(
            "SELECT COUNT(*) FILTER (WHERE s.ssl), COUNT(*) FILTER (WHERE NOT s.ssl) \
             FROM pg_stat_ssl s JOIN pg_stat_activity a USING (pid) WHERE a.datname = $1",
            &[&name],
        )
        .expect("pg_stat_ssl");
    (row.get(0), row.get(1))
}

/// Connects and reads the (empty) store; panics with the error if it is refused.
fn connects(url: &str) -> PostgresStore {
    let store = PostgresStore::connect(url).unwrap_or_else(|e| panic!("{url}: {e}"));
    assert_eq!(
        store
            .count_by_state()
            .expect("count")
            .iter()
            .map(|(_, n)| n)
            .sum::<u64>(),
        0
    );
    store
}

/// The store's refusal of `url`, as text.
fn refused(url: &str) -> String {
    let started = Instant::now();
    let Err(e) = PostgresStore::connect(url) else {
        panic!("{url} connected")
    };
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "took {:?}",
        started.elapsed()
    );
    e.to_string()
}

#[test]
fn tls_connects_as_the_url_says_and_refuses_an_untrusted_server() {
    let Some(cluster) = Cluster::start_tls("tls") else {
        return;
    };
    let tls = cluster
        .tls
        .as_ref()
        .expect("a TLS cluster has certificates");
    let root = root_param(&tls.ca_cert);
    for (name, params) in [
        ("require", "sslmode=require".to_owned()),
        ("verify_full", format!("sslmode=verify-full&{root}")),
        ("verify_ca", format!("sslmode=verify-ca&{root}")),
        ("prefer", "sslmode=prefer".to_owned()),
    ] {
        cluster.create_database(name);
        let store = connects(&url(&cluster, "127.0.0.1", name, &params));
        let (secure, plain) = tls_connections(&cluster, name);
        assert!(
            secure >= 1 && plain == 0,
            "{name}: {secure} over TLS, {plain} not"
        );
        drop(store);
    }
    // verify-ca checks the chain only: another name for the host is fine.
    cluster.create_database("by_name");
    drop(connects(&url(
        &cluster,
        "localhost",
        "by_name",
        &format!("sslmode=verify-ca&{root}"),
    )));
    // sslmode=disable stays plain on a server that offers TLS.
    cluster.create_database("plain");
    let store = connects(&url(&cluster, "127.0.0.1", "plain", "sslmode=disable"));
    let (secure, plain) = tls_connections(&cluster, "plain");
    assert!(
        secure == 0 && plain >= 1,
        "disable: {secure} over TLS, {plain} not"
    );
    drop(store);

    // Another CA's root: the server's certificate is not trusted.
    let other = TempDir::new("tls-other-ca");
    let (other_ca, _) = make_ca(other.path(), "other");
    for mode in ["verify-full", "verify-ca", "require"] {
        let e = refused(&url(
            &cluster,
            "127.0.0.1",
            "postgres",
            &format!("sslmode={mode}&{}", root_param(&other_ca)),
        ));
        assert!(
            e.contains("cannot connect to postgres://postgres@127.0.0.1:")
                && e.contains("invalid peer certificate: UnknownIssuer"),
            "{mode}: {e}"
        );
    }
    // The right root but another name: the certificate is for 127.0.0.1 only.
    let e = refused(&url(
        &cluster,
        "localhost",
        "postgres",
        &format!("sslmode=verify-full&{root}"),
    ));
    assert!(
        e.contains("invalid peer certificate") && e.contains("not valid for name \"localhost\""),
        "{e}"
    );
}

#[test]
fn require_refuses_a_server_without_tls_and_prefer_falls_back() {
    let Some(cluster) = Cluster::start("no-tls") else {
        return;
    };
    let e = refused(&url(&cluster, "127.0.0.1", "postgres", "sslmode=require"));
    assert!(e.contains("server does not support TLS"), "{e}");
    let store = connects(&url(&cluster, "127.0.0.1", "postgres", "sslmode=prefer"));
    let (secure, plain) = tls_connections(&cluster, "postgres");
    assert!(
        secure == 0 && plain >= 1,
        "prefer: {secure} over TLS, {plain} not"
    );
    drop(store);
}

#[test]
fn serve_refuses_an_untrusted_server_and_a_bad_tls_parameter_at_once() {
    let Some(cluster) = Cluster::start_tls("tls-serve") else {
        return;
    };
    let other = TempDir::new("tls-serve-other-ca");
    let (other_ca, _) = make_ca(other.path(), "other");
    let missing = other.path().join("missing.pem");
    for (params, says) in [
        (
            format!("sslmode=verify-full&{}", root_param(&other_ca)),
            "invalid peer certificate: UnknownIssuer".to_owned(),
        ),
        (
            "sslmode=verify-full".to_owned(),
            "sslrootcert: sslmode=verify-full needs sslrootcert=PATH".to_owned(),
        ),
        (
            "sslmode=verify_full".to_owned(),
            "sslmode: unknown mode \"verify_full\"".to_owned(),
        ),
        (
            format!("sslmode=verify-full&{}", root_param(&missing)),
            format!("sslrootcert: {}: cannot read it", missing.display()),
        ),
    ] {
        let dir = TempDir::new("tls-serve");
        let database = format!(
            "postgres://postgres:hunter2@127.0.0.1:{}/postgres?{params}",
            cluster.port
        );
        let started = Instant::now();
        let out = Command::new(server::BIN)
            .args(["serve", "--addr", "127.0.0.1:0", "--data-dir"])
            .arg(dir.path())
            .args(["--database", &database])
            .env_remove("GRASPLAB_DATABASE_URL")
            .output()
            .expect("run grasplab serve");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "it served: {stderr}");
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "took {:?}",
            started.elapsed()
        );
        assert!(stderr.contains(&says), "{params}: {stderr}");
        assert!(
            !stderr.contains("hunter2"),
            "the password is shown: {stderr}"
        );
    }
}
