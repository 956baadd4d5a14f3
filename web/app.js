// The playground's wiring: loads the wasm core, holds the scenario and the current run (in the browser or on the server), drives playback frame by frame, and keeps the viewer, plots, timeline, readout, URL and controls in step.

import { loadCore, WasmRun } from "./wasm-run.js";
import { LiveRun } from "./live-run.js";
import { History } from "./history.js";
import { CONTOUR_POINTS, drawingColumns, poseOfRow, poseOfScene, stateOfRow } from "./geometry.js";
import { Viewer } from "./viewer.js";
import { Plots } from "./plots.js";
import { ScenarioForm } from "./controls.js";
import { Readout } from "./readout.js";
import { RunEvents, TimelineMarks } from "./events.js";
import { Jobs } from "./jobs.js";
import { LivePanel } from "./live-panel.js";
import { bindKeys } from "./keys.js";
import { download, linkFor, readUrl, writeUrl } from "./share.js";

const $ = (id) => document.getElementById(id);

/** Simulated time of one Step in the browser (s). */
const STEP_SECS = 0.01;
/** Longest wall-clock gap one frame makes up for (s): a hidden tab does not jump ahead. */
const MAX_FRAME_SECS = 0.1;
/** Plots and numbers are refreshed at most this often while playing (ms). */
const REFRESH_MS = 100;
/** Trail points drawn at most. */
const TRAIL_POINTS = 500;
const DEFAULT_PRESET = "fig7_shaping_90";

const app = {
  core: null,
  scenario: null, // the scenario shown (what a run starts from)
  preset: null, // its preset's name while unchanged
  mode: "wasm",
  run: null, // the WasmRun of the scenario (in server mode: geometry, validation, prediction)
  live: null, // the LiveRun in server mode
  history: null,
  events: new RunEvents(), // the run's health events, from either source
  dc: null, // which row entries are the state and the forces drawn
  tips: { version: -1, at: new Map() }, // fingertip centres of history rows, for the trails
  playing: false,
  speed: 1,
  cursor: null, // the time shown, or null to follow the latest sample
  fd: [[0, 4]], // f_d since each time [t, N]: the law's parameter, for the plot
  pred: null, // the predicted resting row, or an Error
  lastFrame: 0,
  lastRefresh: 0,
  dirty: true,
  trailsKey: "",
};

let viewer;
let plots;
let form;
let readout;
let marks;
let jobs;
let livePanel;

// ---------- scenario ----------

function presetScenario(name) {
  return JSON.parse(app.core.presetJson(name));
}

function sameAsPreset(scenario, name) {
  try {
    return !!name && JSON.stringify(presetScenario(name)) === JSON.stringify(scenario);
  } catch {
    return false;
  }
}

/**
 * Makes `scenario` (an object, or JSON text) the current one: a new run at t = 0, paused.
 * Returns false, showing sim-core's message, when it cannot be built; the previous run stays.
 */
function loadScenario(scenario, { preset = null, fit = false, fromForm = false } = {}) {
  const text = typeof scenario === "string" ? scenario : JSON.stringify(scenario);
  let run;
  try {
    run = new WasmRun(text);
  } catch (e) {
    form.showError(e.message ?? String(e));
    setStatus("error", "invalid scenario");
    return false;
  }
  const object = typeof scenario === "string" ? JSON.parse(scenario) : structuredClone(scenario);
  form.showError(null);
  stopEverything();
  app.run?.free();
  app.run = run;
  app.scenario = object;
  app.preset = preset ?? (sameAsPreset(object, app.preset) ? app.preset : null);
  app.dc = drawingColumns(run.columns, run.jointCounts);
  app.history = new History(run.columns.count);
  app.events.clear();
  app.cursor = null;
  app.fd = [[0, object.controller.f_d_n]];
  plots.setup(run.columns, { fdAt });
  refreshPrediction();
  if (!fromForm) form.show(object);
  $("scenario-json").value = JSON.stringify(object, null, 2);
  $("preset").value = app.preset ?? "";
  livePanel.sync(run.parameters() ?? lawParameters(object.controller));
  viewer.setPose(poseNow());
  if (fit) viewer.fit();
  writeUrl({ preset: app.preset, scenario: object, mode: app.mode });
  livePanel.say("");
  app.dirty = true;
  return true;
}

/** The law's parameters as the scenario states them (before `Sim.parameters` exists). */
function lawParameters(c) {
  return { law: c.law, f_d_n: c.f_d_n, kv: c.kv, gamma_s_deg: c.gamma_s_deg ?? null, sensor_error_deg: c.sensor?.angle_error_deg ?? null };
}

function refreshPrediction() {
  app.pred = app.run.predict();
  viewer.ghost = app.pred instanceof Error ? null : poseOfRow(drawSource(), app.dc, app.pred);
}

function fdAt(t) {
  let v = app.fd[0][1];
  for (const [from, fd] of app.fd) if (t >= from) v = fd;
  return v;
}

// ---------- playback ----------

function stopEverything() {
  app.playing = false;
  if (app.live) {
    app.live.free();
    app.live = null;
  }
}

function isServer() {
  return app.mode === "server";
}

async function play() {
  app.cursor = null;
  if (isServer()) {
    const live = app.live;
    if (!live || live.phase === "idle" || live.phase === "closed") await startLive();
    else if (live.phase === "paused") live.resume();
    else if (live.phase === "ended") {
      clearHistory();
      live.reset();
      live.resume();
    }
    app.playing = true;
  } else {
    if (!app.run.running) reset();
    app.playing = true;
    app.lastFrame = performance.now();
  }
  app.dirty = true;
}

function pause() {
  if (isServer()) app.live?.pause();
  app.playing = false;
  app.dirty = true;
}

function toggle() {
  if (app.playing) pause();
  else play();
}

async function step() {
  app.cursor = null;
  if (isServer()) {
    if (!app.live || app.live.phase === "idle" || app.live.phase === "closed") {
      await startLive();
      app.live.pause();
      app.playing = false;
      return;
    }
    if (app.live.phase === "running") app.live.pause();
    app.playing = false;
    if (app.live.phase !== "ended") app.live.step();
    return;
  }
  app.playing = false;
  advanceWasm(STEP_SECS);
}

function reset() {
  app.cursor = null;
  if (isServer()) {
    if (app.live && app.live.phase !== "closed" && app.live.phase !== "idle") {
      clearHistory();
      app.live.reset();
      app.run.reset();
      refreshPrediction();
    }
    return;
  }
  app.playing = false;
  app.run.reset();
  clearHistory();
  refreshPrediction();
  livePanel.sync(app.run.parameters() ?? lawParameters(app.scenario.controller));
}

function clearHistory() {
  app.history.clear();
  app.events.clear();
  app.fd = [[0, app.scenario.controller.f_d_n]];
  plots.reset();
  app.dirty = true;
}

function append(flat) {
  if (flat.length) {
    app.history.appendFlat(flat);
    app.dirty = true;
  }
}

/** The health events of the run in charge, `{list, suppressed}` (WasmRun.pullEvents, or the live session's). */
function showEvents(events) {
  app.events.replace(events);
  app.dirty = true;
}

/** Advances the run in the page by `span` (s): its new rows, its events if they changed. */
function advanceWasm(span) {
  append(app.run.advance(span));
  const events = app.run.pullEvents();
  if (events) showEvents(events);
}

function frame(now) {
  if (!isServer() && app.playing && app.run) {
    const dt = Math.min((now - app.lastFrame) / 1000, MAX_FRAME_SECS);
    const span = app.speed === "max" ? Infinity : dt * app.speed;
    advanceWasm(span);
    if (!app.run.running) {
      app.playing = false;
      app.dirty = true;
    }
  }
  app.lastFrame = now;
  if (app.dirty) render(now);
  requestAnimationFrame(frame);
}

// ---------- server mode ----------

async function startLive() {
  clearHistory();
  app.run.reset(); // the local copy (geometry, ghost) back to the scenario's law
  refreshPrediction();
  const live = new LiveRun(app.scenario, app.run.columns, {
    onStarted: (msg) => {
      if (app.live !== live) return;
      livePanel.sync(msg.law);
      livePanel.say(`server run started: ${msg.rate_hz} frames/s, ${msg.frame_sim_secs.toPrecision(3)} s of simulation per frame`);
    },
    onRow: (row) => {
      if (app.live !== live) return;
      app.history.appendFlat(row);
      app.dirty = true;
    },
    onAck: (msg) => {
      if (app.live !== live) return;
      if (msg.of === "set" && msg.parameters) {
        if (Number.isFinite(msg.parameters.f_d_n)) app.fd.push([msg.t, msg.parameters.f_d_n]);
        livePanel.describe(msg.parameters);
        // The ghost: the local copy of the scenario (at its start) takes the same change and
        // predicts the rest under the new law.
        if (live.lastChange) {
          try {
            app.run.set(live.lastChange);
            refreshPrediction();
          } catch {
            // the server accepted it; a local refusal only leaves the old ghost
          }
        }
      }
      if (msg.of === "pause" || msg.of === "step") app.playing = false;
      app.dirty = true;
    },
    onEvents: (events) => {
      if (app.live !== live) return;
      showEvents(events);
    },
    onEnded: () => {
      if (app.live !== live) return;
      app.playing = false;
      app.dirty = true;
    },
    onError: (error) => {
      const text = error.field && !error.message.startsWith(error.field) ? `${error.field}: ${error.message}` : error.message;
      if (error.field?.startsWith("scenario")) form.showError(text.replace(/^scenario\./, ""));
      else livePanel.say(text, true);
      app.dirty = true;
    },
    onClose: (e) => {
      if (app.live !== live) return;
      app.playing = false;
      if (e.code !== 1000) livePanel.say(`the live session closed (${e.code}${e.reason ? `: ${e.reason}` : ""})`, true);
      app.dirty = true;
    },
  });
  app.live = live;
  try {
    await live.start(app.speed);
  } catch (e) {
    livePanel.say(e.message, true);
    app.live = null;
    app.playing = false;
  }
}

function setMode(mode) {
  if (mode === app.mode) return;
  stopEverything();
  app.mode = mode;
  for (const r of document.querySelectorAll('input[name="mode"]')) r.checked = r.value === mode;
  if (app.run) {
    app.run.reset();
    clearHistory();
    refreshPrediction();
  }
  writeUrl({ preset: app.preset, scenario: app.scenario, mode });
  livePanel.say(mode === "server" ? "Server mode: Play starts a live session on the server (/api/v1/live)." : "");
  app.dirty = true;
}

// ---------- live parameters ----------

/** Sends a `set` (the live protocol's change object) to the run in charge. */
function applyLive(change) {
  if (isServer()) {
    if (!app.live || app.live.phase === "idle" || app.live.phase === "closed") {
      livePanel.say("start the server run first (Play), then change parameters live", true);
      return;
    }
    try {
      app.live.lastChange = change;
      app.live.set(change);
    } catch (e) {
      livePanel.say(e.message, true);
    }
    return;
  }
  try {
    const t = app.run.time();
    const p = app.run.set(change);
    app.lastSet = { t, parameters: p };
    if (Number.isFinite(p.f_d_n) && p.f_d_n !== fdAt(t)) app.fd.push([t, p.f_d_n]);
    livePanel.describe(p);
    refreshPrediction();
    app.dirty = true;
  } catch (e) {
    livePanel.say(e.message ?? String(e), true);
  }
}

// ---------- drawing ----------

function shownRow() {
  const h = app.history;
  if (h && h.length) {
    const k = app.cursor === null ? h.length - 1 : h.indexAt(app.cursor);
    return { row: h.row(k), index: k };
  }
  return { row: app.run.currentRow(), index: -1 };
}

/**
 * What draws a row: wasm's scene of the row's state, from the live session's Geometry (built
 * from the scenario the server echoed) in server mode once it started, else from the page's
 * Sim of the same scenario. One path for both run sources.
 */
function drawSource() {
  return (isServer() && app.live?.geometry) || app.run;
}

function poseNow() {
  return poseOfRow(drawSource(), app.dc, shownRow().row);
}

/** The fingertip centres of history row `k` (wasm's), kept while the history keeps its rows. */
function tipsAt(k) {
  const h = app.history;
  if (app.tips.version !== h.version) app.tips = { version: h.version, at: new Map() };
  let tips = app.tips.at.get(k);
  if (!tips) {
    tips = poseOfRow(drawSource(), app.dc, h.row(k), 3).tips;
    app.tips.at.set(k, tips);
  }
  return tips;
}

function trails(index) {
  const h = app.history;
  const key = `${h.version}:${index}:${h.length}`;
  if (key === app.trailsKey) return viewer.trails;
  app.trailsKey = key;
  const last = index < 0 ? h.length - 1 : index;
  const every = Math.max(1, Math.ceil((last + 1) / TRAIL_POINTS));
  const tips = [[], []];
  const object = [];
  for (let k = 0; k <= last; k += every) {
    const [t1, t2] = tipsAt(k);
    tips[0].push(t1);
    tips[1].push(t2);
    object.push([h.cols[app.dc.x[app.dc.x.length - 3]][k], h.cols[app.dc.x[app.dc.x.length - 2]][k]]);
  }
  return { tips, object };
}

function runInfo(row) {
  const h = app.history;
  const t = row[0];
  if (isServer()) {
    const live = app.live;
    const status = !live ? "ready" : live.phase === "ended" ? live.endStatus : live.phase === "idle" ? "ready" : live.phase;
    const hash = live?.summary?.trajectory_hash ?? null;
    const note = live
      ? `Server: ${live.frames} frames at ${live.started?.rate_hz ?? "…"} Hz${live.dropped ? `, ${live.dropped} coalesced` : ""}; ${hash ? "the hash covers the frames" : "live frames have no trajectory hash (a batch job's summary has one)"}.`
      : "Server mode: press Play to start a live session.";
    return { status, t, samples: h.length, hash, note };
  }
  const run = app.run;
  let status = run.status();
  if (status === "running" && run.sampleCount() === 0) status = "ready";
  else if (status === "running" && !app.playing) status = "paused";
  const stop = run.stopTime();
  const note = stop !== undefined ? `Stopped: ${run.status().replace(/_/g, " ")} at t = ${stop.toFixed(4)} s.` : "";
  return { status, t, samples: run.sampleCount(), hash: run.hash(), note };
}

function setStatus(state, text) {
  const pill = $("status-pill");
  pill.dataset.state = state;
  pill.textContent = text;
}

function render(now = performance.now()) {
  const { row, index } = shownRow();
  viewer.editable = !app.playing;
  viewer.trails = viewer.layers.trails && app.history.length ? trails(index) : null;
  viewer.setPose(poseOfRow(drawSource(), app.dc, row));
  const h = app.history;
  const t0 = h.length ? h.cols[0][0] : 0;
  const t1 = h.length ? h.cols[0][h.length - 1] : 0;
  const tl = $("timeline");
  tl.min = String(t0);
  tl.max = String(t1);
  if (document.activeElement !== tl || app.cursor === null) tl.value = String(row[0]);
  tl.setAttribute("aria-valuetext", `t = ${row[0].toFixed(3)} s`);
  marks.show(app.events, t0, t1);
  const duration = app.scenario.duration_secs;
  $("time").textContent = `t = ${row[0].toFixed(3)} s / ${duration} s`;
  const g = (name) => row[app.run.columns.i(name)] * (180 / Math.PI);
  $("hud").textContent = `t = ${row[0].toFixed(3)} s · α = ${g("alpha_rad").toFixed(3)}° · φ0 = ${g("phi0_rad").toFixed(3)}°`;
  $("follow").disabled = app.cursor === null;
  const info = runInfo(row);
  const running = app.playing;
  $("play").textContent = running ? "❚❚ Pause" : "▶ Play";
  $("play").setAttribute("aria-pressed", String(running));
  const stateName = info.status === "finished" ? "finished" : info.status === "running" ? "running" : ["ready", "paused", "connecting"].includes(info.status) ? "idle" : "stopped";
  setStatus(stateName, `${isServer() ? "server · " : ""}${info.status.replace(/_/g, " ")} · ${app.cursor === null ? "" : "viewing "}t = ${row[0].toFixed(3)} s`);
  const refreshDue = !running || now - app.lastRefresh > REFRESH_MS;
  if (refreshDue) {
    app.lastRefresh = now;
    plots.update(h);
    plots.setCursor(app.cursor === null ? null : row[0], index);
    // Server frames are rows of the same scenario: the local core checks them too (after a
    // live change of f_d, against the new f_d at every time).
    readout.show(app.run.columns, row, info, app.run.checks(row), app.pred);
    readout.showEvents(app.events);
    document.body.dataset.runStatus = info.status;
  }
  app.dirty = running || !refreshDue;
}

// ---------- dragging the initial pose ----------

let dragPreview = null;
let dragPending = null;

function draggedScenario(p) {
  const s = structuredClone(app.scenario);
  const o = s.initial.object;
  o.x_m = +p.x.toFixed(6);
  o.y_m = +p.y.toFixed(6);
  if ("theta_rad" in o) o.theta_rad = +p.theta.toFixed(6);
  else o.theta_deg = +((p.theta * 180) / Math.PI).toFixed(3);
  return s;
}

/** The object's world outline at the dragged pose `p` (wasm's contour there, the fingers as shown). */
function outlineAt(p) {
  const s = stateOfRow(app.dc, shownRow().row);
  s.x.set([p.x, p.y, p.theta], s.x.length - 3);
  try {
    return poseOfScene(app.run.sceneOf(s.t, s.x, null, CONTOUR_POINTS)).contour;
  } catch {
    return null;
  }
}

function onDrag(p, done) {
  if (app.playing) pause();
  if (done) {
    dragPreview?.free();
    dragPreview = null;
    dragPending = null;
    if (!loadScenario(draggedScenario(p))) viewer.setPose(poseNow());
    return;
  }
  if (dragPending) {
    dragPending = p;
    return;
  }
  dragPending = p;
  requestAnimationFrame(() => {
    const q = dragPending;
    dragPending = null;
    if (!q) return;
    try {
      const run = new WasmRun(JSON.stringify(draggedScenario(q)));
      dragPreview?.free();
      dragPreview = run;
      form.showError(null);
      viewer.pose = poseOfRow(run, drawingColumns(run.columns, run.jointCounts), run.currentRow());
      viewer.draw();
    } catch (e) {
      form.showError(e.message ?? String(e));
    }
  });
}

// ---------- wiring ----------

function bind() {
  $("preset").addEventListener("change", (e) => {
    if (e.target.value) loadScenario(presetScenario(e.target.value), { preset: e.target.value, fit: true });
  });
  for (const r of document.querySelectorAll('input[name="mode"]')) r.addEventListener("change", () => r.checked && setMode(r.value));
  $("play").addEventListener("click", toggle);
  $("step").addEventListener("click", step);
  $("reset").addEventListener("click", reset);
  $("speed").addEventListener("change", (e) => {
    app.speed = e.target.value === "max" ? "max" : Number(e.target.value);
    if (isServer() && app.live && app.live.phase !== "closed") livePanel.say("The server run keeps its speed; the new one applies at the next start (Reset or another preset).");
  });
  $("timeline").addEventListener("input", (e) => {
    const t = Number(e.target.value);
    app.cursor = t >= Number(e.target.max) ? null : t;
    app.dirty = true;
    render();
  });
  $("follow").addEventListener("click", () => {
    app.cursor = null;
    app.dirty = true;
    render();
  });
  $("zoom-in").addEventListener("click", () => viewer.zoom(1.25));
  $("zoom-out").addEventListener("click", () => viewer.zoom(0.8));
  $("zoom-fit").addEventListener("click", () => viewer.fit());
  for (const c of document.querySelectorAll("[data-layer]")) {
    c.addEventListener("change", () => {
      viewer.layers[c.dataset.layer] = c.checked;
      app.trailsKey = "";
      app.dirty = true;
      render();
    });
  }
  $("force-scale").addEventListener("input", (e) => {
    const v = Number(e.target.value);
    if (v > 0) {
      viewer.forceScale = v / 1000;
      viewer.draw();
    }
  });
  // JSON, share, export
  $("json-apply").addEventListener("click", () => loadScenario($("scenario-json").value, { fit: true }));
  $("copy-link").addEventListener("click", async () => {
    const href = linkFor({ preset: app.preset, scenario: app.scenario, mode: app.mode });
    try {
      await navigator.clipboard.writeText(href);
      $("share-message").textContent = "Link copied: it reproduces this scenario.";
    } catch {
      $("share-message").textContent = href;
    }
  });
  $("export-csv").addEventListener("click", () => {
    download(`${app.scenario.name}-samples.csv`, app.history.toCsv(app.run.columns.names), "text/csv");
  });
  $("export-json").addEventListener("click", () => {
    download(`${app.scenario.name}.json`, `${JSON.stringify(app.scenario, null, 2)}\n`, "application/json");
  });
  $("import-json").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (file) loadScenario(await file.text(), { fit: true });
    e.target.value = "";
  });
  const latest = () => app.history.cols[0][app.history.length - 1];
  bindKeys({
    toggle,
    right: () => (app.cursor !== null ? (app.cursor = Math.min(app.cursor + 0.1, latest())) : step()),
    left: () => {
      if (app.history.length) app.cursor = Math.max((app.cursor ?? latest()) - 0.1, app.history.cols[0][0]);
    },
    home: () => {
      if (app.history.length) app.cursor = app.history.cols[0][0];
    },
    end: () => {
      app.cursor = null;
    },
    reset,
    fit: () => viewer.fit(),
    zoomIn: () => viewer.zoom(1.25),
    zoomOut: () => viewer.zoom(0.8),
    after: () => {
      app.dirty = true;
      render();
    },
  });
}

/** Shows the time `t` (s) of the history, or the latest sample from its end on. */
function scrubTo(t) {
  const h = app.history;
  app.cursor = h.length && t < h.cols[0][h.length - 1] ? Math.max(t, h.cols[0][0]) : null;
  app.dirty = true;
  render();
}

async function main() {
  viewer = new Viewer($("viewer-canvas"), { onDrag, outlineAt });
  plots = new Plots($("plots"), { onScrub: scrubTo });
  readout = new Readout($("readout"));
  marks = new TimelineMarks($("event-marks"), scrubTo);
  livePanel = new LivePanel(applyLive);
  form = new ScenarioForm($("scenario-form"), $("scenario-error"), (s) => {
    clearTimeout(app.formTimer);
    app.formTimer = setTimeout(() => loadScenario(s, { fromForm: true }), 120);
  }, $("viewer-message"));
  // Where a new centred shape goes: midway between the fingertips at the start, touching both.
  form.placeHint = () => {
    const row = app.history.length ? app.history.row(0) : app.run.currentRow();
    const pose = poseOfRow(drawSource(), app.dc, row, 3);
    const [t1, t2] = pose.tips;
    const size = Math.hypot(t2[0] - t1[0], t2[1] - t1[1]) / 2 - pose.r;
    return { x: (t1[0] + t2[0]) / 2, y: (t1[1] + t2[1]) / 2, size };
  };
  try {
    app.core = await loadCore();
  } catch (e) {
    setStatus("error", "the wasm core did not load");
    $("readout").textContent = `The wasm core did not load (${e.message}). Build it with scripts/build-wasm.sh.`;
    return;
  }
  const select = $("preset");
  select.replaceChildren(new Option("— edited scenario —", ""), ...app.core.presets.map((n) => new Option(n, n)));
  jobs = new Jobs(
    { list: $("jobs"), editor: $("sweep-editor"), error: $("jobs-error"), submitRun: $("submit-run") },
    { getScenario: () => structuredClone(app.scenario), getPreset: () => app.preset },
  );
  bind();
  const asked = readUrl();
  if (asked.mode) setModeQuiet(asked.mode);
  let loaded = false;
  let refused = asked.error ?? null;
  if (asked.scenarioText) {
    loaded = loadScenario(asked.scenarioText, { fit: true });
    if (!loaded) refused = `the link's scenario was refused — ${$("scenario-error").textContent}`;
  } else if (asked.preset) {
    if (app.core.presets.includes(asked.preset)) loaded = loadScenario(presetScenario(asked.preset), { preset: asked.preset, fit: true });
    else refused = `preset: no preset called "${asked.preset}"`;
  }
  if (!loaded) loadScenario(presetScenario(DEFAULT_PRESET), { preset: DEFAULT_PRESET, fit: true });
  if (refused) form.showError(refused);
  requestAnimationFrame((t) => {
    app.lastFrame = t;
    frame(t);
  });
  window.grasplab = { app, viewer, plots, play, pause, step, reset, setMode, loadScenario, scrubTo };
  document.body.dataset.ready = "true";
}

function setModeQuiet(mode) {
  app.mode = mode;
  for (const r of document.querySelectorAll('input[name="mode"]')) r.checked = r.value === mode;
}

main();
