// Sharing and export: the scenario in the page's URL (`?preset=NAME` while a preset is unchanged, else `#s=` base64url of the compact JSON), the current run as CSV and the scenario as JSON files.

function toBase64Url(text) {
  const bytes = new TextEncoder().encode(text);
  let bin = "";
  for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(bin).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "");
}

function fromBase64Url(text) {
  const b64 = text.replace(/-/g, "+").replace(/_/g, "/");
  const bin = atob(b64 + "===".slice((b64.length + 3) % 4));
  return new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0)));
}

/** What the URL asks for: `{preset}`, `{scenarioText}` or `{}`; `mode` when given. */
export function readUrl(loc = location) {
  const q = new URLSearchParams(loc.search);
  const h = new URLSearchParams(loc.hash.replace(/^#/, ""));
  const out = {};
  if (h.get("s")) {
    try {
      out.scenarioText = fromBase64Url(h.get("s"));
    } catch (e) {
      out.error = `the link's scenario cannot be read (${e.message})`;
    }
  } else if (q.get("preset")) {
    out.preset = q.get("preset");
  }
  const mode = q.get("mode");
  if (mode === "server" || mode === "wasm") out.mode = mode;
  return out;
}

/** The link that reproduces this view. */
export function linkFor({ preset, scenario, mode }) {
  const u = new URL(location.href);
  u.search = "";
  u.hash = "";
  if (preset) u.searchParams.set("preset", preset);
  if (mode === "server") u.searchParams.set("mode", "server");
  if (!preset && scenario) u.hash = `s=${toBase64Url(JSON.stringify(scenario))}`;
  return u.href;
}

/** Puts the link in the address bar without reloading. */
export function writeUrl(state) {
  const href = linkFor(state);
  if (href !== location.href) history.replaceState(null, "", href);
}

/** Offers `text` (or a Blob) as a file download. */
export function download(name, text, type) {
  const url = URL.createObjectURL(text instanceof Blob ? text : new Blob([text], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}
