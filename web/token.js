// The server's bearer token, when the user gives one (the "server token" field of the jobs panel, kept for the tab's session): sent with the REST calls as `Authorization: Bearer …`, and on the live WebSocket as its `access_token` query parameter (a browser cannot set a WebSocket's headers). A server without a token ignores it.

const KEY = "grasplab.token";

/** The token the user gave ("" for none). */
export function token() {
  return sessionStorage.getItem(KEY) ?? "";
}

/** The headers that carry the token (none without one). */
export function authHeaders() {
  const t = token();
  return t ? { authorization: `Bearer ${t}` } : {};
}

/** `url` (absolute) with the token as `access_token`, for a WebSocket. */
export function withToken(url) {
  const t = token();
  if (!t) return url;
  const u = new URL(url);
  u.searchParams.set("access_token", t);
  return u.href;
}

/** Binds the token field: it shows the session's token and sets it when changed. */
export function bindTokenInput(input) {
  input.value = token();
  input.addEventListener("input", () => {
    const t = input.value.trim();
    if (t) sessionStorage.setItem(KEY, t);
    else sessionStorage.removeItem(KEY);
  });
}
