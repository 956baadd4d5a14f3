// The canvas painting of one pose (wasm's scene, named by geometry.js): fingers, hemispherical tips, object contour, contact forces to scale, the lines t1t2 and c1c2, the bisector of 2φ0 with α and φ0, the predicted equilibrium as a ghost, trails, a metre scale bar and the force legend. Every point and vector drawn is wasm's; only screen placement (angles of arcs, arrow heads, labels) is computed here.

/** Colours, shared with the plots (finger 1, finger 2) and the stylesheet. */
export const COLORS = {
  finger: ["#2f6db3", "#c4572a"],
  fingerFill: ["#dce8f6", "#f7e1d6"],
  object: "#5c6670",
  objectFill: "rgba(120, 132, 145, 0.16)",
  normal: "#1d3d5c",
  tangential: "#9b3fb5",
  resultant: "rgba(30, 30, 30, 0.35)",
  tipLine: "#2d8a6e",
  interaction: "#b8860b",
  bisector: "#6b6b6b",
  ghost: "rgba(70, 80, 95, 0.55)",
  grid: "rgba(0, 0, 0, 0.055)",
  text: "#22272e",
};

/** Nice lengths for the scale bar (m). */
function niceLength(target) {
  const p = 10 ** Math.floor(Math.log10(target));
  for (const m of [1, 2, 5, 10]) if (m * p >= target) return m * p;
  return 10 * p;
}

function lengthText(m) {
  if (m >= 1) return `${+m.toPrecision(3)} m`;
  if (m >= 0.01) return `${+(m * 100).toPrecision(3)} cm`;
  return `${+(m * 1000).toPrecision(3)} mm`;
}

/** The world-to-screen transform of a canvas and the painting of poses on it (the viewer adds
 * the input on top). */
export class Painter {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.view = { cx: 0.02, cy: 0.05, scale: 4000 };
    this.layers = { forces: true, lines: true, angles: true, ghost: true, trails: false, grid: true, labels: true };
    this.forceScale = 0.0025; // m per N
    this.pose = null;
    this.ghost = null;
    this.trails = null;
    this.dragPose = null; // the object pose while dragging
    this.dragOutline = null; // its outline (wasm's contour at that pose)
    this.editable = true;
  }

  resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    this.dpr = dpr;
    this.draw();
  }

  get width() {
    return this.canvas.clientWidth;
  }

  get height() {
    return this.canvas.clientHeight;
  }

  /** World (m) → CSS pixels. */
  toScreen([x, y]) {
    const v = this.view;
    return [this.width / 2 + (x - v.cx) * v.scale, this.height / 2 - (y - v.cy) * v.scale];
  }

  /** CSS pixels → world (m). */
  toWorld([sx, sy]) {
    const v = this.view;
    return [v.cx + (sx - this.width / 2) / v.scale, v.cy - (sy - this.height / 2) / v.scale];
  }

  /** Where the rotation handle of the object sits (world), or null when not editable. */
  rotateHandle() {
    const p = this.dragPose ?? this.pose?.object;
    if (!p || !this.editable) return null;
    const reach = 26 / this.view.scale + this.objectSize();
    return [p.x + reach * Math.cos(p.theta), p.y + reach * Math.sin(p.theta)];
  }

  /** The object's reach from its centre (m). */
  objectSize() {
    const pose = this.pose;
    if (!pose) return 0.01;
    const { x, y } = pose.object;
    return Math.max(...pose.contour.map(([u, v]) => Math.hypot(u - x, v - y)));
  }

  // ---- drawing ----

  draw() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.paint();
    });
  }

  /** Draws now (the tests and screenshots call it through `draw`). */
  paint() {
    const ctx = this.ctx;
    const dpr = this.dpr;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    if (this.layers.grid) this.drawGrid();
    const pose = this.pose;
    if (pose) {
      this.drawBases(pose);
      if (this.layers.ghost && this.ghost) this.drawHand(this.ghost, { ghost: true });
      if (this.layers.trails && this.trails) this.drawTrails();
      this.drawHand(pose, {});
      if (this.layers.lines) this.drawLines(pose);
      if (this.layers.angles) this.drawAngles(pose);
      if (this.layers.forces) this.drawForces(pose);
      if (this.dragPose) this.drawDragOutline();
      else if (this.editable) this.drawHandle();
    }
    this.drawScaleBar();
    if (this.layers.forces) this.drawForceLegend();
  }

  path(points, close) {
    const ctx = this.ctx;
    ctx.beginPath();
    points.forEach((p, i) => {
      const [x, y] = this.toScreen(p);
      if (i === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    });
    if (close) ctx.closePath();
  }

  line(a, b, color, width = 1, dash = []) {
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.setLineDash(dash);
    this.path([a, b]);
    ctx.stroke();
    ctx.restore();
  }

  drawGrid() {
    const ctx = this.ctx;
    const step = niceLength(40 / this.view.scale);
    const [x0, y1] = this.toWorld([0, 0]);
    const [x1, y0] = this.toWorld([this.width, this.height]);
    ctx.save();
    ctx.strokeStyle = COLORS.grid;
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
      const [sx] = this.toScreen([x, 0]);
      ctx.moveTo(Math.round(sx) + 0.5, 0);
      ctx.lineTo(Math.round(sx) + 0.5, this.height);
    }
    for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
      const [, sy] = this.toScreen([0, y]);
      ctx.moveTo(0, Math.round(sy) + 0.5);
      ctx.lineTo(this.width, Math.round(sy) + 0.5);
    }
    ctx.stroke();
    ctx.restore();
  }

  drawBases(pose) {
    const ctx = this.ctx;
    const s = 9;
    pose.fingers.forEach((pts, i) => {
      const [x, y] = this.toScreen(pts[0]);
      ctx.save();
      ctx.fillStyle = "#e9ecef";
      ctx.strokeStyle = COLORS.finger[i];
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x - s, y + s * 1.4);
      ctx.lineTo(x + s, y + s * 1.4);
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
      // hatching under the base: the ground
      ctx.beginPath();
      ctx.strokeStyle = "#8a939c";
      ctx.lineWidth = 1;
      ctx.moveTo(x - s * 1.5, y + s * 1.4);
      ctx.lineTo(x + s * 1.5, y + s * 1.4);
      for (let k = -1.5; k < 1.5; k += 0.5) {
        ctx.moveTo(x + k * s, y + s * 1.4);
        ctx.lineTo(x + (k - 0.4) * s, y + s * 2);
      }
      ctx.stroke();
      ctx.restore();
    });
  }

  /** Fingers (links, joints, hemispherical tips) and the object of one pose. */
  drawHand(pose, { ghost }) {
    const ctx = this.ctx;
    const px = this.view.scale;
    // object
    ctx.save();
    this.path(pose.contour, true);
    if (ghost) {
      ctx.setLineDash([5, 4]);
      ctx.strokeStyle = COLORS.ghost;
      ctx.lineWidth = 1.2;
    } else {
      ctx.fillStyle = COLORS.objectFill;
      ctx.fill();
      ctx.strokeStyle = COLORS.object;
      ctx.lineWidth = 1.6;
    }
    ctx.stroke();
    ctx.restore();
    if (!ghost) this.drawObjectFrame(pose);
    // fingers
    pose.fingers.forEach((pts, i) => {
      const color = ghost ? COLORS.ghost : COLORS.finger[i];
      ctx.save();
      ctx.lineCap = "round";
      ctx.lineJoin = "round";
      if (ghost) ctx.setLineDash([5, 4]);
      // links as bars 4 mm wide (at least 3 px)
      ctx.strokeStyle = color;
      ctx.lineWidth = ghost ? 1.2 : Math.max(3, 0.004 * px);
      if (!ghost) ctx.globalAlpha = 0.9;
      this.path(pts);
      ctx.stroke();
      ctx.globalAlpha = 1;
      // hemispherical tip: the half-disk of radius r at the tip centre, dome along the last link
      const tip = this.toScreen(pts[pts.length - 1]);
      // the dome faces along the last link: from the last joint to the tip centre
      const last = pts[pts.length - 2];
      const centre = pts[pts.length - 1];
      const a = Math.atan2(centre[1] - last[1], centre[0] - last[0]);
      const r = pose.r * px;
      ctx.beginPath();
      // screen angles are the world angles negated (y points down)
      ctx.arc(tip[0], tip[1], r, -a + Math.PI / 2, -a - Math.PI / 2, true);
      ctx.closePath();
      if (!ghost) {
        ctx.fillStyle = COLORS.fingerFill[i];
        ctx.fill();
      }
      ctx.lineWidth = ghost ? 1.2 : 1.6;
      ctx.stroke();
      ctx.setLineDash([]);
      // joints
      if (!ghost) {
        for (const p of pts.slice(0, -1)) {
          const [x, y] = this.toScreen(p);
          ctx.beginPath();
          ctx.arc(x, y, Math.max(3, 0.0022 * px), 0, 2 * Math.PI);
          ctx.fillStyle = "#fff";
          ctx.fill();
          ctx.lineWidth = 1.5;
          ctx.strokeStyle = color;
          ctx.stroke();
        }
        ctx.beginPath();
        ctx.arc(tip[0], tip[1], 2, 0, 2 * Math.PI);
        ctx.fillStyle = color;
        ctx.fill();
      }
      ctx.restore();
    });
    if (!ghost) {
      for (let i = 0; i < 2; i++) {
        const [x, y] = this.toScreen(pose.contacts[i]);
        ctx.beginPath();
        ctx.arc(x, y, 3.5, 0, 2 * Math.PI);
        ctx.fillStyle = "#111";
        ctx.fill();
      }
    }
  }

  drawObjectFrame(pose) {
    const ctx = this.ctx;
    const { x, y, theta } = pose.object;
    const [sx, sy] = this.toScreen([x, y]);
    const len = 14;
    ctx.save();
    ctx.strokeStyle = COLORS.object;
    ctx.lineWidth = 1.2;
    ctx.beginPath();
    ctx.moveTo(sx, sy);
    ctx.lineTo(sx + len * Math.cos(theta), sy - len * Math.sin(theta));
    ctx.moveTo(sx, sy);
    ctx.lineTo(sx - len * 0.6 * Math.sin(theta), sy - len * 0.6 * Math.cos(theta));
    ctx.stroke();
    ctx.beginPath();
    ctx.arc(sx, sy, 2.5, 0, 2 * Math.PI);
    ctx.fillStyle = COLORS.object;
    ctx.fill();
    ctx.restore();
  }

  drawHandle() {
    const h = this.rotateHandle();
    if (!h) return;
    const ctx = this.ctx;
    const [x, y] = this.toScreen(h);
    const [ox, oy] = this.toScreen([this.pose.object.x, this.pose.object.y]);
    ctx.save();
    ctx.strokeStyle = "rgba(92, 102, 112, 0.45)";
    ctx.setLineDash([2, 3]);
    ctx.beginPath();
    ctx.moveTo(ox, oy);
    ctx.lineTo(x, y);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.beginPath();
    ctx.arc(x, y, 5, 0, 2 * Math.PI);
    ctx.fillStyle = "#fff";
    ctx.fill();
    ctx.strokeStyle = COLORS.object;
    ctx.stroke();
    ctx.restore();
  }

  /** The object's outline at the pose being dragged (wasm's contour there). */
  drawDragOutline() {
    if (!this.dragOutline) return;
    const ctx = this.ctx;
    ctx.save();
    this.path(this.dragOutline, true);
    ctx.setLineDash([3, 3]);
    ctx.strokeStyle = "#111";
    ctx.lineWidth = 1.2;
    ctx.stroke();
    ctx.restore();
  }

  drawTrails() {
    const ctx = this.ctx;
    const { tips, object } = this.trails;
    ctx.save();
    ctx.lineWidth = 1.2;
    tips.forEach((pts, i) => {
      ctx.strokeStyle = COLORS.finger[i];
      ctx.globalAlpha = 0.6;
      this.path(pts);
      ctx.stroke();
    });
    ctx.strokeStyle = COLORS.object;
    this.path(object);
    ctx.stroke();
    ctx.restore();
  }

  /** The fingertip line t1t2 and the interaction line c1c2. */
  drawLines(pose) {
    const [t1, t2] = pose.tips;
    const [c1, c2] = pose.contacts;
    this.line(t1, t2, COLORS.tipLine, 1.3, [6, 4]);
    this.line(c1, c2, COLORS.interaction, 1.5);
    if (this.layers.labels) {
      this.label(t2, "t₂", COLORS.finger[1], [8, -8]);
      this.label(t1, "t₁", COLORS.finger[0], [-18, -8]);
      this.label(c1, "c₁", "#111", [-6, 16]);
      this.label(c2, "c₂", "#111", [4, 16]);
    }
  }

  /** The bisector of 2φ0 through the middle of c1c2, the tangents at the contacts, α and φ0. */
  drawAngles(pose) {
    const ctx = this.ctx;
    const [c1, c2] = pose.contacts;
    const l = Math.hypot(c2[0] - c1[0], c2[1] - c1[1]);
    const mid = [(c1[0] + c2[0]) / 2, (c1[1] + c2[1]) / 2];
    // The frame {δ}: R_c1δ = R(φ0), so its x axis is at the angle of n_c1 plus φ0, and the
    // bisector of 2φ0 (its y axis) a right angle further (section II).
    const deltaAngle = Math.atan2(pose.normals[0][1], pose.normals[0][0]) + pose.phi0;
    const b = deltaAngle + Math.PI / 2; // the bisector's direction
    const bd = [Math.cos(b), Math.sin(b)];
    const reach = 0.75 * l;
    this.line([mid[0] - bd[0] * reach, mid[1] - bd[1] * reach], [mid[0] + bd[0] * reach, mid[1] + bd[1] * reach],
      COLORS.bisector, 1, [8, 3, 2, 3]);
    // tangent lines at the contacts (they meet at 2φ0)
    for (let i = 0; i < 2; i++) {
      const t = pose.tangents[i];
      const c = pose.contacts[i];
      const k = 0.45 * l;
      this.line([c[0] - t[0] * k, c[1] - t[1] * k], [c[0] + t[0] * k, c[1] + t[1] * k], "rgba(90, 90, 90, 0.55)", 1, [2, 3]);
    }
    // α: from the x axis of {δ} (normal to the bisector) to c1c2, drawn at the middle
    const px = this.view.scale;
    const [mx, my] = this.toScreen(mid);
    const rad = Math.min(Math.max(0.28 * l * px, 18), 60);
    const a0 = deltaAngle;
    const a1 = deltaAngle + pose.alpha;
    ctx.save();
    ctx.strokeStyle = COLORS.interaction;
    ctx.lineWidth = 1.4;
    ctx.beginPath();
    ctx.arc(mx, my, rad, -a0, -a1, pose.alpha > 0);
    ctx.stroke();
    // the x axis of {δ} as a short tick
    ctx.strokeStyle = COLORS.bisector;
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(mx, my);
    ctx.lineTo(mx + (rad + 8) * Math.cos(-a0), my + (rad + 8) * Math.sin(-a0));
    ctx.stroke();
    ctx.restore();
    // φ0 at c1: between the tangent t_c1 and the bisector's direction
    const t1 = Math.atan2(pose.tangents[0][1], pose.tangents[0][0]);
    const tb = t1 + pose.phi0; // = b up to a turn
    const [sx, sy] = this.toScreen(c1);
    const r0 = Math.min(Math.max(0.22 * l * px, 16), 44);
    ctx.save();
    ctx.strokeStyle = COLORS.bisector;
    ctx.setLineDash([2, 2]);
    this.line(c1, [c1[0] + bd[0] * 0.35 * l, c1[1] + bd[1] * 0.35 * l], COLORS.bisector, 1, [2, 2]);
    ctx.setLineDash([]);
    ctx.lineWidth = 1.2;
    ctx.beginPath();
    ctx.arc(sx, sy, r0, -t1, -tb, pose.phi0 > 0);
    ctx.stroke();
    ctx.restore();
    if (this.layers.labels) {
      const la = (a0 + a1) / 2;
      if (rad > 24) this.text("α", [mx + (rad + 6) * Math.cos(-la) - 3, my + (rad + 6) * Math.sin(-la) + 4], COLORS.interaction);
      const lb = t1 + pose.phi0 / 2;
      if (r0 > 24) this.text("φ0", [sx + (r0 + 6) * Math.cos(-lb) - 6, sy + (r0 + 6) * Math.sin(-lb) + 4], COLORS.text);
    }
  }

  arrow(from, vec, color, width = 2) {
    const a = this.toScreen(from);
    const b = this.toScreen([from[0] + vec[0], from[1] + vec[1]]);
    const len = Math.hypot(b[0] - a[0], b[1] - a[1]);
    if (len < 1) return;
    const ctx = this.ctx;
    const ux = (b[0] - a[0]) / len;
    const uy = (b[1] - a[1]) / len;
    const head = Math.min(9, len * 0.45);
    ctx.save();
    ctx.strokeStyle = color;
    ctx.fillStyle = color;
    ctx.lineWidth = width;
    ctx.beginPath();
    ctx.moveTo(a[0], a[1]);
    ctx.lineTo(b[0] - ux * head * 0.8, b[1] - uy * head * 0.8);
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(b[0], b[1]);
    ctx.lineTo(b[0] - ux * head - uy * head * 0.45, b[1] - uy * head + ux * head * 0.45);
    ctx.lineTo(b[0] - ux * head + uy * head * 0.45, b[1] - uy * head - ux * head * 0.45);
    ctx.closePath();
    ctx.fill();
    ctx.restore();
  }

  /** The contact forces on the object at the contact points: normal f_i n_ci, tangential λ_i t_ci. */
  drawForces(pose) {
    const k = this.forceScale;
    for (let i = 0; i < 2; i++) {
      const c = pose.contacts[i];
      const f = pose.forces[i];
      this.arrow(c, [f.total[0] * k, f.total[1] * k], COLORS.resultant, 1.2);
      this.arrow(c, [f.normal[0] * k, f.normal[1] * k], COLORS.normal, 2.2);
      this.arrow(c, [f.tangential[0] * k, f.tangential[1] * k], COLORS.tangential, 2.2);
    }
  }

  label(p, text, color, [dx, dy]) {
    const [x, y] = this.toScreen(p);
    this.text(text, [x + dx, y + dy], color);
  }

  text(text, [x, y], color = COLORS.text, align = "left") {
    const ctx = this.ctx;
    ctx.save();
    ctx.font = "12px system-ui, -apple-system, 'Segoe UI', sans-serif";
    ctx.textAlign = align;
    ctx.lineWidth = 3;
    ctx.strokeStyle = "rgba(255, 255, 255, 0.85)";
    ctx.strokeText(text, x, y);
    ctx.fillStyle = color;
    ctx.fillText(text, x, y);
    ctx.restore();
  }

  drawScaleBar() {
    const len = niceLength(90 / this.view.scale);
    const px = len * this.view.scale;
    const x = 16;
    const y = this.height - 18;
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = COLORS.text;
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x, y - 5);
    ctx.lineTo(x, y);
    ctx.lineTo(x + px, y);
    ctx.lineTo(x + px, y - 5);
    ctx.stroke();
    ctx.restore();
    this.text(lengthText(len), [x + px / 2, y - 8], COLORS.text, "center");
  }

  drawForceLegend() {
    // A reference arrow of a round force, the scale in words, and the colour key.
    const n = niceLength(36 / (this.forceScale * this.view.scale));
    const len = n * this.forceScale;
    const right = this.width - 14;
    const y = this.height - 16;
    const x = right - len * this.view.scale;
    this.arrow(this.toWorld([x, y]), [len, 0], COLORS.resultant, 1.6);
    this.text(`${n} N`, [x - 6, y + 4], COLORS.text, "right");
    const narrow = this.width < 520;
    this.text(narrow ? `1 N = ${+(this.forceScale * 1000).toPrecision(3)} mm` : `forces on the object, 1 N = ${+(this.forceScale * 1000).toPrecision(3)} mm`, [right, y - 30], COLORS.text, "right");
    const ctx = this.ctx;
    ctx.save();
    ctx.font = "12px system-ui, -apple-system, 'Segoe UI', sans-serif";
    const w2 = ctx.measureText("tangential λᵢ").width;
    ctx.restore();
    this.text("tangential λᵢ", [right, y - 14], COLORS.tangential, "right");
    this.text("normal fᵢ ·", [right - w2 - 4, y - 14], COLORS.normal, "right");
    if (this.ghost && this.layers.ghost && !narrow) this.text("dashed: the predicted rest", [right, y - 46], COLORS.ghost, "right");
  }
}
