//! The WebSocket upgrade of `/jobs/{id}/events` and `/live`, checked against the headers the
//! API document states for it (the patterns of [`UPGRADE_HEADERS`]' parameters), so that a
//! request the document calls invalid is refused with 400 naming the header, before anything
//! else is looked at.

use axum::extract::ws::{WebSocketUpgrade, rejection::WebSocketUpgradeRejection};
use axum::http::HeaderMap;

use crate::service::error::ApiError;

/// The header parameters of a WebSocket upgrade, as documented on each WebSocket operation:
/// name, JSON Schema pattern, and what it means. [`checked`] enforces exactly these patterns.
pub(crate) const UPGRADE_HEADERS: [(&str, &str, &str); 4] = [
    (
        "Connection",
        "^(?:[A-Za-z-]+, ?)*[Uu]pgrade(?:, ?[A-Za-z-]+)*$",
        "A list of tokens with `Upgrade` among them (browsers send `Upgrade` or `keep-alive, Upgrade`)",
    ),
    ("Upgrade", "^websocket$", "`websocket`"),
    ("Sec-WebSocket-Version", "^13$", "`13` (RFC 6455)"),
    (
        "Sec-WebSocket-Key",
        "^[A-Za-z0-9+/]{22}==$",
        "A random 16-byte nonce in base64 (RFC 6455, 4.1)",
    ),
];

/// The upgrade, if the request's headers match [`UPGRADE_HEADERS`].
///
/// # Errors
/// [`ApiError::BadHeader`] (400) naming the first header that is missing or does not match;
/// the same for a connection that cannot be upgraded.
pub(crate) fn checked(
    headers: &HeaderMap,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<WebSocketUpgrade, ApiError> {
    for (name, _, meaning) in UPGRADE_HEADERS {
        let value = headers.get(name).and_then(|v| v.to_str().ok());
        if !value.is_some_and(|v| matches(name, v)) {
            return Err(ApiError::BadHeader {
                header: name.to_owned(),
                reason: format!("a WebSocket upgrade needs it to be {meaning}"),
            });
        }
    }
    upgrade.map_err(|e| ApiError::BadHeader {
        header: "Connection".to_owned(),
        reason: e.body_text(),
    })
}

/// Whether `value` matches the pattern of header `name` (the same language as the regular
/// expressions of [`UPGRADE_HEADERS`], written out).
fn matches(name: &str, value: &str) -> bool {
    match name {
        "Connection" => {
            let mut upgrade = false;
            let well_formed = value.split(',').enumerate().all(|(i, token)| {
                let token = if i == 0 {
                    token
                } else {
                    token.strip_prefix(' ').unwrap_or(token)
                };
                upgrade |= token == "Upgrade" || token == "upgrade";
                !token.is_empty() && token.bytes().all(|b| b.is_ascii_alphabetic() || b == b'-')
            });
            well_formed && upgrade
        }
        "Upgrade" => value == "websocket",
        "Sec-WebSocket-Version" => value == "13",
        "Sec-WebSocket-Key" => {
            value.len() == 24
                && value.ends_with("==")
                && value
                    .bytes()
                    .take(22)
                    .all(|b| b.is_ascii_alphanumeric() || b == b'+' || b == b'/')
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::matches;

    #[test]
    fn the_connection_header_needs_an_upgrade_token_among_well_formed_tokens() {
        for ok in ["Upgrade", "upgrade", "keep-alive, Upgrade", "Upgrade,close"] {
            assert!(matches("Connection", ok), "{ok}");
        }
        for bad in [
            "",
            "keep-alive",
            "UPGRADE",
            "xUpgrade",
            "Upgrade,",
            "keep-alive,  Upgrade",
            "Upgrade, k a",
        ] {
            assert!(!matches("Connection", bad), "{bad}");
        }
    }

    #[test]
    fn the_key_is_a_16_byte_nonce_in_base64() {
        assert!(matches("Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="));
        for bad in [
            "",
            "dGhlIHNhbXBsZSBub25jZQ=",
            "dGhlIHNhbXBsZSBub25jZ!==",
            "dGhlIHNhbXBsZSBub25jZQ==x",
        ] {
            assert!(!matches("Sec-WebSocket-Key", bad), "{bad}");
        }
        assert!(matches("Upgrade", "websocket") && !matches("Upgrade", "WebSocket"));
        assert!(matches("Sec-WebSocket-Version", "13") && !matches("Sec-WebSocket-Version", "8"));
    }
}
