// The shape editor's canvas: draw a closed contour with the mouse, a pen or a finger (pointer events), edit it (drag a point, drag an edge to add one, tap a point and delete it, undo), and see wasm's fit over it: the smooth convex shape (its outline, sampled by the core) and the pockets where the contour is not convex. Coordinates are metres, y up; no geometry is computed here beyond mapping pointer positions to metres.

/** Smallest spacing of drawn points, as a fraction of the view's width. */
const DRAW_STEP = 0.012;
/** How near (CSS px) a pointer must be to a point or an edge to grab it. */
const GRAB_PX = 14;
/** Undo steps kept. */
const UNDO_LIMIT = 100;

export class ShapeEditor {
  /** `onChange(points)`: called with the contour `[[x, y], …]` (m) after every finished edit. */
  constructor(canvas, { onChange }) {
    this.canvas = canvas;
    this.onChange = onChange;
    this.points = [];
    this.undoStack = [];
    this.report = null;
    this.mode = "draw";
    this.selected = null;
    this.view = { cx: 0, cy: 0, half: 0.05 }; // centre and half-width of the view (m)
    this.gesture = null;
    canvas.style.touchAction = "none";
    canvas.addEventListener("pointerdown", (e) => this.down(e));
    canvas.addEventListener("pointermove", (e) => this.move(e));
    canvas.addEventListener("pointerup", (e) => this.up(e));
    canvas.addEventListener("pointercancel", () => this.cancel());
    canvas.addEventListener("keydown", (e) => {
      if (e.key === "Delete" || e.key === "Backspace") this.deleteSelected();
      else if ((e.ctrlKey || e.metaKey) && e.key === "z") this.undo();
    });
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  // ---------- coordinates ----------

  scale() {
    const r = this.canvas.getBoundingClientRect();
    return { w: r.width, h: r.height, k: r.width / (2 * this.view.half) };
  }

  toMetres(e) {
    const r = this.canvas.getBoundingClientRect();
    const { w, h, k } = this.scale();
    return [this.view.cx + (e.clientX - r.left - w / 2) / k, this.view.cy - (e.clientY - r.top - h / 2) / k];
  }

  toPx([x, y]) {
    const { w, h, k } = this.scale();
    return [w / 2 + (x - this.view.cx) * k, h / 2 - (y - this.view.cy) * k];
  }

  /** Frames `points` with a margin (the view stays square). */
  fit(points = this.points) {
    if (points.length < 2) return;
    const xs = points.map((p) => p[0]);
    const ys = points.map((p) => p[1]);
    const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
    this.view = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, half: 0.65 * Math.max(x1 - x0, y1 - y0, 1e-4) };
  }

  // ---------- editing ----------

  /** Replaces the contour (an import, a new drawing), keeping the old one for undo. */
  setPoints(points, { notify = true, fit = false } = {}) {
    this.remember();
    this.points = points.map((p) => [p[0], p[1]]);
    this.selected = null;
    if (fit) this.fit();
    if (notify) this.onChange(this.points);
    this.draw();
  }

  remember() {
    this.undoStack.push(this.points.map((p) => [...p]));
    if (this.undoStack.length > UNDO_LIMIT) this.undoStack.shift();
  }

  undo() {
    if (!this.undoStack.length) return false;
    this.points = this.undoStack.pop();
    this.selected = null;
    this.onChange(this.points);
    this.draw();
    return true;
  }

  deleteSelected() {
    if (this.selected === null || this.points.length <= 3) return false;
    this.remember();
    this.points.splice(this.selected, 1);
    this.selected = null;
    this.onChange(this.points);
    this.draw();
    return true;
  }

  nearestPoint(px) {
    let best = null;
    this.points.forEach((p, i) => {
      const [x, y] = this.toPx(p);
      const d = Math.hypot(x - px[0], y - px[1]);
      if (d <= GRAB_PX && (!best || d < best.d)) best = { i, d };
    });
    return best?.i ?? null;
  }

  /** The edge (from point i to i + 1) within reach of `px`, and where along it. */
  nearestEdge(px) {
    const n = this.points.length;
    let best = null;
    for (let i = 0; i < n; i++) {
      const a = this.toPx(this.points[i]);
      const b = this.toPx(this.points[(i + 1) % n]);
      const [dx, dy] = [b[0] - a[0], b[1] - a[1]];
      const len2 = dx * dx + dy * dy || 1;
      const u = Math.min(1, Math.max(0, ((px[0] - a[0]) * dx + (px[1] - a[1]) * dy) / len2));
      const d = Math.hypot(a[0] + u * dx - px[0], a[1] + u * dy - px[1]);
      if (d <= GRAB_PX && (!best || d < best.d)) best = { i, d };
    }
    return best?.i ?? null;
  }

  // ---------- pointer events ----------

  down(e) {
    this.canvas.focus({ preventScroll: true });
    this.canvas.setPointerCapture(e.pointerId);
    const r = this.canvas.getBoundingClientRect();
    const px = [e.clientX - r.left, e.clientY - r.top];
    const at = this.toMetres(e);
    if (this.mode === "draw") {
      this.gesture = { kind: "draw", id: e.pointerId, points: [at] };
    } else {
      const i = this.nearestPoint(px);
      if (i !== null) {
        this.selected = i;
        this.gesture = { kind: "move", id: e.pointerId, i, moved: false };
      } else {
        const edge = this.nearestEdge(px);
        if (edge !== null) {
          this.remember();
          this.points.splice(edge + 1, 0, at);
          this.selected = edge + 1;
          this.gesture = { kind: "move", id: e.pointerId, i: edge + 1, moved: true, added: true };
        } else {
          this.selected = null;
        }
      }
    }
    this.draw();
  }

  move(e) {
    const g = this.gesture;
    if (!g || g.id !== e.pointerId) return;
    const at = this.toMetres(e);
    if (g.kind === "draw") {
      const last = g.points[g.points.length - 1];
      if (Math.hypot(at[0] - last[0], at[1] - last[1]) >= DRAW_STEP * 2 * this.view.half) g.points.push(at);
    } else {
      if (!g.moved) this.remember();
      g.moved = true;
      this.points[g.i] = at;
    }
    this.draw();
  }

  up(e) {
    const g = this.gesture;
    if (!g || g.id !== e.pointerId) return;
    this.gesture = null;
    if (g.kind === "draw") {
      if (g.points.length >= 3) this.setPoints(g.points);
      else this.draw();
    } else if (g.moved) {
      this.onChange(this.points);
      this.draw();
    }
  }

  cancel() {
    this.gesture = null;
    this.draw();
  }

  // ---------- drawing ----------

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const { w, h, k } = this.scale();
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr);
      c.height = Math.round(h * dpr);
    }
    const ctx = c.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    this.drawGrid(ctx, w, h, k);
    const path = (points, close) => {
      ctx.beginPath();
      points.forEach((p, i) => (i ? ctx.lineTo(...this.toPx(p)) : ctx.moveTo(...this.toPx(p))));
      if (close) ctx.closePath();
    };
    const r = this.report;
    if (r && this.points.length >= 3) {
      path(r.outline_m, true);
      ctx.fillStyle = "rgba(47, 109, 179, 0.18)";
      ctx.fill();
      ctx.strokeStyle = "#2f6db3";
      ctx.lineWidth = 2;
      ctx.stroke();
      for (const p of r.pockets) {
        const [a, b] = [r.contour_m[p.from_point], r.contour_m[p.to_point]];
        path([a, b], false);
        ctx.strokeStyle = "#c0392b";
        ctx.setLineDash([5, 4]);
        ctx.stroke();
        ctx.setLineDash([]);
        const [x, y] = this.toPx(p.deepest_m);
        ctx.beginPath();
        ctx.arc(x, y, 9, 0, 2 * Math.PI);
        ctx.strokeStyle = "#c0392b";
        ctx.lineWidth = 2.5;
        ctx.stroke();
      }
    }
    const drawing = this.gesture?.kind === "draw" ? this.gesture.points : null;
    const shown = drawing ?? this.points;
    if (shown.length) {
      path(shown, !drawing);
      ctx.strokeStyle = "#333";
      ctx.lineWidth = 1.2;
      ctx.stroke();
      if (this.mode === "edit" && !drawing) {
        shown.forEach((p, i) => {
          const [x, y] = this.toPx(p);
          ctx.beginPath();
          ctx.arc(x, y, i === this.selected ? 6 : 3.5, 0, 2 * Math.PI);
          ctx.fillStyle = i === this.selected ? "#e67e22" : "#333";
          ctx.fill();
        });
      }
    }
  }

  /** A 10 mm grid with the axes, and a scale note. */
  drawGrid(ctx, w, h, k) {
    const step = 0.01;
    ctx.strokeStyle = "#e4e7ec";
    ctx.lineWidth = 1;
    const [x0, y1] = [this.view.cx - w / 2 / k, this.view.cy + h / 2 / k];
    ctx.beginPath();
    for (let x = Math.ceil(x0 / step) * step; x < x0 + w / k; x += step) {
      const [px] = this.toPx([x, 0]);
      ctx.moveTo(px, 0);
      ctx.lineTo(px, h);
    }
    for (let y = Math.floor(y1 / step) * step; y > y1 - h / k; y -= step) {
      const [, py] = this.toPx([0, y]);
      ctx.moveTo(0, py);
      ctx.lineTo(w, py);
    }
    ctx.stroke();
    ctx.fillStyle = "#667";
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText("grid 10 mm", 6, h - 6);
  }
}
