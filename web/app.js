// The playground's state and playback: loads the wasm core, holds the scenario and the current run (in the browser or on the server), drives playback frame by frame, and keeps the viewer, plots, timeline, readout, URL and controls in step (the controls are bound in wiring.js, the poses drawn come from drawing.js).

import { loadCore, WasmRun } from "./wasm-run.js";
import { LiveRun } from "./live-run.js";
import { History } from "./history.js";
import { drawingColumns, poseOfRow } from "./geometry.js";
import { outlineAt, placeHint, poseAt, shownRow, trailsOf } from "./drawing.js";
import { Viewer } from "./viewer.js";
import { Plots } from "./plots.js";
import { ScenarioForm } from "./controls.js";
import { Readout } from "./readout.js";
import { RunEvents, TimelineMarks } from "./events.js";
import { Jobs } from "./jobs.js";
import { bindTokenInput } from "./token.js";
import { LivePanel } from "./live-panel.js";
import { readUrl, writeUrl } from "./share.js";
import { bindControls } from "./wiring.js";
import { ShapePanel } from "./shape-panel.js";
import { Compare } from "./compare.js";

const $ = (id) => document.getElementById(id);

/** Simulated time of one Step in the browser (s). */
const STEP_SECS = 0.01;
/** Longest wall-clock gap one frame makes up for (s): a hidden tab does not jump ahead. */
const MAX_FRAME_SECS = 0.1;
/** Plots and numbers are refreshed at most this often while playing (ms). */
const REFRESH_MS = 100;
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
let compare;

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
  plots.setup(run.columns);
  refreshPrediction();
  if (!fromForm) form.show(object);
  $("scenario-json").value = JSON.stringify(object, null, 2);
  $("preset").value = app.preset ?? "";
  livePanel.sync(run.parameters() ?? lawParameters(object.controller));
  viewer.setPose(poseAt(app));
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
  viewer.ghost = app.pred instanceof Error ? null : poseAt(app, app.pred);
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
  plots.reset();
  app.dirty = true;
}

/** Appends the wasm run's pieces of rows (`WasmRun.advance`). */
function append(pieces) {
  for (const { rows, first } of pieces) {
    if (app.history.appendRows(rows, { first })) app.dirty = true;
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
  app.run.reset(); // the local copy (ghost, checks; it draws until the session starts) back to the scenario's law
  refreshPrediction();
  const live = new LiveRun(app.scenario, app.run.columns, {
    onStarted: (msg) => {
      if (app.live !== live) return;
      livePanel.sync(msg.law);
      livePanel.say(`server run started: ${msg.rate_hz} frames/s, ${msg.frame_sim_secs.toPrecision(3)} s of simulation per frame`);
    },
    onRows: (rows, layout) => {
      if (app.live !== live) return;
      if (app.history.appendRows(rows, layout)) app.dirty = true;
    },
    onAck: (msg) => {
      if (app.live !== live) return;
      if (msg.of === "set" && msg.parameters) {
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
  if (app.live && app.live !== live) app.live.free(); // a closed session's socket and geometry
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
    livePanel.describe(p);
    refreshPrediction();
    app.dirty = true;
  } catch (e) {
    livePanel.say(e.message ?? String(e), true);
  }
}

function runInfo(row) {
  const h = app.history;
  const t = row[0];
  if (isServer()) {
    const live = app.live;
    const status = !live ? "ready" : live.phase === "ended" ? live.endStatus : live.phase === "idle" ? "ready" : live.phase;
    const hash = live?.summary?.trajectory_hash ?? null;
    const note = live
      ? `Server: ${live.samples} samples in ${live.frames} frames at ${live.started?.rate_hz ?? "…"} Hz${live.missed ? `, ${live.missed} missed (the page fell behind)` : ""}; ${hash ? "the hash covers every sample" : "the hash comes with the run's end"}.`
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
  const { row, index } = shownRow(app);
  viewer.editable = !app.playing;
  viewer.trails = viewer.layers.trails && app.history.length ? trailsOf(app, index, viewer.trails) : null;
  viewer.setPose(poseAt(app, row));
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

function onDrag(p, done) {
  if (app.playing) pause();
  if (done) {
    dragPreview?.free();
    dragPreview = null;
    dragPending = null;
    if (!loadScenario(draggedScenario(p))) viewer.setPose(poseAt(app));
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

/** Shows the time `t` (s) of the history, or the latest sample from its end on. */
function scrubTo(t) {
  const h = app.history;
  app.cursor = h.length && t < h.cols[0][h.length - 1] ? Math.max(t, h.cols[0][0]) : null;
  app.dirty = true;
  render();
}

async function main() {
  viewer = new Viewer($("viewer-canvas"), { onDrag, outlineAt: (p) => outlineAt(app, p) });
  plots = new Plots($("plots"), { onScrub: scrubTo });
  readout = new Readout($("readout"));
  marks = new TimelineMarks($("event-marks"), scrubTo);
  livePanel = new LivePanel(applyLive);
  form = new ScenarioForm($("scenario-form"), $("scenario-error"), (s) => {
    clearTimeout(app.formTimer);
    app.formTimer = setTimeout(() => loadScenario(s, { fromForm: true }), 120);
  }, $("viewer-message"));
  form.placeHint = () => placeHint(app);
  try {
    app.core = await loadCore();
  } catch (e) {
    setStatus("error", "the wasm core did not load");
    $("readout").textContent = `The wasm core did not load (${e.message}). Build it with scripts/build-wasm.sh.`;
    return;
  }
  const select = $("preset");
  select.replaceChildren(new Option("— edited scenario —", ""), ...app.core.presets.map((n) => new Option(n, n)));
  bindTokenInput($("server-token"));
  jobs = new Jobs(
    { list: $("jobs"), editor: $("sweep-editor"), error: $("jobs-error"), submitRun: $("submit-run") },
    { getScenario: () => structuredClone(app.scenario), getPreset: () => app.preset },
  );
  new ShapePanel($("panel-shape"), { getScenario: () => structuredClone(app.scenario), useScenario: (s) => loadScenario(s, { fit: true }) });
  compare = new Compare({ controls: $("compare-controls"), view: $("compare"), getScenario: () => structuredClone(app.scenario), onStart: pause });
  bindControls({ app, viewer, livePanel, loadScenario, presetScenario, setMode, toggle, step, reset, render, isServer });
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
  window.grasplab = { app, viewer, plots, compare, play, pause, step, reset, setMode, loadScenario, scrubTo };
  document.body.dataset.ready = "true";
}

function setModeQuiet(mode) {
  app.mode = mode;
  for (const r of document.querySelectorAll('input[name="mode"]')) r.checked = r.value === mode;
}

main();
