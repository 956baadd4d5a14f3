// A run on the server: a live session over the /api/v1/live WebSocket (docs/live-protocol.md) whose frames carry every sample since the previous frame, as binary frames read in place into Float64Arrays (rows of the subscribed columns, mapped by the names `started` gives onto the page's columns); its health events handed over as the WASM run's are; its states drawn through a wasm Geometry of the session's scenario (built when `started` accepts it).

import { Geometry } from "./pkg/grasplab_wasm.js";
import { withToken } from "./token.js";

/** Frames per wall-clock second asked of the server. */
export const LIVE_RATE_HZ = 30;

/** The playground's subscription: binary frames of every column (no `columns`: the run's whole table). */
export const LIVE_SUBSCRIPTION = Object.freeze({ format: "binary" });

/** How long to wait for the socket to open (ms). */
const CONNECT_TIMEOUT_MS = 8000;

/** The binary frame's header (docs/live-protocol.md): "GLF", version 1, then the fields. */
const FRAME_MAGIC = [0x47, 0x4c, 0x46, 0x01];
export const FRAME_HEADER_BYTES = 48;

export function liveUrl(base = location.href) {
  const u = new URL("/api/v1/live", base);
  u.protocol = u.protocol === "https:" ? "wss:" : "ws:";
  return u.href;
}

/**
 * A binary frame: `{seq, t, first, count, missed, width, rows}` with `rows` a Float64Array
 * over the message's own bytes (count × width values, row after row; no copy).
 */
export function readFrame(buffer) {
  const v = new DataView(buffer);
  if (buffer.byteLength < FRAME_HEADER_BYTES || FRAME_MAGIC.some((b, i) => v.getUint8(i) !== b)) {
    throw new Error("live: not a binary frame of version 1");
  }
  const width = v.getUint32(4, true);
  const count = v.getUint32(24, true);
  if (buffer.byteLength !== FRAME_HEADER_BYTES + 8 * width * count) throw new Error("live: a binary frame of the wrong length");
  return {
    seq: Number(v.getBigUint64(8, true)),
    first: Number(v.getBigUint64(16, true)),
    count,
    missed: Number(v.getBigUint64(32, true)),
    t: v.getFloat64(40, true),
    width,
    rows: new Float64Array(buffer, FRAME_HEADER_BYTES, width * count),
  };
}

/** A JSON `frame` message in the form of `readFrame` (null, an undefined quantity, is NaN). */
export function jsonFrame(msg, width) {
  const rows = new Float64Array(msg.count * width);
  msg.rows.forEach((row, r) => row.forEach((x, j) => { rows[r * width + j] = x ?? NaN; }));
  return { seq: msg.seq, first: msg.first, count: msg.count, missed: msg.missed, t: msg.t, width, rows };
}

/**
 * One live session. `handlers`: `onStarted(msg)`, `onRows(rows, {width, map, first})` (a
 * frame's rows, flat, and the page column of each value: `History.appendRows`'s arguments),
 * `onAck(msg)`,
 * `onEvents({list, suppressed})` (the run's health events so far, as WasmRun's `pullEvents`),
 * `onEnded(msg)`, `onError(error)` (the server's `{code, message, field}`), `onClose(event)`.
 */
export class LiveRun {
  constructor(scenario, columns, handlers) {
    this.kind = "server";
    this.scenario = scenario;
    this.columns = columns;
    this.h = handlers;
    this.ws = null;
    this.phase = "idle"; // idle | connecting | running | paused | ended | closed
    this.t = 0;
    this.frames = 0;
    this.samples = 0;
    this.missed = 0;
    this.layout = null; // {width, map}: the subscription's columns on the page's
    this.parameters = null;
    this.summary = null;
    this.endStatus = null;
    this.events = [];
    this.geometry = null; // the session's grasplab-wasm Geometry, once `started`
  }

  /** Opens the socket (once) and starts the scenario at `speed` (a number or "max"). */
  async start(speed) {
    await this.connect();
    this.forgetRun();
    this.phase = "running";
    this.sent = this.scenario;
    this.send({ type: "start", scenario: this.scenario, rate_hz: LIVE_RATE_HZ, speed, ...LIVE_SUBSCRIPTION });
  }

  /** Forgets what the previous run (or its part before a reset) counted. */
  forgetRun() {
    this.frames = 0;
    this.samples = 0;
    this.missed = 0;
    this.summary = null;
    this.endStatus = null;
    this.events = [];
  }

  connect() {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) return Promise.resolve();
    this.phase = "connecting";
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(withToken(liveUrl()));
      ws.binaryType = "arraybuffer";
      this.ws = ws;
      const timer = setTimeout(() => {
        ws.close();
        reject(new Error(`live: no connection to ${liveUrl()} within ${CONNECT_TIMEOUT_MS / 1000} s`));
      }, CONNECT_TIMEOUT_MS);
      ws.onopen = () => {
        clearTimeout(timer);
        resolve();
      };
      ws.onerror = () => {
        clearTimeout(timer);
        reject(new Error(`live: cannot connect to ${liveUrl()} (a server started with --token needs it: the server token field)`));
      };
      ws.onmessage = (e) => {
        if (typeof e.data === "string") this.receive(JSON.parse(e.data));
        else this.frame(readFrame(e.data));
      };
      ws.onclose = (e) => {
        clearTimeout(timer);
        if (this.ws === ws) {
          this.phase = "closed";
          this.h.onClose?.(e);
        }
      };
    });
  }

  send(message) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) throw new Error("live: the session is not connected");
    this.ws.send(JSON.stringify(message));
  }

  /** The layout of the subscription's columns on the page's (by the names the server sent). */
  subscribe(subscription) {
    const names = subscription.columns;
    const same = names.length === this.columns.count && names.every((n, j) => this.columns.names[j] === n);
    this.layout = { width: names.length, map: same ? null : names.map((n) => this.columns.i(n)) };
  }

  /** A frame (`readFrame`'s form): its rows go to the page as they came. */
  frame(f) {
    this.t = f.t;
    this.frames += 1;
    this.samples += f.count;
    this.missed += f.missed;
    if (!this.layout || f.width !== this.layout.width) {
      this.h.onError?.({ code: "layout", message: `live: a frame of ${f.width} columns, subscribed to ${this.layout?.width}`, field: null });
      return;
    }
    this.h.onRows?.(f.rows, { width: f.width, map: this.layout.map, first: f.first });
  }

  receive(msg) {
    switch (msg.type) {
      case "started":
        this.started = msg;
        this.parameters = msg.law;
        this.subscribe(msg.subscription);
        // The session's model in wasm, from the scenario the server accepted (the one `start`
        // sent; `started` names it): the frames' states are drawn through its scene, as the
        // page's own samples are through Sim's.
        this.geometry?.free();
        this.geometry = null;
        try {
          this.geometry = new Geometry(JSON.stringify(this.sent));
        } catch (e) {
          this.h.onError?.({ code: "geometry", message: `the session's scenario: ${e.message ?? e}`, field: null });
        }
        this.h.onStarted?.(msg);
        break;
      case "subscribed":
        this.subscribe(msg);
        break;
      case "frame":
        this.frame(jsonFrame(msg, this.layout?.width ?? 0));
        break;
      case "event":
        this.events = [...this.events, msg.event];
        this.h.onEvents?.({ list: this.events, suppressed: {} });
        break;
      case "ack":
        if (msg.of === "pause") this.phase = "paused";
        if (msg.of === "resume") this.phase = "running";
        if (msg.of === "reset") {
          this.forgetRun();
          this.h.onEvents?.({ list: [], suppressed: {} });
          if (this.phase === "ended") this.phase = "paused";
        }
        if (msg.parameters) this.parameters = msg.parameters;
        this.h.onAck?.(msg);
        break;
      case "ended":
        this.phase = "ended";
        this.t = msg.t;
        this.summary = msg.summary;
        this.endStatus = msg.status;
        this.missed = msg.missed ?? this.missed;
        // The summary's log is the whole one: with the counts of the events not kept.
        if (Array.isArray(msg.summary?.events)) {
          this.events = msg.summary.events;
          this.h.onEvents?.({ list: this.events, suppressed: msg.summary.events_suppressed ?? {} });
        }
        this.h.onEnded?.(msg);
        break;
      case "error":
        this.h.onError?.(msg.error);
        break;
      default:
        break;
    }
  }

  pause() {
    this.send({ type: "pause" });
  }

  resume() {
    this.send({ type: "resume" });
  }

  step() {
    this.send({ type: "step" });
  }

  reset() {
    this.send({ type: "reset" });
  }

  stop() {
    this.send({ type: "stop" });
  }

  set(change) {
    this.send({ type: "set", ...change });
  }

  /** Closes the session and frees its geometry. */
  free() {
    this.close();
    this.geometry?.free();
    this.geometry = null;
  }

  close() {
    const ws = this.ws;
    this.ws = null;
    this.phase = "closed";
    if (ws && ws.readyState <= WebSocket.OPEN) ws.close(1000, "done");
  }
}
