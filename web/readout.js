// The numbers panel: run status, sim time, trajectory hash, and the equilibrium statements of section III-A (f_ci = f_d, α = 0, φ_fi = ±φ0, t1t2 ∥ c1c2, eq. 24, eq. 27) at the shown sample, beside the predicted resting state; each key number has a stable data-testid and its full-precision value in data-value.

import { el } from "./controls.js";

const DEG = 180 / Math.PI;

export function fmt(v, digits = 6) {
  if (v === null || v === undefined || !Number.isFinite(v)) return "—";
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-4 || a >= 1e6)) return v.toExponential(2);
  return v.toFixed(digits);
}

/** Rows: [label, measured testid, theory testid, predicted testid, title]. */
const ROWS = [
  ["f_c1 (N) → f_d", "fc1", "fd", "pred-fc1", "contact force magnitude √(f1² + λ1²); at rest f_d"],
  ["f_c2 (N) → f_d", "fc2", "fd2", "pred-fc2", "contact force magnitude √(f2² + λ2²); at rest f_d"],
  ["α (deg) → 0", "alpha", "alpha-theory", "pred-alpha", "angle from the bisector's normal to c1c2; at rest 0"],
  ["φ_f1, φ_f2 (deg) → ±φ0", "force-angles", "force-angles-theory", "pred-force-angles", "force angles atan(λi/fi) (eq. 21); at rest ±φ0 (eq. 1 with α = 0)"],
  ["∠(t1t2, c1c2) (deg) → 0", "line-angle", "line-angle-theory", null, "the fingertip line is parallel to the interaction line at rest"],
  ["φ0 (deg)", "phi0", null, "pred-phi0", "half the angle between the contact tangents"],
  ["γs (deg)", "gamma-s", null, null, "the designer's shaping angle"],
  ["φ2 − φ1 (deg) → φ0 + γs", "phi-diff", "eq27", "pred-phi-diff", "relative finger orientation; at rest φ0 + γs (eq. 27)"],
  ["‖t1t2‖ (mm) → l + 2r cos φ0", "tip-distance", "eq24", "pred-tip-distance", "fingertip distance; at rest l + 2r cos φ0 (eq. 24)"],
];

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
    const rows = ROWS.map(([label, m, th, pr, title]) => el("tr", {},
      el("td", { title }, label), this.cell(m), this.cell(th), this.cell(pr)));
    this.root.replaceChildren(
      el("h2", {},
        el("strong", {}, this.span("status")),
        el("span", {}, "t = ", el("strong", {}, this.span("sim-time")), " s"),
        el("span", {}, el("strong", {}, this.span("samples")), " samples"),
        el("span", {}, "hash ", el("strong", { class: "mono" }, this.span("hash", "FNV-1a hash of every sample so far (sim-core's trajectory hash): the same natively, in Node and in the browser for the same run"))),
        el("span", {}, "V = ", el("strong", {}, this.span("v", "the Lyapunov function of eq. 30")), " J")),
      el("div", { class: "table-wrap" }, el("table", {},
        el("thead", {}, el("tr", {},
          el("th", { scope: "col" }, "at the shown time → at rest"),
          el("th", { scope: "col" }, "measured"),
          el("th", { scope: "col", title: "what section III-A says at rest, from the measured angles" }, "at rest (III-A)"),
          el("th", { scope: "col", title: "the equilibrium predictor (the dashed ghost)" }, "predicted rest"))),
        el("tbody", {}, ...rows))),
      this.note,
    );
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
   * fd, r, note}) and the predicted row `pred` (or an Error).
   */
  show(cols, row, info, pred) {
    const at = (r) => (name) => (r && cols.has(name) ? r[cols.i(name)] : NaN);
    const g = at(row);
    const settled = (d, tol) => (Number.isFinite(d) ? Math.abs(d) <= tol : undefined);
    this.set("status", info.status, info.status);
    this.set("sim-time", fmt(info.t, 4), info.t);
    this.set("samples", String(info.samples), info.samples);
    this.set("hash", info.hash ?? "—", info.hash ?? "");
    const res = g("max_position_residual_m");

    const fd = info.fd;
    const fc = [g("f_c_1_n"), g("f_c_2_n")];
    this.set("fc1", fmt(fc[0]), fc[0], settled(fc[0] - fd, 1e-3));
    this.set("fc2", fmt(fc[1]), fc[1], settled(fc[1] - fd, 1e-3));
    this.set("fd", fmt(fd, 3), fd);
    this.set("fd2", fmt(fd, 3), fd);
    const alpha = g("alpha_rad") * DEG;
    this.set("alpha", fmt(alpha, 5), alpha, settled(alpha, 0.01));
    this.set("alpha-theory", "0", 0);
    const phi0 = g("phi0_rad") * DEG;
    const pf = [g("phi_f_1_rad") * DEG, g("phi_f_2_rad") * DEG];
    this.set("force-angles", `${fmt(pf[0], 3)}, ${fmt(pf[1], 3)}`, pf, settled(Math.max(Math.abs(pf[0] - phi0), Math.abs(pf[1] + phi0)), 0.01));
    this.set("force-angles-theory", `${fmt(phi0, 3)}, ${fmt(-phi0, 3)}`, [phi0, -phi0]);
    const la = g("line_angle_rad") * DEG;
    this.set("line-angle", fmt(la, 5), la, settled(la, 0.01));
    this.set("line-angle-theory", "0", 0);
    this.set("phi0", fmt(phi0, 5), phi0);
    const gs = g("gamma_s_rad") * DEG;
    this.set("gamma-s", fmt(gs, 3), gs);
    const diff = g("phi2_minus_phi1_rad") * DEG;
    const eq27 = phi0 + gs;
    this.set("phi-diff", fmt(diff, 5), diff, settled(diff - eq27, 0.01));
    this.set("eq27", fmt(eq27, 5), eq27);
    const tip = g("tip_distance_m") * 1000;
    const eq24 = (g("interaction_length_m") + 2 * info.r * Math.cos(g("phi0_rad"))) * 1000;
    this.set("tip-distance", fmt(tip, 5), tip, settled(tip - eq24, 1e-3));
    this.set("eq24", fmt(eq24, 5), eq24);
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
