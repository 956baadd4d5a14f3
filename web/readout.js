// The numbers panel: run status, sim time, trajectory hash, the run's health events (events.js), and the equilibrium statements of section III-A at the shown sample as sim-core checks them for the law in charge (Sim.equilibriumChecks: f_ci = f_d, or [23]'s force; t1t2 ∥ c1c2; α = 0; eq. 27; eq. 24), beside the predicted resting state; each key number has a stable data-testid and its full-precision value in data-value.

import { el } from "./controls.js";
import { eventLabel, suppressedLabel } from "./events.js";

const DEG = 180 / Math.PI;

export function fmt(v, digits = 6) {
  if (v === null || v === undefined || !Number.isFinite(v)) return "—";
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-4 || a >= 1e6)) return v.toExponential(2);
  return v.toFixed(digits);
}

/** Rows: [label, measured testid, theory testid, predicted testid, title, the sim-core
 * statement (its start) that gives the theory column]. */
const ROWS = [
  ["f_c1 (N) → f_d", "fc1", "fd", "pred-fc1", "contact force magnitude √(f1² + λ1²); at rest f_d", "f_c1 ="],
  ["f_c2 (N) → f_d", "fc2", "fd2", "pred-fc2", "contact force magnitude √(f2² + λ2²); at rest f_d", "f_c2 ="],
  ["α (deg) → 0", "alpha", "alpha-theory", "pred-alpha", "angle from the bisector's normal to c1c2; at rest 0", "α = 0"],
  ["φ_f1, φ_f2 (deg) → ±φ0", "force-angles", "force-angles-theory", "pred-force-angles", "force angles atan(λi/fi) (eq. 21); at rest ±φ0 (eq. 1 with α = 0)", null],
  ["∠(t1t2, c1c2) (deg) → 0", "line-angle", "line-angle-theory", null, "the fingertip line is parallel to the interaction line at rest", "t1t2 ∥ c1c2"],
  ["φ0 (deg)", "phi0", null, "pred-phi0", "half the angle between the contact tangents", null],
  ["γs (deg)", "gamma-s", null, null, "the designer's shaping angle", null],
  ["φ2 − φ1 (deg) → φ0 + γs", "phi-diff", "eq27", "pred-phi-diff", "relative finger orientation; at rest φ0 + γs (eq. 27)", "φ2 − φ1 ="],
  ["‖t1t2‖ (mm) → l + 2r cos φ0", "tip-distance", "eq24", "pred-tip-distance", "fingertip distance; at rest l + 2r cos φ0 (eq. 24)", "‖p_t2 − p_t1‖ ="],
];

/** Events listed at most; the timeline marks them all. */
const MAX_LISTED = 6;

/** A check's value in the table's unit: rad → deg, m → mm, N as it is. */
const inTableUnit = (c, v) => (c.unit === "rad" ? v * DEG : c.unit === "m" ? v * 1000 : v);

export class Readout {
  constructor(root) {
    this.root = root;
    this.cells = new Map();
    this.build();
  }

  cell(id, title) {
    const td = el("td", { "data-testid": id ?? undefined, "data-value": "", title });
    if (id) this.cells.set(id, td);
    return td;
  }

  span(id, title) {
    const s = el("span", { "data-testid": id, "data-value": "", title });
    this.cells.set(id, s);
    return s;
  }

  build() {
    this.note = el("p", { class: "note", "data-testid": "readout-note" });
    this.events = el("ul", { class: "events", "data-testid": "event-list", "aria-label": "Health events of the run", hidden: true });
    this.eventsVersion = null;
    this.labels = new Map();
    const rows = ROWS.map(([label, m, th, pr, title]) => {
      const name = el("td", { title }, label);
      this.labels.set(m, { td: name, label });
      return el("tr", {}, name, this.cell(m), this.cell(th), this.cell(pr));
    });
    this.root.replaceChildren(
      el("h2", {},
        el("strong", {}, this.span("status")),
        el("span", {}, "t = ", el("strong", {}, this.span("sim-time")), " s"),
        el("span", {}, el("strong", {}, this.span("samples")), " samples"),
        el("span", {}, "hash ", el("strong", { class: "mono" }, this.span("hash", "FNV-1a hash of every sample so far (sim-core's trajectory hash): the same natively, in Node and in the browser for the same run"))),
        el("span", {}, "V = ", el("strong", {}, this.span("v", "the Lyapunov function of eq. 30")), " J")),
      this.events,
      el("div", { class: "table-wrap" }, el("table", {},
        el("thead", {}, el("tr", {},
          el("th", { scope: "col" }, "at the shown time → at rest"),
          el("th", { scope: "col" }, "measured"),
          el("th", { scope: "col", title: "what section III-A says at rest for the law in charge, from the measured angles (sim-core's equilibrium checks)" }, "at rest (III-A)"),
          el("th", { scope: "col", title: "the equilibrium predictor (the dashed ghost)" }, "predicted rest"))),
        el("tbody", {}, ...rows))),
      this.note,
    );
  }

  /** Lists the run's health events (a RunEvents): the first few, then how many more. */
  showEvents(events) {
    if (events.version === this.eventsVersion) return;
    this.eventsVersion = events.version;
    const items = events.list.slice(0, MAX_LISTED).map((e) =>
      el("li", { class: e.action, "data-testid": "event", "data-kind": e.kind, "data-action": e.action, "data-time": String(e.time_secs) }, eventLabel(e)));
    const more = [events.list.length > MAX_LISTED ? `${events.list.length - MAX_LISTED} more on the timeline` : "", suppressedLabel(events.suppressed)].filter(Boolean).join("; ");
    if (more) items.push(el("li", { class: "more" }, more));
    this.events.replaceChildren(...items);
    this.events.hidden = items.length === 0;
  }

  set(id, text, value, state) {
    const c = this.cells.get(id);
    if (!c) return;
    c.textContent = text;
    c.dataset.value = value === undefined || value === null ? "" : Array.isArray(value) ? value.join(",") : String(value);
    c.classList.toggle("good", state === true);
    c.classList.toggle("bad", state === false);
  }

  /**
   * Shows the sample `row` (columns `cols`), the run's `info` ({status, t, samples, hash,
   * note}), sim-core's section III-A `checks` at that row (or an Error) and the predicted
   * row `pred` (or an Error).
   */
  show(cols, row, info, checks, pred) {
    const at = (r) => (name) => (r && cols.has(name) ? r[cols.i(name)] : NaN);
    const g = at(row);
    const settled = (d, tol) => (Number.isFinite(d) ? Math.abs(d) <= tol : undefined);
    this.set("status", info.status, info.status);
    this.set("sim-time", fmt(info.t, 4), info.t);
    this.set("samples", String(info.samples), info.samples);
    this.set("hash", info.hash ?? "—", info.hash ?? "");
    const res = g("position_residual_m");

    // The theory column and the marks: sim-core's statements for the law in charge. A law
    // without a theory (the tactile law with a sensor error) leaves them empty.
    const list = Array.isArray(checks) ? checks : [];
    const byStatement = (start) => list.find((c) => c.statement.startsWith(start));
    const measured = {
      fc1: g("f_c_1_n"),
      fc2: g("f_c_2_n"),
      alpha: g("alpha_rad") * DEG,
      "line-angle": g("line_angle_rad") * DEG,
      "phi-diff": g("phi2_minus_phi1_rad") * DEG,
      "tip-distance": g("tip_distance_m") * 1000,
    };
    for (const [label, m, th, , , statement] of ROWS) {
      if (!statement) continue;
      const c = byStatement(statement);
      const digits = m.startsWith("fc") ? 6 : 5;
      this.set(m, fmt(measured[m], digits), measured[m], c ? c.holds : undefined);
      this.set(th, c ? fmt(inTableUnit(c, c.predicted), m.startsWith("fc") ? 4 : 5) : "—", c ? inTableUnit(c, c.predicted) : null);
      const { td } = this.labels.get(m);
      const unit = m.startsWith("fc") ? "N" : m === "tip-distance" ? "mm" : "deg";
      td.textContent = c && m.startsWith("fc") ? `${c.statement} (${unit})` : label;
    }
    const phi0 = g("phi0_rad") * DEG;
    const pf = [g("phi_f_1_rad") * DEG, g("phi_f_2_rad") * DEG];
    const alphaHolds = byStatement("α = 0")?.holds;
    this.set("force-angles", `${fmt(pf[0], 3)}, ${fmt(pf[1], 3)}`, pf, alphaHolds);
    this.set("force-angles-theory", `${fmt(phi0, 3)}, ${fmt(-phi0, 3)}`, [phi0, -phi0]);
    this.set("phi0", fmt(phi0, 5), phi0);
    const gs = g("gamma_s_rad") * DEG;
    this.set("gamma-s", fmt(gs, 3), gs);
    const diff = measured["phi-diff"];
    const v = g("v_j");
    this.set("v", fmt(v, 5), v);

    const ok = pred && !(pred instanceof Error);
    const p = at(ok ? pred : null);
    this.set("pred-fc1", fmt(p("f_c_1_n"), 4), p("f_c_1_n"));
    this.set("pred-fc2", fmt(p("f_c_2_n"), 4), p("f_c_2_n"));
    this.set("pred-alpha", fmt(p("alpha_rad") * DEG, 4), p("alpha_rad") * DEG);
    const ppf = [p("phi_f_1_rad") * DEG, p("phi_f_2_rad") * DEG];
    this.set("pred-force-angles", ok ? `${fmt(ppf[0], 3)}, ${fmt(ppf[1], 3)}` : "—", ppf);
    this.set("pred-phi0", fmt(p("phi0_rad") * DEG, 5), p("phi0_rad") * DEG, ok ? settled(phi0 - p("phi0_rad") * DEG, 0.01) : undefined);
    const pdiff = p("phi2_minus_phi1_rad") * DEG;
    this.set("pred-phi-diff", fmt(pdiff, 5), pdiff, ok ? settled(diff - pdiff, 0.01) : undefined);
    this.set("pred-tip-distance", fmt(p("tip_distance_m") * 1000, 5), p("tip_distance_m") * 1000);
    const why = pred instanceof Error ? `No predicted rest: ${pred.message}` : "";
    const residual = Number.isFinite(res) ? `Constraint residual ${fmt(res, 2)} m.` : "";
    this.note.textContent = [info.note, why, residual].filter(Boolean).join(" ");
  }
}
