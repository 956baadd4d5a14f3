// Batch jobs over REST (/api/v1/jobs): submit the current scenario or a sweep built in a small editor (the format of scenarios/sweeps/), follow progress on /jobs/{id}/events (a dropped socket reopened after the last event id, the job read meanwhile), then offer the results (summary, samples.csv/json, figures, the sweep's plot and per-run table) and "Open in Rerun".

import { el } from "./controls.js";
import { authHeaders } from "./token.js";

const DEG = 180 / Math.PI;

/** Paths offered in the sweep editor (any dotted path of the scenario works). */
const PATHS = [
  "controller.gamma_s_deg", "controller.f_d_n", "controller.kv", "initial.object.x_m", "initial.object.y_m",
  "initial.object.theta_deg", "hand.tip_radius_m", "object.mass_kg", "object.shape.radius_m",
  "controller.sensor.angle_error_deg[0]", "integrator.rtol",
];

/** How long to follow one job's events before giving up on the socket (ms). */
const FOLLOW_LIMIT_MS = 10 * 60 * 1000;

/** Reconnection delays of a dropped events socket (ms): the first, doubled up to the last. */
const RECONNECT_FIRST_MS = 250;
const RECONNECT_MAX_MS = 8000;

/** How often the job is read while its events socket is down (ms). */
const POLL_MS = 1000;

const FINAL = ["succeeded", "failed", "canceled"];

async function api(path, options = {}) {
  const response = await fetch(path, {
    ...options,
    headers: { "content-type": "application/json", ...authHeaders(), ...(options.headers ?? {}) },
  });
  const text = await response.text();
  let body = null;
  try {
    body = text ? JSON.parse(text) : null;
  } catch {
    body = null;
  }
  if (!response.ok) {
    const e = body?.error;
    if (!e) throw new Error(`${response.status} ${response.statusText}`);
    // sim-core's messages start with the field path already; others get it in front.
    throw new Error(e.field && !e.message.startsWith(e.field) ? `${e.field}: ${e.message}` : e.message);
  }
  return body;
}

/** The job's events socket: from its state now, or after the event id `after`. */
function eventsUrl(id, after) {
  const u = new URL(`/api/v1/jobs/${id}/events`, location.href);
  u.protocol = u.protocol === "https:" ? "wss:" : "ws:";
  if (after != null) u.searchParams.set("after", String(after));
  return u.href;
}

/** "0, 45, 90" → {values}; "0.0175:0.0176:3" → {from, to, steps}. */
export function parseValues(text) {
  const s = text.trim();
  const range = /^(-?[\d.e+-]+)\s*:\s*(-?[\d.e+-]+)\s*:\s*(\d+)$/i.exec(s);
  if (range) return { from: Number(range[1]), to: Number(range[2]), steps: Number(range[3]) };
  const values = s.split(/[,;\s]+/).filter(Boolean).map(Number);
  return { values };
}

const fmt = (v) => (typeof v === "number" ? (Math.abs(v) >= 1e-3 || v === 0 ? +v.toPrecision(6) : v.toExponential(3)) : v ?? "—");

export class Jobs {
  /** `getScenario()` gives the current scenario and `getPreset()` its preset name while unchanged. */
  constructor({ list, editor, error, submitRun }, { getScenario, getPreset }) {
    this.list = list;
    this.editor = editor;
    this.errorBox = error;
    this.getScenario = getScenario;
    this.getPreset = getPreset;
    submitRun.addEventListener("click", () => this.submit({ scenario: this.getScenario() }, "run"));
    this.buildEditor();
  }

  buildEditor() {
    this.params = el("div", { class: "params" });
    this.mode = el("select", { "aria-label": "sweep mode", "data-testid": "sweep-mode" },
      el("option", { value: "grid" }, "grid (every combination)"),
      el("option", { value: "random" }, "random (uniform)"));
    this.count = el("input", { type: "number", min: "1", value: "5", "aria-label": "random runs", step: "1" });
    this.seed = el("input", { type: "number", min: "0", value: "1", "aria-label": "seed", step: "1" });
    const randomBox = el("div", { class: "grid2", hidden: true },
      el("label", {}, "runs", this.count), el("label", {}, "seed", this.seed));
    this.mode.addEventListener("change", () => {
      randomBox.hidden = this.mode.value !== "random";
    });
    const datalist = el("datalist", { id: "sweep-paths" }, ...PATHS.map((p) => el("option", { value: p })));
    this.preview = el("pre", { class: "mono", style: "font-size:11px; white-space:pre-wrap; max-height:160px; overflow:auto" });
    const previewBox = el("details", {}, el("summary", {}, "sweep JSON"), this.preview);
    previewBox.addEventListener("toggle", () => this.showPreview());
    this.editor.replaceChildren(
      el("strong", {}, "Sweep of the current scenario"),
      el("p", { class: "hint" }, "Values: a list “0, 45, 90”, or a range “from:to:steps”."),
      datalist,
      this.params,
      el("div", { class: "row wrap" },
        el("button", { type: "button", onclick: () => this.addParam("", "") }, "+ parameter"),
        el("label", { style: "flex:1" }, "mode", this.mode)),
      randomBox,
      el("div", { class: "row" }, el("button", { type: "button", class: "primary", "data-testid": "submit-sweep", onclick: () => this.submitSweep() }, "Submit sweep")),
      previewBox,
    );
    this.addParam("controller.gamma_s_deg", "45, 90, 140");
  }

  addParam(path, values) {
    const p = el("input", { type: "text", list: "sweep-paths", value: path, "aria-label": "parameter path", "data-testid": "sweep-path", placeholder: "controller.gamma_s_deg" });
    const v = el("input", { type: "text", value: values, "aria-label": "values", "data-testid": "sweep-values", placeholder: "0, 45, 90" });
    const row = el("div", { class: "param" },
      el("label", {}, "path", p), el("label", {}, "values", v),
      el("button", { type: "button", "aria-label": "remove this parameter", onclick: () => row.remove() }, "×"));
    this.params.append(row);
  }

  /** The sweep the editor describes, with the current scenario (or its preset) as the base. */
  sweep() {
    const parameters = [...this.params.querySelectorAll(".param")].map((row) => {
      const [p, v] = row.querySelectorAll("input");
      return { path: p.value.trim(), ...parseValues(v.value) };
    });
    const preset = this.getPreset();
    const base = preset ? { preset } : { base: this.getScenario() };
    const mode = this.mode.value === "random" ? { random: { count: Number(this.count.value), seed: Number(this.seed.value) } } : "grid";
    return { ...base, parameters, mode };
  }

  showPreview() {
    const s = this.sweep();
    if (s.base) s.base = `… the current scenario (${s.base.name}) …`;
    this.preview.textContent = JSON.stringify(s, null, 2);
  }

  submitSweep() {
    this.submit({ sweep: this.sweep() }, "sweep");
  }

  showError(message) {
    this.errorBox.hidden = !message;
    this.errorBox.textContent = message ?? "";
  }

  async submit(body, kind) {
    this.showError(null);
    let job;
    try {
      job = await api("/api/v1/jobs", { method: "POST", body: JSON.stringify(body) });
    } catch (e) {
      this.showError(e.message);
      return null;
    }
    const item = this.item(job, kind, body);
    this.list.prepend(item.li);
    this.follow(job, item);
    return job;
  }

  item(job, kind, body) {
    const state = el("span", { class: "state", "data-testid": "job-state", "data-state": job.state }, job.state);
    const bar = el("progress", { max: "1", value: "0", "aria-label": "progress" });
    const detail = el("span", { class: "hint" });
    const results = el("div", { class: "results" });
    const name = kind === "sweep" ? `sweep of ${body.sweep.preset ?? body.sweep.base?.name ?? "scenario"}` : `run of ${body.scenario?.name ?? body.preset}`;
    const li = el("li", { class: "job", "data-testid": "job", "data-job-id": job.id, "data-kind": kind },
      el("div", { class: "head" }, el("span", {}, el("strong", {}, name), " ", el("code", { title: job.id }, job.id.slice(0, 8))), state),
      bar, detail, results);
    return { li, state, bar, detail, results, kind };
  }

  setState(item, job) {
    item.state.textContent = job.state;
    item.state.dataset.state = job.state;
    item.li.dataset.state = job.state;
    if (job.progress) this.setProgress(item, job.progress);
    if (job.error) item.detail.textContent = job.error.field ? `${job.error.field}: ${job.error.message}` : job.error.message;
  }

  setProgress(item, p) {
    if (p.total) {
      item.bar.max = p.total;
      item.total = p.total;
    }
    item.bar.value = p.done;
    item.detail.textContent = `${p.done} / ${p.total ?? item.total ?? "?"} ${p.unit}`;
  }

  /**
   * Follows the job's events until its final state, then shows its results. A dropped socket
   * is opened again after the last event's id (`?after=`: the server sends what was missed),
   * with a doubling delay; meanwhile the job itself is read every POLL_MS, so the item keeps
   * moving. `data-events` on the item says how: `open`, `down` (polling) or `closed`.
   */
  follow(job, item) {
    const started = Date.now();
    let last = null; // the id of the last event received
    let final = false;
    let ws = null;
    let attempt = 0;
    let retry = null;
    let poller = null;
    const mark = (how) => {
      item.li.dataset.events = how;
    };
    const done = async () => {
      if (final) return;
      final = true;
      clearTimeout(retry);
      clearInterval(poller);
      ws?.close();
      mark("closed");
      try {
        const now = await api(`/api/v1/jobs/${job.id}`);
        this.setState(item, now);
        if (now.state === "succeeded") await this.results(now, item);
      } catch (e) {
        item.detail.textContent = e.message;
      }
    };
    const poll = async () => {
      try {
        const now = await api(`/api/v1/jobs/${job.id}`);
        if (final) return;
        this.setState(item, now);
        if (FINAL.includes(now.state)) done();
      } catch {
        // The server is away too: the socket's next attempt will tell.
      }
    };
    const connect = () => {
      if (final) return;
      if (Date.now() - started > FOLLOW_LIMIT_MS) {
        done();
        return;
      }
      const socket = new WebSocket(eventsUrl(job.id, last));
      ws = socket;
      socket.onopen = () => {
        attempt = 0;
        clearInterval(poller);
        poller = null;
        mark("open");
      };
      socket.onmessage = (m) => {
        const event = JSON.parse(m.data);
        if (Number.isInteger(event.id)) {
          last = event.id;
          item.li.dataset.lastEvent = String(last);
        }
        if (event.type === "job") {
          this.setState(item, event.job);
          if (FINAL.includes(event.job.state)) done();
        } else if (event.progress) {
          this.setProgress(item, event.progress);
        }
      };
      socket.onclose = () => {
        if (final || ws !== socket) return;
        mark("down");
        if (!poller) {
          poll();
          poller = setInterval(poll, POLL_MS);
        }
        const delay = Math.min(RECONNECT_FIRST_MS * 2 ** attempt, RECONNECT_MAX_MS);
        attempt += 1;
        retry = setTimeout(connect, delay);
      };
    };
    connect();
  }

  async results(job, item) {
    const id = job.id;
    const base = `/api/v1/jobs/${id}`;
    const link = (href, text, testid) => el("a", { href, "data-testid": testid, target: "_blank", rel: "noopener" }, text);
    const links = el("div", { class: "links" },
      link(`${base}/summary`, "summary.json", "job-summary"),
      link(`${base}/samples.csv`, item.kind === "sweep" ? "runs.csv" : "samples.csv", "job-csv"),
      link(`${base}/samples.json`, "samples.json", "job-json"));
    const summary = await api(`${base}/summary`);
    if (job.kind === "sweep" || item.kind === "sweep") {
      item.results.replaceChildren(links, this.plotPanel(id, summary), this.table(summary));
    } else {
      links.append(link(`rerun.html?job=${encodeURIComponent(id)}`, "Open in Rerun", "job-rerun"));
      const f = summary.final;
      const line = el("p", { class: "hint", "data-testid": "job-final" },
        `${summary.status} at t = ${fmt(summary.end_time_secs)} s: f_c = ${f.contact_force_n.map(fmt).join(", ")} N, φ0 = ${fmt(f.phi0_deg)}°, φ2 − φ1 = ${fmt(f.finger_angle_diff_deg)}°`);
      const figs = await api(`${base}/figures`).catch(() => ({ figures: [] }));
      const gallery = el("details", {}, el("summary", {}, `figures (${figs.figures.length})`),
        el("div", { class: "figures" }, ...figs.figures.map((fig) => el("a", { href: fig.href, target: "_blank", rel: "noopener" },
          el("img", { src: fig.href, alt: `${fig.name} of the job`, loading: "lazy" })))));
      item.results.replaceChildren(line, links, gallery);
    }
  }

  /**
   * The sweep's picture (`/jobs/{id}/plot.svg`, drawn by the server as `grasplab sweep plot`
   * draws it): x and optional y from the swept parameters, the value from the other columns.
   */
  plotPanel(id, summary) {
    const params = summary.parameters ?? [];
    const first = summary.runs?.[0];
    if (!first || params.length === 0) return el("p", { class: "hint" }, "nothing to plot");
    const skip = new Set(["index", ...params, "status", "error"]);
    const values = Object.keys(first).filter((k) => !skip.has(k));
    const option = (value, label = value) => el("option", { value }, label);
    const x = el("select", { "aria-label": "plot x", "data-testid": "plot-x" }, ...params.map((p) => option(p)));
    const y = el("select", { "aria-label": "plot y", "data-testid": "plot-y" }, option("", "— (a line)"), ...params.map((p) => option(p)));
    const value = el("select", { "aria-label": "plot value", "data-testid": "plot-value" }, ...values.map((v) => option(v)));
    value.value = values.includes("phi0_rad") ? "phi0_rad" : values[0];
    const img = el("img", { "data-testid": "sweep-plot", alt: "the sweep's final values", class: "sweep-plot" });
    const error = el("p", { class: "error", hidden: true, "data-testid": "plot-error" });
    const svgLink = el("a", { target: "_blank", rel: "noopener", "data-testid": "plot-svg" }, "plot.svg");
    const pngLink = el("a", { target: "_blank", rel: "noopener", "data-testid": "plot-png" }, "plot.png");
    let shown = null;
    const show = async () => {
      const q = new URLSearchParams({ x: x.value, value: value.value });
      if (y.value) q.set("y", y.value);
      const href = `/api/v1/jobs/${id}/plot.svg?${q}`;
      svgLink.href = href;
      pngLink.href = href.replace("/plot.svg?", "/plot.png?");
      const response = await fetch(href);
      if (!response.ok) {
        const body = await response.json().catch(() => null);
        const e = body?.error;
        error.textContent = !e ? `${response.status} ${response.statusText}`
          : e.field && !e.message.startsWith(e.field) ? `${e.field}: ${e.message}` : e.message;
        error.hidden = false;
        img.hidden = true;
        return;
      }
      const url = URL.createObjectURL(await response.blob());
      img.onload = () => {
        if (shown) URL.revokeObjectURL(shown);
        shown = url;
        img.dataset.query = q.toString();
      };
      img.src = url;
      error.hidden = true;
      img.hidden = false;
    };
    for (const s of [x, y, value]) s.addEventListener("change", show);
    show();
    return el("details", { open: true, class: "sweep-plot-panel" }, el("summary", {}, "plot"),
      el("div", { class: "row wrap" }, el("label", {}, "x", x), el("label", {}, "y", y), el("label", {}, "value", value)),
      error, img, el("div", { class: "links" }, svgLink, pngLink));
  }

  /** The sweep's per-run table (from its summary). */
  table(summary) {
    const params = summary.parameters ?? [];
    // Rows carry SI values (radians); the table shows angles in degrees.
    const shown = [["f_c_1_n", "f_c1 (N)", 1], ["f_c_2_n", "f_c2 (N)", 1], ["phi0_rad", "φ0 (deg)", DEG], ["phi2_minus_phi1_rad", "φ2 − φ1 (deg)", DEG]];
    const cols = [...["index", ...params, "status"].map((c) => [c, c, null]), ...shown];
    const head = el("tr", {}, ...cols.map(([, label]) => el("th", { scope: "col" }, label)));
    const cell = (r, [key, , scale]) => String(fmt(scale && Number.isFinite(r[key]) ? r[key] * scale : r[key]));
    const rows = summary.runs.map((r) => el("tr", { title: r.error ?? "" }, ...cols.map((c) => el("td", { "data-key": c[0] }, cell(r, c)))));
    return el("div", { class: "table-wrap" }, el("table", { "data-testid": "sweep-table" }, el("thead", {}, head), el("tbody", {}, ...rows)));
  }
}
