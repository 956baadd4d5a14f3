// A run on the server: a live session over the /api/v1/live WebSocket (docs/live-protocol.md), its frames turned into rows of the observables' column layout so that the viewer and the plots draw them as they draw WASM samples; its health events handed over as the WASM run's are; its states drawn through a wasm Geometry of the session's scenario (built when `started` accepts it).

import { Geometry } from "./pkg/grasplab_wasm.js";

const RAD = Math.PI / 180;

/** Frames per wall-clock second asked of the server. */
export const LIVE_RATE_HZ = 30;

/** How long to wait for the socket to open (ms). */
const CONNECT_TIMEOUT_MS = 8000;

export function liveUrl(base = location.href) {
  const u = new URL("/api/v1/live", base);
  u.protocol = u.protocol === "https:" ? "wss:" : "ws:";
  return u.href;
}

/** Maps a frame message onto a row of `columns` (NaN where the frame has no value). */
export function frameRow(columns, frame) {
  const row = new Float64Array(columns.count).fill(NaN);
  const put = (name, v) => {
    if (columns.has(name) && v !== null && v !== undefined) row[columns.i(name)] = v;
  };
  const pair = (stem, unit, values, scale = 1) => {
    values?.forEach((v, i) => put(`${stem}_${i + 1}_${unit}`, v === null ? null : v * scale));
  };
  const { state: s, observables: o } = frame;
  put("t_s", frame.t);
  s.q_rad.forEach((q, i) => q.forEach((v, k) => put(`q_${i + 1}_${k + 1}_rad`, v)));
  s.qdot_rad_per_s.forEach((q, i) => q.forEach((v, k) => put(`qdot_${i + 1}_${k + 1}_rad_per_s`, v)));
  put("x_o_m", s.object.x_m);
  put("y_o_m", s.object.y_m);
  put("theta_o_rad", s.object.theta_rad);
  put("xdot_o_m_per_s", s.object.vx_m_per_s);
  put("ydot_o_m_per_s", s.object.vy_m_per_s);
  put("thetadot_o_rad_per_s", s.object.omega_rad_per_s);
  pair("f", "n", o.f_n);
  pair("lambda", "n", o.lambda_n);
  pair("f_c", "n", o.f_c_n);
  pair("delta_f", "n", o.delta_f_n);
  pair("delta_lambda", "n", o.delta_lambda_n);
  pair("delta_n", "n", o.delta_n_n);
  put("s_n_n_m", o.s_n_nm);
  pair("phi_f", "rad", o.force_angle_deg, RAD);
  pair("phi_f_geometric", "rad", o.force_angle_geometric_deg, RAD);
  pair("phi_t", "rad", o.contact_angle_deg, RAD);
  const deg = (name, v) => put(name, v === null || v === undefined ? null : v * RAD);
  deg("line_angle_rad", o.line_angle_deg);
  deg("alpha_rad", o.alpha_deg);
  deg("phi0_rad", o.phi0_deg);
  deg("phi_rad", o.phi_deg);
  deg("gamma_s_rad", o.gamma_s_deg);
  deg("phi2_minus_phi1_rad", o.phi2_minus_phi1_deg);
  put("interaction_length_m", o.interaction_length_m);
  put("tip_distance_m", o.tip_distance_m);
  put("v_j", o.v_j);
  put("w_w", o.w_w);
  put("kinetic_energy_j", o.kinetic_j);
  put("dissipated_j", o.dissipated_j);
  put("actuator_work_j", o.actuator_work_j);
  o.friction_needed?.forEach((v, i) => put(`friction_needed_${i + 1}`, v));
  put("position_residual_m", o.max_position_residual_m);
  return row;
}

/**
 * One live session. `handlers`: `onStarted(msg)`, `onRow(row, frame)`, `onAck(msg)`,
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
    this.dropped = 0;
    this.parameters = null;
    this.summary = null;
    this.endStatus = null;
    this.events = [];
    this.geometry = null; // the session's grasplab-wasm Geometry, once `started`
  }

  /** Opens the socket (once) and starts the scenario at `speed` (a number or "max"). */
  async start(speed) {
    await this.connect();
    this.frames = 0;
    this.dropped = 0;
    this.summary = null;
    this.endStatus = null;
    this.events = [];
    this.phase = "running";
    this.sent = this.scenario;
    this.send({ type: "start", scenario: this.scenario, rate_hz: LIVE_RATE_HZ, speed });
  }

  connect() {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) return Promise.resolve();
    this.phase = "connecting";
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(liveUrl());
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
        reject(new Error(`live: cannot connect to ${liveUrl()}`));
      };
      ws.onmessage = (e) => this.receive(JSON.parse(e.data));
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

  receive(msg) {
    switch (msg.type) {
      case "started":
        this.started = msg;
        this.parameters = msg.law;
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
      case "frame":
        this.t = msg.t;
        this.frames += 1;
        this.dropped += msg.dropped;
        this.h.onRow?.(frameRow(this.columns, msg), msg);
        break;
      case "event":
        this.events = [...this.events, msg.event];
        this.h.onEvents?.({ list: this.events, suppressed: {} });
        break;
      case "ack":
        if (msg.of === "pause") this.phase = "paused";
        if (msg.of === "resume") this.phase = "running";
        if (msg.of === "reset") {
          this.frames = 0;
          this.summary = null;
          this.endStatus = null;
          this.events = [];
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
