// Drawing geometry from an observables row: planar forward kinematics of the scenario's links, contact frames R(φ_i + φ_ti) and force vectors (eqs. 1–2 of the paper). No physics: every number comes from sim-core's row.

/** The hand as drawn: finger bases, link lengths and the tip radius, read from a scenario. */
export function handOf(scenario) {
  return {
    fingers: scenario.hand.fingers.map((f) => ({
      base: [f.base_m[0], f.base_m[1]],
      lengths: f.links.map((l) => l.length_m),
    })),
    r: scenario.hand.tip_radius_m,
  };
}

/**
 * The object's contour in its own frame, from a wasm `scene()` (flat layout documented on
 * `Sim::scene`): the world contour moved back by the object pose `[x, y, θ]` of the same instant.
 */
export function contourFromScene(scene, pose) {
  const n1 = scene[2];
  const n2 = scene[3];
  const m = scene[4];
  let k = 5 + 2 * (n1 + 1 + n2 + 1);
  const [x, y, th] = pose;
  const c = Math.cos(th);
  const s = Math.sin(th);
  const out = [];
  for (let i = 0; i < m; i++, k += 2) {
    const dx = scene[k] - x;
    const dy = scene[k + 1] - y;
    out.push([c * dx + s * dy, -s * dx + c * dy]);
  }
  return out;
}

/** Which row entries the drawing reads, resolved once per run. */
export function drawingColumns(cols, jointCounts) {
  const q = jointCounts.map((n, i) => Array.from({ length: n }, (_, k) => cols.i(`q${i + 1}_${k + 1}_rad`)));
  const pair = (stem, unit) => [1, 2].map((i) => cols.i(`${stem}_${i}_${unit}`));
  return {
    t: cols.i("t_s"),
    q,
    object: [cols.i("x_o_m"), cols.i("y_o_m"), cols.i("theta_o_rad")],
    phiT: pair("phi_t", "rad"),
    f: pair("f", "n"),
    lambda: pair("lambda", "n"),
    fc: pair("f_c", "n"),
    alpha: cols.i("alpha_rad"),
    phi0: cols.i("phi0_rad"),
    phi: cols.i("phi_rad"),
    gammaS: cols.i("gamma_s_rad"),
    phiDiff: cols.i("phi2_minus_phi1_rad"),
  };
}

/**
 * Everything the viewer draws for one row: finger joint points (base → tip centre), the tip
 * frames' angles φ_i, contact points p_ci = p_ti + r n_ci, inward normals n_ci and tangents t_ci,
 * the contact forces on the object f_i n_ci + λ_i t_ci, the object pose and world contour.
 */
export function poseOf(hand, contour, dc, row) {
  const fingers = [];
  const phiSum = [];
  for (let i = 0; i < 2; i++) {
    const f = hand.fingers[i];
    let [x, y] = f.base;
    let th = 0;
    const pts = [[x, y]];
    dc.q[i].forEach((col, k) => {
      th += row[col];
      x += f.lengths[k] * Math.cos(th);
      y += f.lengths[k] * Math.sin(th);
      pts.push([x, y]);
    });
    fingers.push(pts);
    phiSum.push(th);
  }
  const tips = fingers.map((pts) => pts[pts.length - 1]);
  const normals = [];
  const tangents = [];
  const contacts = [];
  const forces = [];
  for (let i = 0; i < 2; i++) {
    const a = phiSum[i] + row[dc.phiT[i]];
    const n = [Math.cos(a), Math.sin(a)];
    const t = [-n[1], n[0]];
    normals.push(n);
    tangents.push(t);
    contacts.push([tips[i][0] + hand.r * n[0], tips[i][1] + hand.r * n[1]]);
    const fn = row[dc.f[i]];
    const ft = row[dc.lambda[i]];
    forces.push({ normal: [fn * n[0], fn * n[1]], tangential: [ft * t[0], ft * t[1]], f: fn, lambda: ft });
  }
  const [ox, oy, oth] = dc.object.map((j) => row[j]);
  const c = Math.cos(oth);
  const s = Math.sin(oth);
  const world = contour.map(([u, v]) => [ox + c * u - s * v, oy + s * u + c * v]);
  // The frame {δ}: R_c1δ = R(φ0), so its x axis is at φ1 + φ_t1 + φ0 and the bisector of 2φ0
  // (its y axis) a right angle further (section II).
  const phi0 = row[dc.phi0];
  const deltaAngle = phiSum[0] + row[dc.phiT[0]] + phi0;
  return {
    t: row[dc.t],
    fingers,
    phiSum,
    tips,
    contacts,
    normals,
    tangents,
    forces,
    object: { x: ox, y: oy, theta: oth },
    contour: world,
    alpha: row[dc.alpha],
    phi0,
    deltaAngle,
    r: hand.r,
  };
}

/** The box around a pose (and the finger bases), `[xmin, ymin, xmax, ymax]`. */
export function boundsOf(pose) {
  const pts = [...pose.fingers.flat(), ...pose.contour];
  const xs = pts.map((p) => p[0]);
  const ys = pts.map((p) => p[1]);
  const r = pose.r;
  return [Math.min(...xs) - r, Math.min(...ys) - r, Math.max(...xs) + r, Math.max(...ys) + r];
}

/** Whether world point `p` is inside the closed polygon `poly`. */
export function inside(poly, p) {
  let yes = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [xi, yi] = poly[i];
    const [xj, yj] = poly[j];
    if (yi > p[1] !== yj > p[1] && p[0] < ((xj - xi) * (p[1] - yi)) / (yj - yi) + xi) yes = !yes;
  }
  return yes;
}
