// A run in the browser: grasplab-wasm's Sim for one scenario, advanced by frames of wall-clock time × speed; hands its new sample rows and its health events to the app, and the scene of any state of the scenario to the drawing. All numbers are sim-core's. The Sim keeps only a transfer buffer of rows (the page's History is their one store): it is advanced in pieces the buffer holds, and its new rows are taken after each.

import init, { Sim, presets, presetJson } from "./pkg/grasplab_wasm.js";
import { Columns } from "./columns.js";

let ready = null;

/** Loads the wasm module once; returns the preset names and `presetJson`. */
export async function loadCore() {
  ready ??= init();
  await ready;
  return { presets: presets(), presetJson };
}

/** Longest wall-clock time one frame may spend simulating at speed "max" (ms). */
const MAX_FRAME_BUDGET_MS = 14;

/** Sample rows the Sim keeps between two pulls; a piece of an advance makes at most half. */
export const TRANSFER_ROWS = 8192;

export class WasmRun {
  /** Builds and starts `scenarioText` (throws sim-core's error, field path first). */
  constructor(scenarioText) {
    this.sim = new Sim(scenarioText);
    this.kind = "wasm";
    this.columns = new Columns(JSON.parse(this.sim.columnTable()));
    this.jointCounts = Array.from(this.sim.jointCounts());
    this.pulled = 0;
    this.missed = 0;
    // The time the page has reached (s). sim-core takes whole integrator steps, so the run may
    // be ahead of it by up to a step (0.1 s once dopri5_rodas4 has switched); the page takes the
    // samples up to its own time, and advances from it, so playback keeps its speed.
    this.shownSecs = 0;
    this.interval = this.sim.sampleInterval();
    this.width = this.sim.columnCount();
    this.sim.setHistoryLimit(TRANSFER_ROWS);
    this.pieceSecs = (TRANSFER_ROWS / 2) * this.sim.sampleInterval();
    this.canSet = typeof this.sim.set === "function";
    this.hasEvents = typeof this.sim.events === "function";
    this.forgetEvents();
  }

  forgetEvents() {
    this.eventsSeen = 0;
    this.suppressedSeen = "{}";
  }

  /** sim-core's health events `{list, suppressed}` (as the live session's), when they changed
   * since the last call; else null. */
  pullEvents() {
    if (!this.hasEvents) return null;
    const n = this.sim.eventCount();
    const suppressed = this.sim.eventsSuppressed();
    if (n === this.eventsSeen && suppressed === this.suppressedSeen) return null;
    this.eventsSeen = n;
    this.suppressedSeen = suppressed;
    return { list: JSON.parse(this.sim.events()), suppressed: JSON.parse(suppressed) };
  }

  /** wasm's flat scene of any state of this scenario (`Sim.sceneOf`: the state `x`, the
   * contact forces `[f1 f2 λ1 λ2]`), for geometry.js. */
  sceneOf(t, x, forces, contourPoints) {
    return this.sim.sceneOf(t, x, forces, contourPoints);
  }

  /** The row at the current state (before the first sample, or while paused). */
  currentRow() {
    return this.sim.observables();
  }

  status() {
    return this.sim.status();
  }

  time() {
    return this.sim.time();
  }

  duration() {
    return this.sim.duration();
  }

  stopTime() {
    return this.sim.stopTime();
  }

  hash() {
    return this.sim.trajectoryHash();
  }

  sampleCount() {
    return this.sim.sampleCount();
  }

  get running() {
    return this.sim.status() === "running";
  }

  /** The samples produced since the last call up to the page's time, flat, and the number of the first. */
  pull() {
    const first = Math.max(this.pulled, this.sim.firstKeptSample());
    this.missed += first - this.pulled;
    let rows = this.sim.samplesSince(this.pulled);
    if (this.running) {
      const until = Math.floor(this.shownSecs / this.interval + 1e-9) + 1;
      const keep = Math.max(0, until - first) * this.width;
      if (rows.length > keep) rows = rows.subarray(0, keep);
    }
    this.pulled = first + rows.length / this.width;
    return { rows, first };
  }

  /**
   * Advances by `span` simulated seconds (`Infinity` with speed "max": as far as a frame's
   * time budget allows, in spans of 0.05 s), in pieces the transfer buffer holds; returns the
   * new rows, one `{rows, first}` (flat rows, the number of the first) a piece.
   */
  advance(span) {
    const out = [];
    if (!this.running) return out;
    const piece = (s) => {
      this.shownSecs = Math.min(this.shownSecs + s, this.sim.duration());
      this.sim.advanceTo(this.shownSecs);
      out.push(this.pull());
    };
    if (span === Infinity) {
      const start = performance.now();
      while (this.running && performance.now() - start < MAX_FRAME_BUDGET_MS) piece(Math.min(0.05, this.pieceSecs));
    } else {
      for (let left = span; left > 0 && this.running; left -= this.pieceSecs) piece(Math.min(left, this.pieceSecs));
    }
    return out;
  }

  reset() {
    this.sim.reset();
    this.shownSecs = 0;
    this.pulled = 0;
    this.missed = 0;
    this.forgetEvents();
  }

  /** Changes the law's parameters now (the `set` of the live protocol); returns them. */
  set(change) {
    if (!this.canSet) throw new Error("live changes need Sim.set in grasplab-wasm (not in this build)");
    return JSON.parse(this.sim.set(JSON.stringify(change)));
  }

  /** The law's parameters, when the binding offers them. */
  parameters() {
    return typeof this.sim.parameters === "function" ? JSON.parse(this.sim.parameters()) : null;
  }

  /** sim-core's section III-A statements checked at `row` (a row of this scenario's
   * columns), for the law in charge at its time: an array, or an Error. */
  checks(row) {
    try {
      return JSON.parse(this.sim.equilibriumChecks(row));
    } catch (e) {
      return e instanceof Error ? e : new Error(String(e));
    }
  }

  /** The predicted resting state as a row, or an Error (the law has none, or it failed). */
  predict() {
    try {
      return this.sim.predictEquilibrium();
    } catch (e) {
      return e instanceof Error ? e : new Error(String(e));
    }
  }

  free() {
    this.sim.free();
  }
}
