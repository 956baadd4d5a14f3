// Live time plots with uPlot, the panels of the paper's Figs. 8–13 (and eq. 27's shaping): fed incrementally from the run's history, cursors synced with each other and with the timeline.

import uPlot from "./vendor/uplot/uPlot.esm.js";
import { COLORS } from "./viewer.js";

const DEG = 180 / Math.PI;
const [C1, C2] = COLORS.finger;

/**
 * The panels. A series is a column (`col`, shown in degrees when `deg`), or `derived`: a
 * function of the row getter `g` and time (the law's f_d, φ0 + γs).
 */
export const PANELS = [
  {
    id: "force", title: "Grasping force f_ci and f_d (Fig. 11)", unit: "N", series: [
      { col: "f_c_1_n", label: "f_c1", stroke: C1 },
      { col: "f_c_2_n", label: "f_c2", stroke: C2 },
      { derived: (g, t, ctx) => ctx.fdAt(t), label: "f_d", stroke: "#444", dash: [6, 4] },
    ],
  },
  {
    id: "shaping", title: "Finger shaping: φ2 − φ1 → φ0 + γs (eq. 27)", unit: "deg", series: [
      { col: "phi2_minus_phi1_rad", deg: true, label: "φ2 − φ1", stroke: COLORS.tipLine },
      { derived: (g) => (g("phi0_rad") + g("gamma_s_rad")) * DEG, label: "φ0 + γs", stroke: "#444", dash: [6, 4] },
      { col: "gamma_s_rad", deg: true, label: "γs", stroke: "#999", dash: [2, 3] },
    ],
  },
  {
    id: "force-angles", title: "Force angles φ_fi = atan(λi/fi) (Fig. 12)", unit: "deg", series: [
      { col: "phi_f_1_rad", deg: true, label: "φ_f1", stroke: C1 },
      { col: "phi_f_2_rad", deg: true, label: "φ_f2", stroke: C2 },
      { col: "phi0_rad", deg: true, label: "φ0", stroke: "#444", dash: [6, 4] },
    ],
  },
  {
    id: "angles", title: "α, φ0 and φ (Fig. 13)", unit: "deg", series: [
      { col: "alpha_rad", deg: true, label: "α", stroke: COLORS.interaction },
      { col: "phi0_rad", deg: true, label: "φ0", stroke: "#444" },
      { col: "phi_rad", deg: true, label: "φ", stroke: COLORS.tangential, dash: [6, 4] },
    ],
  },
  {
    id: "lyapunov", title: "V(t) (eq. 30)", unit: "J", series: [
      { col: "v_j", label: "V", stroke: "#3b5b92" },
      { col: "kinetic_energy_j", label: "kinetic", stroke: "#999", dash: [4, 3] },
    ],
  },
  {
    id: "errors", title: "Force errors Δf, Δλ, ΔN (Fig. 10)", unit: "N", series: [
      { col: "delta_f_1_n", label: "Δf1", stroke: C1 },
      { col: "delta_f_2_n", label: "Δf2", stroke: C2 },
      { col: "delta_lambda_1_n", label: "Δλ1", stroke: C1, dash: [6, 3] },
      { col: "delta_lambda_2_n", label: "Δλ2", stroke: C2, dash: [6, 3] },
      { col: "delta_n_1_n", label: "ΔN1", stroke: C1, dash: [2, 3] },
      { col: "delta_n_2_n", label: "ΔN2", stroke: C2, dash: [2, 3] },
    ],
  },
  {
    id: "joint-velocities", title: "Joint velocities (Fig. 8)", unit: "rad/s", series: [1, 2].flatMap((i) => [1, 2, 3].map((k) => ({
      col: `qdot${i}_${k}_rad_per_s`, label: `q̇${i}${k}`, stroke: i === 1 ? C1 : C2, dash: [[], [6, 3], [2, 3]][k - 1],
    }))),
  },
  {
    id: "object-velocities", title: "Object velocities (Fig. 9)", unit: "m/s, rad/s", series: [
      { col: "xdot_o_m_per_s", label: "ẋ_o", stroke: "#3b5b92" },
      { col: "ydot_o_m_per_s", label: "ẏ_o", stroke: "#2d8a6e" },
      { col: "thetadot_o_rad_per_s", label: "θ̇_o", stroke: "#b8860b", dash: [6, 3] },
    ],
  },
];

/** Most points a plot keeps per series; beyond, every other point is dropped (and new ones are taken at the wider stride). */
export const MAX_PLOT_POINTS = 20_000;

export class Plots {
  /** `container` holds one figure per panel; `onScrub(t)` when a plot is clicked. */
  constructor(container, { onScrub } = {}) {
    this.container = container;
    this.onScrub = onScrub;
    this.plots = [];
    this.cursorT = null;
    this.built = null;
    new ResizeObserver(() => this.resize()).observe(container);
  }

  /** Builds the panels for a run with these columns (the series whose columns exist). */
  setup(columns, context) {
    this.context = context;
    for (const p of this.plots) p.u.destroy();
    this.empty = document.createElement("p");
    this.empty.className = "plots-empty";
    this.empty.textContent = "The time responses fill in as the run plays (▶ Play or Space). Click a plot to show that time; drag to zoom, double-click to unzoom.";
    this.container.replaceChildren(this.empty);
    this.plots = PANELS.map((panel) => this.build(panel, columns));
    this.columns = columns;
    this.reset();
  }

  build(panel, columns) {
    const series = panel.series.filter((s) => s.derived || columns.has(s.col));
    const figure = document.createElement("figure");
    figure.className = "plot";
    figure.dataset.testid = `plot-${panel.id}`;
    figure.setAttribute("aria-label", panel.title);
    this.container.append(figure);
    const self = this;
    const cursorLine = {
      hooks: {
        draw: [(u) => {
          if (self.cursorT === null) return;
          const x = u.valToPos(self.cursorT, "x", true);
          if (!(x >= u.bbox.left && x <= u.bbox.left + u.bbox.width)) return;
          const ctx = u.ctx;
          ctx.save();
          ctx.strokeStyle = "rgba(200, 40, 40, 0.7)";
          ctx.lineWidth = 1.5 * devicePixelRatio;
          ctx.beginPath();
          ctx.moveTo(x, u.bbox.top);
          ctx.lineTo(x, u.bbox.top + u.bbox.height);
          ctx.stroke();
          ctx.restore();
        }],
        setSelect: [(u) => {
          if (u.select.width > 2) entry.zoomed = true;
        }],
      },
    };
    const opts = {
      title: panel.title,
      width: this.plotWidth(),
      height: 150,
      pxAlign: 0,
      scales: { x: { time: false } },
      axes: [
        { size: 28, stroke: "#555", grid: { stroke: "rgba(0,0,0,0.06)" }, ticks: { stroke: "rgba(0,0,0,0.15)" } },
        { size: 52, label: panel.unit, labelSize: 14, stroke: "#555", grid: { stroke: "rgba(0,0,0,0.06)" }, ticks: { stroke: "rgba(0,0,0,0.15)" } },
      ],
      series: [
        { label: "t", value: (u, v) => (v == null ? "–" : v.toFixed(3)) },
        ...series.map((s) => ({
          label: s.label,
          stroke: s.stroke,
          width: 1.5,
          dash: s.dash,
          spanGaps: false,
          points: { show: false },
          value: (u, v) => (v == null ? "–" : formatValue(v)),
        })),
      ],
      cursor: { sync: { key: "grasplab", setSeries: false }, drag: { x: true, y: false } },
      legend: { live: true },
      plugins: [cursorLine],
    };
    const data = [[], ...series.map(() => [])];
    const u = new uPlot(opts, data, figure);
    const entry = { panel, series, u, data, figure, zoomed: false };
    u.over.addEventListener("click", () => {
      if (u.select.width > 2) return;
      const t = u.posToVal(u.cursor.left, "x");
      if (Number.isFinite(t)) this.onScrub?.(t);
    });
    u.over.addEventListener("dblclick", () => {
      entry.zoomed = false;
      this.refresh(entry, true);
    });
    return entry;
  }

  plotWidth() {
    const w = this.container.clientWidth;
    const cs = getComputedStyle(this.container);
    const columns = cs.gridTemplateColumns ? cs.gridTemplateColumns.split(" ").filter(Boolean).length : 1;
    const gap = parseFloat(cs.columnGap) || 0;
    return Math.max(220, Math.floor((w - gap * (columns - 1)) / columns) - 2);
  }

  resize() {
    const w = this.plotWidth();
    for (const p of this.plots) if (p.u.width !== w) p.u.setSize({ width: w, height: 150 });
  }

  /** Forgets the data (a new run). */
  reset() {
    this.fed = 0;
    this.stride = 1;
    this.version = null;
    for (const p of this.plots) {
      for (const a of p.data) a.length = 0;
      p.zoomed = false;
      p.u.setData(p.data, true);
    }
  }

  /** Appends the rows of `history` not yet plotted, and redraws. */
  update(history) {
    if (!this.columns) return;
    this.empty.hidden = history.length > 0;
    if (this.version !== history.version) {
      this.fed = 0;
      this.stride = Math.max(1, 2 ** Math.ceil(Math.log2(history.length / MAX_PLOT_POINTS)));
      this.version = history.version;
      for (const p of this.plots) for (const a of p.data) a.length = 0;
    }
    const from = this.fed;
    const to = history.length;
    if (to > from) {
      const stride = this.stride;
      const cols = this.columns;
      const t = history.column(0);
      const getter = (k) => (name) => history.cols[cols.i(name)][k];
      for (const p of this.plots) {
        const readers = p.series.map((s) => {
          if (s.derived) return (k) => s.derived(getter(k), t[k], this.context);
          const c = history.cols[cols.i(s.col)];
          return s.deg ? (k) => c[k] * DEG : (k) => c[k];
        });
        for (let k = from; k < to; k += stride) {
          p.data[0].push(t[k]);
          readers.forEach((read, j) => {
            const v = read(k);
            p.data[j + 1].push(Number.isFinite(v) ? v : null);
          });
        }
      }
      // the next row to plot is the first of the next stride
      this.fed = from + Math.ceil((to - from) / stride) * stride;
      if (this.plots[0] && this.plots[0].data[0].length > MAX_PLOT_POINTS) {
        for (const p of this.plots) for (let j = 0; j < p.data.length; j++) p.data[j] = p.data[j].filter((_, i) => i % 2 === 0);
        this.stride *= 2;
        this.fed = this.plots[0].data[0].length * this.stride;
      }
    }
    for (const p of this.plots) this.refresh(p, false);
  }

  refresh(p, forceReset) {
    p.u.setData(p.data, forceReset || !p.zoomed);
  }

  /**
   * Moves the timeline cursor (a red line on every plot; `null` hides it) and shows the values
   * of sample `index` (the shown one; -1: none) in the legends of the plots not hovered.
   */
  setCursor(t, index = -1) {
    this.cursorT = t;
    for (const p of this.plots) {
      p.u.redraw(false, false);
      const hovered = p.u.cursor.left >= 0;
      const idx = Math.floor(index / this.stride);
      if (!hovered && index >= 0 && idx < p.data[0].length) p.u.setLegend({ idx });
    }
  }
}

function formatValue(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
  return v.toFixed(a < 1 ? 5 : 4);
}
