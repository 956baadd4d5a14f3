// The canvas viewer: a Painter (painter.js: what is drawn) with the input on top: pan, zoom and pinch, fitting a pose into view, and dragging or rotating the object to a new initial pose (its outline while dragging is wasm's contour at the dragged pose, from `callbacks.outlineAt`).

import { boundsOf, inside } from "./geometry.js";
import { Painter } from "./painter.js";

export { COLORS } from "./painter.js";

export class Viewer extends Painter {
  /**
   * `canvas` to draw into; `callbacks.onDrag(pose, done)` when the user drags the object to an
   * initial pose `{x, y, theta}` (`done` on release); `callbacks.outlineAt(pose)` the object's
   * world contour at such a pose (drawn dashed while dragging); `callbacks.onView()` after pan
   * or zoom.
   */
  constructor(canvas, callbacks = {}) {
    super(canvas);
    this.callbacks = callbacks;
    this.hud = "";
    this.pointers = new Map();
    this.gesture = null;
    this.resize = this.resize.bind(this);
    new ResizeObserver(this.resize).observe(canvas);
    this.bindPointer();
    this.resize();
  }

  /** Frames the pose (and the ghost) with a margin. */
  fit(pose = this.pose) {
    if (!pose) return;
    let b = boundsOf(pose);
    if (this.ghost) {
      const g = boundsOf(this.ghost);
      b = [Math.min(b[0], g[0]), Math.min(b[1], g[1]), Math.max(b[2], g[2]), Math.max(b[3], g[3])];
    }
    const w = Math.max(b[2] - b[0], 1e-4);
    const h = Math.max(b[3] - b[1], 1e-4);
    // Leave a strip at the bottom for the scale bar and the force legend.
    const strip = 58;
    const free = Math.max(this.height - strip, this.height * 0.6);
    this.view.scale = Math.min(this.width / (w * 1.16), free / (h * 1.08));
    this.view.cx = (b[0] + b[2]) / 2;
    this.view.cy = (b[1] + b[3]) / 2 - (this.height - free) / 2 / this.view.scale;
    this.draw();
  }

  zoom(factor, at = [this.width / 2, this.height / 2]) {
    const before = this.toWorld(at);
    this.view.scale = Math.min(Math.max(this.view.scale * factor, 50), 2e6);
    const after = this.toWorld(at);
    this.view.cx += before[0] - after[0];
    this.view.cy += before[1] - after[1];
    this.draw();
    this.callbacks.onView?.();
  }

  setPose(pose) {
    this.pose = pose;
    this.draw();
  }

  // ---- pointer input: pan the background, drag or rotate the object, pinch to zoom ----

  bindPointer() {
    const c = this.canvas;
    c.addEventListener("wheel", (e) => {
      e.preventDefault();
      const r = c.getBoundingClientRect();
      this.zoom(Math.exp(-e.deltaY * 0.0015), [e.clientX - r.left, e.clientY - r.top]);
    }, { passive: false });
    c.addEventListener("pointerdown", (e) => this.pointerDown(e));
    c.addEventListener("pointermove", (e) => this.pointerMove(e));
    c.addEventListener("pointerup", (e) => this.pointerUp(e));
    c.addEventListener("pointercancel", (e) => this.pointerUp(e));
  }

  local(e) {
    const r = this.canvas.getBoundingClientRect();
    return [e.clientX - r.left, e.clientY - r.top];
  }

  pointerDown(e) {
    this.canvas.setPointerCapture(e.pointerId);
    const at = this.local(e);
    this.pointers.set(e.pointerId, at);
    if (this.pointers.size === 2) {
      const [a, b] = [...this.pointers.values()];
      this.gesture = { kind: "pinch", dist: Math.hypot(a[0] - b[0], a[1] - b[1]), scale: this.view.scale };
      return;
    }
    const w = this.toWorld(at);
    const handle = this.rotateHandle();
    const o = this.pose?.object;
    if (handle && Math.hypot(...this.toScreen(handle).map((v, i) => v - at[i])) < 12) {
      this.gesture = { kind: "rotate", start: { ...o } };
    } else if (this.editable && this.pose && inside(this.pose.contour, w)) {
      this.gesture = { kind: e.shiftKey ? "rotate" : "move", from: w, start: { ...o } };
    } else {
      this.gesture = { kind: "pan", from: at, view: { ...this.view } };
    }
    this.canvas.classList.toggle("grabbing", true);
  }

  pointerMove(e) {
    const at = this.local(e);
    if (!this.pointers.has(e.pointerId)) {
      this.hover(at);
      return;
    }
    this.pointers.set(e.pointerId, at);
    const g = this.gesture;
    if (!g) return;
    if (g.kind === "pinch" && this.pointers.size === 2) {
      const [a, b] = [...this.pointers.values()];
      const d = Math.hypot(a[0] - b[0], a[1] - b[1]);
      const mid = [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2];
      this.zoom((g.scale * (d / g.dist)) / this.view.scale, mid);
    } else if (g.kind === "pan") {
      this.view.cx = g.view.cx - (at[0] - g.from[0]) / this.view.scale;
      this.view.cy = g.view.cy + (at[1] - g.from[1]) / this.view.scale;
      this.draw();
    } else if (g.kind === "move") {
      const w = this.toWorld(at);
      this.dragTo({ x: g.start.x + w[0] - g.from[0], y: g.start.y + w[1] - g.from[1], theta: g.start.theta });
      this.draw();
    } else if (g.kind === "rotate") {
      const w = this.toWorld(at);
      const theta = Math.atan2(w[1] - g.start.y, w[0] - g.start.x);
      this.dragTo({ x: g.start.x, y: g.start.y, theta });
      this.draw();
    }
  }

  pointerUp(e) {
    this.pointers.delete(e.pointerId);
    const g = this.gesture;
    if (this.pointers.size === 0) {
      this.gesture = null;
      this.canvas.classList.toggle("grabbing", false);
      if (g && (g.kind === "move" || g.kind === "rotate") && this.dragPose) {
        const p = this.dragPose;
        this.dragPose = null;
        this.dragOutline = null;
        this.callbacks.onDrag?.(p, true);
      } else if (g?.kind === "pan") {
        this.callbacks.onView?.();
      }
    }
  }

  /** The object dragged to `pose` (not yet released): its outline, and the app told. */
  dragTo(pose) {
    this.dragPose = pose;
    this.dragOutline = this.callbacks.outlineAt?.(pose) ?? null;
    this.callbacks.onDrag?.(pose, false);
  }

  hover(at) {
    const w = this.toWorld(at);
    const handle = this.rotateHandle();
    let cursor = "grab";
    if (handle && Math.hypot(...this.toScreen(handle).map((v, i) => v - at[i])) < 12) cursor = "alias";
    else if (this.editable && this.pose && inside(this.pose.contour, w)) cursor = "move";
    this.canvas.style.cursor = cursor;
  }
}
