// Live time plots with uPlot, sim-core's figure panels (the paper's Figs. 8–13 and eq. 27's shaping, from the column table): fed incrementally from the run's history, cursors synced with each other and with the timeline.

import uPlot from "./vendor/uplot/uPlot.esm.js";
import { COLORS } from "./viewer.js";

const [C1, C2] = COLORS.finger;
/** Strokes for series that belong to no finger, in order. */
const PALETTE = ["#3b5b92", "#2d8a6e", "#b8860b", "#8e44ad", "#c0392b", "#555"];
/** Dashes that tell apart the series of one finger (its joints, or the quantities of a panel). */
const DASHES = [[], [6, 3], [2, 3], [8, 3, 2, 3]];

/**
 * The playground's plots: sim-core's figure panels (`columns.panels`, from the column table)
 * that the table marks for the playground. Each panel's series are columns drawn solid, one
 * colour per finger; its references (f_d, φ0 + γs, φ0) are columns drawn dashed grey; values are
 * shown in the panel's display unit (angles in degrees).
 */
export function playgroundPanels(columns) {
  return columns.panels.filter((p) => p.playground).map((p) => {
    const perFinger = [0, 0, 0];
    let other = 0;
    const style = (key) => {
      const c = columns.describe(key);
      if (c.finger) {
        const n = perFinger[c.finger]++;
        return { stroke: c.finger === 1 ? C1 : C2, dash: DASHES[n % DASHES.length] };
      }
      return { stroke: PALETTE[other++ % PALETTE.length], dash: [] };
    };
    const series = [
      ...p.series.map((key) => ({ col: key, label: columns.describe(key).label, ...style(key) })),
      ...p.references.map((key) => ({ col: key, label: columns.describe(key).label, stroke: "#444", dash: [6, 4] })),
    ];
    const unit = p.display_unit ? ` (${p.display_unit})` : "";
    return { id: p.id, title: p.title, unit: `${p.axis}${unit}`, scale: p.display_scale, series };
  });
}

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

  /** Builds the panels for a run with these columns (sim-core's column table). */
  setup(columns) {
    for (const p of this.plots) p.u.destroy();
    this.empty = document.createElement("p");
    this.empty.className = "plots-empty";
    this.empty.textContent = "The time responses fill in as the run plays (▶ Play or Space). Click a plot to show that time; drag to zoom, double-click to unzoom.";
    this.container.replaceChildren(this.empty);
    this.plots = playgroundPanels(columns).map((panel) => this.build(panel));
    this.columns = columns;
    this.reset();
  }

  build(panel) {
    const series = panel.series;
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
      for (const p of this.plots) {
        const scale = p.panel.scale;
        const readers = p.series.map((s) => {
          const c = history.cols[cols.i(s.col)];
          return scale === 1 ? (k) => c[k] : (k) => c[k] * scale;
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
