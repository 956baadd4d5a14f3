//! The API contract, checked against a real `grasplab serve` (with a token) on a free loopback
//! port: the document it serves (`/api/v1/openapi.json`) says what it answers, and it answers
//! that — a wrong method gets 405 with `Allow`, the refusals Schemathesis found (issue 14) get a
//! status the document lists for their operation. scripts/test-contract.sh runs Schemathesis
//! itself against the same server.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "this test uses only `TempDir` of the shared helpers"
)]
mod common;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "this test uses only part of the server helper")]
mod server;

use std::time::Duration;

use common::TempDir;
use serde_json::Value;
use server::Server;

const TOKEN: &str = "contract-token";

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .allow_non_standard_methods(true)
        .timeout_global(Some(Duration::from_secs(30)))
        .build()
        .into()
}

/// `(status, headers, JSON body or null)` of `method url` with `headers` and `body`.
fn call(
    method: &str,
    url: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> (u16, ureq::http::HeaderMap, Value) {
    let mut req = ureq::http::Request::builder().method(method).uri(url);
    for (k, v) in headers {
        req = req.header(*k, *v);
    }
    let mut response = match body {
        Some(body) => agent().run(
            req.header("content-type", "application/json")
                .body(body.to_owned())
                .expect("request"),
        ),
        None => agent().run(req.body(()).expect("request")),
    }
    .expect("response");
    let status = response.status().as_u16();
    let headers = response.headers().clone();
    let text = response.body_mut().read_to_string().unwrap_or_default();
    (
        status,
        headers,
        serde_json::from_str(&text).unwrap_or(Value::Null),
    )
}

fn document(server: &Server) -> Value {
    call("GET", &server.api("/openapi.json"), &[], None).2
}

/// The documented statuses of `method path`.
fn documented(doc: &Value, path: &str, method: &str) -> Vec<u16> {
    doc["paths"][path][method]["responses"]
        .as_object()
        .unwrap_or_else(|| panic!("{method} {path} is not documented"))
        .keys()
        .filter_map(|s| s.parse().ok())
        .collect()
}

#[test]
fn every_path_answers_a_method_it_lacks_with_405_and_allow() {
    let dir = TempDir::new("contract-405");
    let server = Server::start(dir.path(), &["--token", TOKEN]);
    let doc = document(&server);
    let paths = doc["paths"].as_object().expect("paths");
    for path in ["/api/v1/jobs", "/api/v1/jobs/{id}/events", "/api/v1/live"] {
        assert!(paths.contains_key(path), "{path} is not documented");
    }
    for (path, item) in paths {
        let has: Vec<String> = item
            .as_object()
            .expect("path item")
            .keys()
            .map(|m| m.to_uppercase())
            .collect();
        let url = format!(
            "{}{}",
            server.url,
            path.replace("{id}", "x")
                .replace("{file}", "f.svg")
                .replace("{name}", "n")
        );
        for method in ["GET", "POST", "PUT", "DELETE", "PATCH", "TRACE"] {
            if has.iter().any(|m| m == method) {
                continue;
            }
            let (status, headers, body) = call(method, &url, &[], None);
            assert_eq!(status, 405, "{method} {path}: {body}");
            assert_eq!(
                body["error"]["code"], "method_not_allowed",
                "{method} {path}"
            );
            let allow = headers
                .get("allow")
                .and_then(|v| v.to_str().ok())
                .unwrap_or_else(|| panic!("{method} {path}: no Allow header"));
            for m in &has {
                assert!(allow.contains(m.as_str()), "{method} {path}: Allow {allow}");
            }
            assert!(!allow.contains(method), "{method} {path}: Allow {allow}");
        }
    }
}

/// A request and what the server must answer to it.
struct Case<'a> {
    /// Lower-case, as in the document.
    method: &'a str,
    /// The documented path.
    path: &'a str,
    /// The URL path under `/api/v1`.
    url: String,
    headers: Vec<(&'a str, &'a str)>,
    body: Option<&'a str>,
    status: u16,
    /// The `error.field` of the answer, if it must name one.
    field: Option<&'a str>,
}

#[test]
fn refusals_have_documented_statuses_and_name_the_field() {
    let dir = TempDir::new("contract-statuses");
    let server = Server::start(dir.path(), &["--token", TOKEN]);
    let doc = document(&server);
    let auth = format!("Bearer {TOKEN}");
    let auth = [("authorization", auth.as_str())];
    let upgrade = [
        ("connection", "keep-alive, Upgrade"),
        ("upgrade", "websocket"),
        ("sec-websocket-version", "13"),
    ];
    let long_key = "k".repeat(201);
    let preset = Some(r#"{"preset":"fig7_shaping_90"}"#);
    let cases = vec![
        // With a token, the equilibrium predictor needs it (no `--anonymous-live`).
        Case {
            method: "post",
            path: "/api/v1/equilibrium",
            url: "/equilibrium".into(),
            headers: vec![],
            body: preset,
            status: 401,
            field: None,
        },
        Case {
            method: "get",
            path: "/api/v1/jobs",
            url: "/jobs?limit=0".into(),
            headers: vec![],
            body: None,
            status: 422,
            field: Some("limit"),
        },
        Case {
            method: "get",
            path: "/api/v1/jobs",
            url: "/jobs?limit=1001".into(),
            headers: vec![],
            body: None,
            status: 422,
            field: Some("limit"),
        },
        Case {
            method: "get",
            path: "/api/v1/jobs",
            url: "/jobs?after=%2B5".into(),
            headers: vec![],
            body: None,
            status: 422,
            field: Some("after"),
        },
        Case {
            method: "get",
            path: "/api/v1/jobs",
            url: "/jobs?limit=1000&after=0".into(),
            headers: vec![],
            body: None,
            status: 200,
            field: None,
        },
        Case {
            method: "post",
            path: "/api/v1/jobs",
            url: "/jobs".into(),
            headers: vec![],
            body: preset,
            status: 401,
            field: None,
        },
        Case {
            method: "post",
            path: "/api/v1/jobs",
            url: "/jobs".into(),
            headers: vec![auth[0], ("idempotency-key", &long_key)],
            body: preset,
            status: 422,
            field: Some("Idempotency-Key"),
        },
        Case {
            method: "post",
            path: "/api/v1/jobs",
            url: "/jobs".into(),
            headers: auth.to_vec(),
            body: Some("{}"),
            status: 400,
            field: None,
        },
        Case {
            method: "post",
            path: "/api/v1/jobs",
            url: "/jobs".into(),
            headers: auth.to_vec(),
            body: Some(r#"{"preset":"nope"}"#),
            status: 404,
            field: None,
        },
        Case {
            method: "post",
            path: "/api/v1/equilibrium",
            url: "/equilibrium".into(),
            headers: auth.to_vec(),
            body: Some(r#"{"sweep":{}}"#),
            status: 400,
            field: None,
        },
        Case {
            method: "post",
            path: "/api/v1/equilibrium",
            url: "/equilibrium".into(),
            headers: auth.to_vec(),
            body: Some(r#"{"preset":"fig4_tactile"}"#),
            status: 422,
            field: Some("scenario.controller.law"),
        },
        Case {
            method: "post",
            path: "/api/v1/equilibrium",
            url: "/equilibrium".into(),
            headers: auth.to_vec(),
            body: preset,
            status: 200,
            field: None,
        },
        Case {
            method: "get",
            path: "/api/v1/jobs/{id}/events",
            url: "/jobs/x/events".into(),
            headers: vec![],
            body: None,
            status: 400,
            field: Some("Connection"),
        },
        Case {
            method: "get",
            path: "/api/v1/jobs/{id}/events",
            url: "/jobs/x/events".into(),
            headers: [&upgrade[..], &[("sec-websocket-key", "short")]].concat(),
            body: None,
            status: 400,
            field: Some("Sec-WebSocket-Key"),
        },
        Case {
            method: "get",
            path: "/api/v1/jobs/{id}/events",
            url: "/jobs/x/events".into(),
            headers: [
                &upgrade[..],
                &[("sec-websocket-key", "dGhlIHNhbXBsZSBub25jZQ==")],
            ]
            .concat(),
            body: None,
            status: 404,
            field: None,
        },
        Case {
            method: "get",
            path: "/api/v1/live",
            url: "/live".into(),
            headers: vec![auth[0], ("connection", "Upgrade"), ("upgrade", "WebSocket")],
            body: None,
            status: 400,
            field: Some("Upgrade"),
        },
    ];
    for Case {
        method,
        path,
        url,
        headers,
        body,
        status,
        field,
    } in cases
    {
        let (got, _, json) = call(&method.to_uppercase(), &server.api(&url), &headers, body);
        assert_eq!(got, status, "{method} {url}: {json}");
        assert!(
            documented(&doc, path, method).contains(&got),
            "{method} {url}: {got} is not documented"
        );
        if let Some(field) = field {
            assert_eq!(json["error"]["field"], field, "{method} {url}: {json}");
        }
    }
}

#[test]
fn the_document_has_the_bearer_scheme_links_and_the_sim_core_schemas() {
    let dir = TempDir::new("contract-doc");
    let server = Server::start(dir.path(), &["--token", TOKEN]);
    let doc = document(&server);
    assert_eq!(
        doc["components"]["securitySchemes"]["bearer"]["scheme"],
        "bearer"
    );
    assert_eq!(
        doc["paths"]["/api/v1/jobs"]["post"]["security"],
        serde_json::json!([{ "bearer": [] }])
    );
    let links = doc["paths"]["/api/v1/jobs"]["post"]["responses"]["202"]["links"]
        .as_object()
        .expect("links");
    for (path, item) in doc["paths"].as_object().expect("paths") {
        if !path.starts_with("/api/v1/jobs/{id}") {
            continue;
        }
        for op in item.as_object().expect("item").values() {
            let id = op["operationId"].as_str().expect("operationId");
            assert_eq!(links[id]["operationId"], id, "{path}");
            assert_eq!(links[id]["parameters"]["id"], "$response.body#/id");
        }
    }
    // The scenario and the sweep are the schemas `/schema/*.json` serve (one source).
    let schemas = &doc["components"]["schemas"];
    for (name, file) in [("Scenario", "scenario"), ("Sweep", "sweep")] {
        let served = call(
            "GET",
            &server.api(&format!("/schema/{file}.json")),
            &[],
            None,
        )
        .2;
        let ours = &schemas[name]["properties"];
        assert_eq!(
            ours.as_object().map(|o| o.keys().collect::<Vec<_>>()),
            served["properties"]
                .as_object()
                .map(|o| o.keys().collect::<Vec<_>>()),
            "{name}"
        );
    }
    let one_of = schemas["JobRequest"]["oneOf"].as_array().expect("oneOf");
    assert_eq!(one_of.len(), 3);
    assert_eq!(
        one_of[0]["properties"]["scenario"]["$ref"],
        "#/components/schemas/Scenario"
    );
    // Without a token, the same server kind documents no security.
    let open = TempDir::new("contract-open");
    let open = Server::start(open.path(), &[]);
    assert!(!document(&open).to_string().contains("\"security\""));
}
