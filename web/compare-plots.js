// The side-by-side runs' plots: φ0, ΔN_i and the finger shaping φ2 − φ1 of the three controllers overlaid on shared axes, one colour per controller (finger 2 dashed), from the runs' histories. The runs share the sample grid (one scenario's sampling), so row k of every history is the same time.

import uPlot from "./vendor/uplot/uPlot.esm.js";

/** The quantities plotted (sim-core's column-table quantities), each with its fingers. */
export const COMPARED_QUANTITIES = [
  { id: "phi0", quantity: "phi0", fingers: [null], title: "φ0 (eq. 2)" },
  { id: "delta_n", quantity: "delta_n", fingers: [1, 2], title: "ΔN_i (eq. 16; the shaping law only)" },
  { id: "shaping", quantity: "phi2_minus_phi1", fingers: [null], title: "Finger shaping φ2 − φ1 (eq. 27)" },
];

/** Most points a series keeps; longer runs are thinned by a stride. */
const MAX_POINTS = 4000;
const HEIGHT = 150;

export class ComparePlots {
  /** `container` gets one figure per quantity; `runs` are `{law, label, color, run, history}`. */
  constructor(container, runs) {
    this.container = container;
    this.runs = runs;
    const columns = runs[0].run.columns;
    this.panels = COMPARED_QUANTITIES.map((q) => this.build(q, columns));
    this.observer = new ResizeObserver(() => this.resize());
    this.observer.observe(container);
  }

  build(q, columns) {
    const keys = q.fingers.map((f) => columns.key(q.quantity, f));
    const d = columns.describe(keys[0]);
    const scale = d.display_scale ?? 1;
    const unit = d.display_unit ?? d.unit_symbol ?? "";
    const series = this.runs.flatMap((r) =>
      keys.map((key, j) => ({ key, col: columns.i(key), law: r.law, label: `${r.short}${keys.length > 1 ? ` ${j + 1}` : ""}`, stroke: r.color, dash: j ? [6, 3] : [] })),
    );
    const figure = document.createElement("figure");
    figure.className = "plot compare-plot";
    figure.dataset.testid = `compare-plot-${q.id}`;
    figure.setAttribute("aria-label", q.title);
    this.container.append(figure);
    const opts = {
      title: q.title,
      width: this.width(),
      height: HEIGHT,
      pxAlign: 0,
      scales: { x: { time: false } },
      axes: [
        { size: 28, stroke: "#555", grid: { stroke: "rgba(0,0,0,0.06)" } },
        { size: 52, label: unit ? `${d.label} (${unit})` : d.label, labelSize: 14, stroke: "#555", grid: { stroke: "rgba(0,0,0,0.06)" } },
      ],
      series: [
        { label: "t (s)", value: (u, v) => (v == null ? "–" : v.toFixed(3)) },
        ...series.map((s) => ({ label: s.label, stroke: s.stroke, dash: s.dash, width: 1.5, spanGaps: false, points: { show: false } })),
      ],
      cursor: { sync: { key: "grasplab-compare" }, drag: { x: true, y: false } },
      legend: { live: true },
    };
    const u = new uPlot(opts, [[], ...series.map(() => [])], figure);
    return { q, series, scale, u, figure };
  }

  width() {
    return Math.max(220, Math.floor(this.container.clientWidth) - 2);
  }

  resize() {
    const w = this.width();
    for (const p of this.panels) if (p.u.width !== w) p.u.setSize({ width: w, height: HEIGHT });
  }

  /** Redraws every panel from the runs' histories. */
  update() {
    const longest = this.runs.reduce((a, r) => (r.history.length > a.history.length ? r : a), this.runs[0]).history;
    const n = longest.length;
    const stride = Math.max(1, Math.ceil(n / MAX_POINTS));
    const t = longest.column(0);
    const x = [];
    for (let k = 0; k < n; k += stride) x.push(t[k]);
    const byLaw = new Map(this.runs.map((r) => [r.law, r.history]));
    for (const p of this.panels) {
      const data = [x];
      for (const s of p.series) {
        const h = byLaw.get(s.law);
        const c = h.cols[s.col];
        const ys = new Array(x.length);
        for (let i = 0, k = 0; i < x.length; i++, k += stride) {
          const v = k < h.length ? c[k] * p.scale : NaN;
          ys[i] = Number.isFinite(v) ? v : null;
        }
        data.push(ys);
      }
      p.u.setData(data, true);
    }
  }

  /** The plots' canvases and titles, for the PNG export. */
  images() {
    return this.panels.map((p) => ({ canvas: p.u.ctx.canvas, title: p.q.title }));
  }

  destroy() {
    this.observer.disconnect();
    for (const p of this.panels) p.u.destroy();
    this.container.replaceChildren();
  }
}
