// The three controllers side by side: one click makes sim-core's comparison of the page's scenario (wasm's `comparisonScenarios`: the proposed law with the chosen γs, the tactile law [24] with the chosen sensor error, the estimator law [23]; same object, hand and initial state), runs the three Sims in lock step (each frame advances every running one by the same simulated time), draws each in its pane with its status and, for a run that stops, its health event (what, which finger, when, and a mark at that finger's contact), and overlays their φ0, ΔN and finger shaping (compare-plots.js). Exports through export.js. No physics here.

import { comparedLaws, comparisonScenarios, comparisonSweep } from "./pkg/grasplab_wasm.js";
import { WasmRun } from "./wasm-run.js";
import { History } from "./history.js";
import { boundsOf, drawingColumns, poseOfRow } from "./geometry.js";
import { Painter } from "./painter.js";
import { eventLabel } from "./events.js";
import { el } from "./controls.js";
import { ComparePlots } from "./compare-plots.js";
import { downloadCsv, downloadSet, panesPng } from "./export.js";
import { download } from "./share.js";

/** How each law is named and coloured. */
export const LAWS = {
  shaping: { name: "Proposed (shaping)", short: "proposed", color: "#2d8a6e" },
  tactile: { name: "Tactile [24]", short: "[24]", color: "#c0392b" },
  estimator: { name: "Estimator [23]", short: "[23]", color: "#7d3c98" },
};

/** Simulated time of one lock step at speed "max" (s), and the wall time a frame may spend. */
const MAX_PIECE_SECS = 0.02;
const MAX_FRAME_BUDGET_MS = 14;
/** Longest wall-clock gap one frame makes up for (s). */
const MAX_FRAME_SECS = 0.1;
/** Panes and plots are redrawn at most this often while running (ms). */
const REFRESH_MS = 100;

/** A pane's painter: the pose, and a ring at the contact of the finger a stop names. */
class PanePainter extends Painter {
  constructor(canvas) {
    super(canvas);
    this.layers = { ...this.layers, angles: false, labels: false };
    this.editable = false;
    this.mark = null; // the contact point where the run stopped
    this.framed = null; // the pose the view was fitted to, fitted again when the pane resizes
    new ResizeObserver(() => {
      if (this.framed) this.fitTo(this.framed);
      this.resize();
    }).observe(canvas);
  }

  paint() {
    super.paint();
    if (!this.mark) return;
    const [x, y] = this.toScreen(this.mark);
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = "#d62728";
    ctx.lineWidth = 2.5;
    ctx.beginPath();
    ctx.arc(x, y, 9, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.restore();
  }

  setPose(pose) {
    this.pose = pose;
    this.draw();
  }

  /** The force legend only where it does not run into the scale bar (a pane 320 px wide or more). */
  drawForceLegend() {
    if (this.width >= 320) super.drawForceLegend();
  }

  /** Frames the initial pose with room for the object to move by a quarter of its size each way (a
   * grasp lifts or drops it), so no pane loses it during the run. */
  fitTo(pose) {
    this.framed = pose;
    const xs = pose.contour.map((p) => p[0]);
    const ys = pose.contour.map((p) => p[1]);
    const reach = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys)) / 4;
    const tight = boundsOf(pose);
    const b = [tight[0] - reach, tight[1] - reach, tight[2] + reach, tight[3] + reach];
    const w = Math.max(b[2] - b[0], 1e-4);
    const h = Math.max(b[3] - b[1], 1e-4);
    this.view.scale = Math.min(this.width / (w * 1.2), (this.height - 40) / (h * 1.1));
    this.view.cx = (b[0] + b[2]) / 2;
    this.view.cy = (b[1] + b[3]) / 2 - 20 / this.view.scale;
  }
}

const num = (input) => (input.value.trim() === "" ? null : Number(input.value));

export class Compare {
  /** `controls`: where the inputs go; `view`: the section of panes and plots; `getScenario()`:
   * the page's scenario; `onStart()`: called when a comparison starts (the page pauses). */
  constructor({ controls, view, getScenario, onStart }) {
    this.view = view;
    this.getScenario = getScenario;
    this.onStart = onStart;
    this.runs = [];
    this.playing = false;
    const input = (id, value, attrs = {}) => el("input", { type: "number", step: "any", id, "data-testid": id, value, ...attrs });
    this.inputs = {
      gamma: input("compare-gamma", "", { placeholder: "the scenario's, or 90" }),
      e1: input("compare-e1", "5"),
      e2: input("compare-e2", "-5"),
    };
    this.speed = el("select", { id: "compare-speed", "data-testid": "compare-speed" }, ...["1", "2", "5", "max"].map((v) => new Option(v === "max" ? "max" : `${v}×`, v, false, v === "5")));
    this.button = el("button", { type: "button", class: "primary", "data-testid": "compare-run", onclick: () => this.start() }, "Run the three side by side");
    this.pngButton = el("button", { type: "button", "data-testid": "compare-png", disabled: true, onclick: () => this.exportPng() }, "PNG of the panes");
    this.jsonButton = el("button", { type: "button", "data-testid": "compare-json", disabled: true, onclick: () => this.exportSet() }, "Scenario set JSON");
    this.message = el("p", { class: "error", "data-testid": "compare-error", role: "alert", hidden: true });
    controls.replaceChildren(
      el("p", { class: "hint" }, "The proposed law, the tactile law [24] and the estimator law [23] on the scenario's object and initial state, advanced in lock step."),
      el("div", { class: "grid3" },
        el("label", {}, "γs (deg)", this.inputs.gamma),
        el("label", {}, "[24] error e₁ (deg)", this.inputs.e1),
        el("label", {}, "[24] error e₂ (deg)", this.inputs.e2),
      ),
      el("div", { class: "row wrap" }, el("label", { class: "speed" }, "Speed", this.speed), this.button),
      el("div", { class: "row wrap" }, this.pngButton, this.jsonButton),
      this.message,
    );
  }

  say(text) {
    this.message.hidden = !text;
    this.message.textContent = text ?? "";
  }

  /** The options of sim-core's comparison from the inputs (an empty γs: the scenario's). */
  config() {
    const out = {};
    const g = num(this.inputs.gamma);
    if (g !== null) out.gamma_s_deg = g;
    const e = [num(this.inputs.e1), num(this.inputs.e2)];
    if (e[0] !== null || e[1] !== null) out.sensor_error_deg = e.map((v) => v ?? 0);
    return out;
  }

  /** Starts the three runs from the page's scenario; false (and the message) when refused. */
  start() {
    const scenario = this.getScenario();
    const text = JSON.stringify(scenario);
    const config = JSON.stringify(this.config());
    let texts;
    let runs;
    try {
      texts = comparisonScenarios(text, config);
      this.sweep = comparisonSweep(text, config);
      runs = texts.map((t) => new WasmRun(t));
    } catch (e) {
      this.say(e.message ?? String(e));
      return false;
    }
    this.say(null);
    this.onStart?.();
    this.stop();
    this.name = scenario.name;
    this.scenarios = texts.map((t) => JSON.parse(t));
    const laws = comparedLaws();
    this.runs = runs.map((run, i) => this.pane(laws[i], run));
    this.view.hidden = false;
    this.paneBox.replaceChildren(...this.runs.map((r) => r.figure));
    this.plots = new ComparePlots(this.plotBox, this.runs);
    for (const r of this.runs) {
      r.painter.resize();
      r.painter.fitTo(poseOfRow(r.run, r.dc, r.run.currentRow()));
    }
    this.pngButton.disabled = false;
    this.jsonButton.disabled = false;
    this.view.dataset.state = "running";
    this.playing = true;
    this.simTime = 0;
    this.lastRefresh = 0;
    this.render();
    this.view.scrollIntoView({ block: "nearest" });
    this.last = performance.now();
    requestAnimationFrame((t) => this.frame(t));
    return true;
  }

  /** Builds the pane of one law's run. */
  pane(law, run) {
    const info = LAWS[law] ?? { name: law, short: law, color: "#555" };
    const canvas = el("canvas", { class: "compare-canvas", role: "img", "aria-label": `${info.name}: the fingers and the object` });
    const status = el("p", { class: "compare-status", "data-testid": "compare-status" });
    const event = el("p", { class: "compare-event", "data-testid": "compare-event", role: "status", hidden: true });
    const r = { law, run, ...info, history: new History(run.columns.count), dc: drawingColumns(run.columns, run.jointCounts), events: { list: [], suppressed: {} } };
    const csv = el("button", { type: "button", "data-testid": "compare-csv", "data-law": law, onclick: () => downloadCsv(`${this.name}-${law}-samples.csv`, r.history, run.columns.names) }, "Samples CSV");
    r.figure = el("figure", { class: "compare-pane", "data-testid": "compare-pane", "data-law": law, style: `--law: ${info.color}` },
      el("figcaption", {}, el("strong", {}, info.name), csv), canvas, status, event);
    r.painter = new PanePainter(canvas);
    r.statusEl = status;
    r.eventEl = event;
    return r;
  }

  /** The section's parts (built once). */
  get paneBox() {
    this.ensureView();
    return this.view.querySelector(".compare-panes");
  }

  get plotBox() {
    this.ensureView();
    return this.view.querySelector(".compare-plots");
  }

  ensureView() {
    if (this.view.querySelector(".compare-panes")) return;
    this.view.replaceChildren(
      el("h2", {}, "The three controllers side by side"),
      el("div", { class: "compare-panes" }),
      el("div", { class: "compare-plots" }),
    );
  }

  stop() {
    this.playing = false;
    this.plots?.destroy();
    this.plots = null;
    for (const r of this.runs) r.run.free();
    this.runs = [];
    this.paneBox.replaceChildren();
  }

  get running() {
    return this.runs.some((r) => r.run.running);
  }

  /** Advances every running run by `span` simulated seconds. */
  advanceAll(span) {
    for (const r of this.runs) {
      if (!r.run.running) continue;
      for (const { rows, first } of r.run.advance(span)) r.history.appendRows(rows, { first });
      const events = r.run.pullEvents();
      if (events) r.events = events;
    }
    this.simTime += span;
  }

  frame(now) {
    if (!this.playing) return;
    const speed = this.speed.value;
    if (speed === "max") {
      const start = performance.now();
      do this.advanceAll(MAX_PIECE_SECS);
      while (this.running && performance.now() - start < MAX_FRAME_BUDGET_MS);
    } else {
      this.advanceAll(Math.min((now - this.last) / 1000, MAX_FRAME_SECS) * Number(speed));
    }
    this.last = now;
    if (!this.running) {
      this.playing = false;
      this.render();
      this.view.dataset.state = "done";
      return;
    }
    if (now - this.lastRefresh > REFRESH_MS) {
      this.lastRefresh = now;
      this.render();
    }
    requestAnimationFrame((t) => this.frame(t));
  }

  render() {
    for (const r of this.runs) {
      const h = r.history;
      const row = h.length ? h.row(h.length - 1) : r.run.currentRow();
      const pose = poseOfRow(r.run, r.dc, row);
      const stop = r.events.list.find((e) => e.action === "stop");
      r.painter.mark = stop?.finger ? pose.contacts[stop.finger - 1] : null;
      r.painter.setPose(pose);
      const status = r.run.status();
      const recorded = r.events.list.filter((e) => e.action === "record").length;
      r.statusEl.textContent = `${status.replace(/_/g, " ")} · t = ${row[0].toFixed(3)} s · ${r.run.sampleCount()} samples${recorded ? ` · ${recorded} recorded event${recorded > 1 ? "s" : ""}` : ""}`;
      Object.assign(r.figure.dataset, { status, hash: r.run.hash(), samples: String(r.run.sampleCount()), time: String(row[0]) });
      r.eventEl.hidden = !stop;
      r.eventEl.textContent = stop ? eventLabel(stop) : "";
    }
    this.plots?.update();
  }

  /** The caption lines of a pane, for the PNG. */
  captionOf(r) {
    return [r.name, r.statusEl.textContent, r.eventEl.hidden ? "" : r.eventEl.textContent, `trajectory hash ${r.run.hash()}`].filter(Boolean);
  }

  async exportPng() {
    for (const r of this.runs) r.painter.paint();
    const blob = await panesPng({
      title: `${this.name}: the three controllers side by side`,
      panes: this.runs.map((r) => ({ canvas: r.painter.canvas, color: r.color, lines: this.captionOf(r) })),
      plots: this.plots.images(),
    });
    download(`${this.name}-comparison.png`, blob);
  }

  exportSet() {
    downloadSet(`${this.name}-comparison.json`, this.sweep);
  }
}
