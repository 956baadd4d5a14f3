//! What the OpenAPI document states beyond the handlers' annotations: the bearer scheme (and,
//! on a server without a token, no security at all), the WebSocket upgrade headers and
//! messages, the links from job creation to every job operation, and the schemars schemas of
//! sim-core's scenario and sweep as components (one source per type: the same schemas
//! `/api/v1/schema/*.json` serve).

use serde_json::{Map, Value, json};
use sim_core::scenario::{Scenario, Sweep};
use utoipa::openapi::path::{Operation, ParameterBuilder, ParameterIn};
use utoipa::openapi::security::{Http, HttpAuthScheme, SecurityRequirement, SecurityScheme};
use utoipa::openapi::{ObjectBuilder, OpenApi, Required, Type};

use super::upgrade::UPGRADE_HEADERS;

/// The WebSocket operations and their messages: the server's (a schema's reference, or where
/// they are described), and the client's.
const WEBSOCKETS: [(&str, &str, &str); 2] = [
    (
        "job_events",
        "#/components/schemas/JobEventMessage",
        "Nothing (the client only reads; pings are answered)",
    ),
    (
        "live",
        "docs/live-protocol.md: `started`, `subscribed`, `frame` (JSON text or binary), `ack`, `event`, `ended`, `error`",
        "docs/live-protocol.md: `start`, `subscribe`, `set`, `pause`, `resume`, `step`, `reset`, `stop`",
    ),
];

/// The bearer scheme; on a server without a token, no operation asks for it. The operations
/// that start runs (`/live`, `POST /equilibrium`) are annotated "none or bearer": on a server
/// with a token and without `--anonymous-live` (`anonymous_runs`) they need the token.
pub(super) fn security(doc: &mut OpenApi, token_required: bool, anonymous_runs: bool) {
    let components = doc.components.get_or_insert_with(Default::default);
    let mut http = Http::new(HttpAuthScheme::Bearer);
    http.description = Some(if token_required {
        "The server's token (`grasplab serve --token`): `Authorization: Bearer <token>`".into()
    } else {
        "This server has no token: no operation needs one".into()
    });
    components.add_security_scheme("bearer", SecurityScheme::Http(http));
    for operation in operations(doc) {
        if !token_required {
            operation.security = None;
        } else if !anonymous_runs && let Some(security) = &mut operation.security {
            security.retain(|requirement| *requirement != SecurityRequirement::default());
        }
    }
}

/// The upgrade headers of the WebSocket operations (from [`UPGRADE_HEADERS`], which the
/// handlers enforce) and their messages (`x-websocket-messages`).
pub(super) fn websockets(doc: &mut OpenApi) {
    for operation in operations(doc) {
        let Some((_, server, client)) = WEBSOCKETS
            .iter()
            .find(|(id, ..)| operation.operation_id.as_deref() == Some(id))
        else {
            continue;
        };
        let parameters = operation.parameters.get_or_insert_with(Vec::new);
        for (name, pattern, meaning) in UPGRADE_HEADERS {
            parameters.push(
                ParameterBuilder::new()
                    .name(name)
                    .parameter_in(ParameterIn::Header)
                    .required(Required::True)
                    .description(Some(meaning))
                    .schema(Some(
                        ObjectBuilder::new()
                            .schema_type(Type::String)
                            .pattern(Some(pattern)),
                    ))
                    .build(),
            );
        }
        let server = if server.starts_with('#') {
            json!({ "$ref": server })
        } else {
            json!({ "description": server })
        };
        let messages = json!({ "server": server, "client": { "description": client } });
        let extensions = operation.extensions.get_or_insert_with(Default::default);
        extensions.merge(
            utoipa::openapi::extensions::ExtensionsBuilder::new()
                .add("x-websocket-messages", messages)
                .build(),
        );
    }
}

/// Links from the `202` of job creation to every operation on `/api/v1/jobs/{id}…`, with
/// `id` taken from the response body. Written into the JSON: utoipa 5.5 serializes a link's
/// `operationId` as `operation_id`.
pub(super) fn links(doc: &mut Value) {
    let Some(paths) = doc.get("paths").and_then(Value::as_object) else {
        return;
    };
    let targets: Map<String, Value> = paths
        .iter()
        .filter(|(path, _)| path.starts_with("/api/v1/jobs/{id}"))
        .flat_map(|(_, item)| item.as_object().into_iter().flat_map(|ops| ops.values()))
        .filter_map(|op| op.get("operationId").and_then(Value::as_str))
        .map(|id| {
            let link = json!({
                "operationId": id,
                "parameters": { "id": "$response.body#/id" },
                "description": "The created job",
            });
            (id.to_owned(), link)
        })
        .collect();
    if let Some(accepted) = doc
        .pointer_mut("/paths/~1api~1v1~1jobs/post/responses/202")
        .and_then(Value::as_object_mut)
    {
        accepted.insert("links".to_owned(), Value::Object(targets));
    }
}

/// Every operation of the document.
fn operations(doc: &mut OpenApi) -> impl Iterator<Item = &mut Operation> {
    doc.paths.paths.values_mut().flat_map(|item| {
        [
            &mut item.get,
            &mut item.put,
            &mut item.post,
            &mut item.delete,
            &mut item.options,
            &mut item.head,
            &mut item.patch,
            &mut item.trace,
        ]
        .into_iter()
        .filter_map(Option::as_mut)
    })
}

/// The schemars schemas of [`Scenario`] and [`Sweep`] and of everything they refer to, keyed
/// by name, with references into `#/components/schemas/`.
pub(super) fn sim_core_schemas() -> Map<String, Value> {
    let mut generator = schemars::generate::SchemaSettings::draft2020_12()
        .with(|s| s.definitions_path = "/components/schemas".into())
        .into_generator();
    generator.subschema_for::<Scenario>();
    generator.subschema_for::<Sweep>();
    generator.take_definitions(true)
}

/// `doc` as JSON, with its [`links`] and with [`sim_core_schemas`] among its components (a
/// name utoipa already uses keeps utoipa's schema; the test below checks there is none).
pub(super) fn to_json(doc: &OpenApi) -> Value {
    let mut value = serde_json::to_value(doc).unwrap_or(Value::Null);
    links(&mut value);
    if let Some(schemas) = value
        .pointer_mut("/components/schemas")
        .and_then(Value::as_object_mut)
    {
        for (name, schema) in sim_core_schemas() {
            schemas.entry(name).or_insert(schema);
        }
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_core_schema_names_do_not_clash_with_the_api_s() {
        let doc = <super::super::ApiDoc as utoipa::OpenApi>::openapi();
        let ours = doc.components.expect("components").schemas;
        let clashes: Vec<String> = sim_core_schemas()
            .keys()
            .filter(|k| ours.contains_key(*k))
            .cloned()
            .collect();
        assert!(clashes.is_empty(), "{clashes:?}");
        assert!(sim_core_schemas().contains_key("Scenario"));
        assert!(sim_core_schemas().contains_key("Sweep"));
    }
}
