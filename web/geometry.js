// What the viewer draws, read from wasm's flat scene (sim-core's kinematics and contact stages at a state; layout on grasplab-wasm's `Sim::scene`). No physics here: the state and the contact forces are picked out of an observables row, wasm computes every point and vector, and this module only names them.

/** Points on the object's contour as drawn. */
export const CONTOUR_POINTS = 160;

/** Which row entries make the state `x = [q1…, q2…, x_o, y_o, θ_o]`, the contact forces
 * `[f1 f2 λ1 λ2]` and the angles the viewer annotates, resolved once per run. */
export function drawingColumns(cols, jointCounts) {
  const q = jointCounts.flatMap((n, i) => Array.from({ length: n }, (_, k) => cols.i(cols.key("q", i + 1, k + 1))));
  return {
    t: cols.i("t_s"),
    x: [...q, cols.i("x_o_m"), cols.i("y_o_m"), cols.i("theta_o_rad")],
    forces: [cols.i("f_1_n"), cols.i("f_2_n"), cols.i("lambda_1_n"), cols.i("lambda_2_n")],
    alpha: cols.i("alpha_rad"),
    phi0: cols.i("phi0_rad"),
  };
}

/** The state `x` and the forces `[f1 f2 λ1 λ2]` of an observables row (a live frame's too). */
export function stateOfRow(dc, row) {
  return {
    t: row[dc.t],
    x: Float64Array.from(dc.x, (j) => row[j]),
    forces: Float64Array.from(dc.forces, (j) => row[j]),
  };
}

/**
 * wasm's flat scene of `row`'s state: `source` is a grasplab-wasm `Sim` or `Geometry` of the
 * row's scenario (both have `sceneOf(t, x, forces, contourPoints)`).
 */
export function sceneOfRow(source, dc, row, contourPoints = CONTOUR_POINTS) {
  const s = stateOfRow(dc, row);
  return source.sceneOf(s.t, s.x, s.forces, contourPoints);
}

/**
 * Names the parts of a flat scene: finger joint points (base → tip centre), the tip centres,
 * contact points, inward normals n_ci and tangents t_ci, the contact forces on the object
 * (`normal` f_i n_ci, `tangential` λ_i t_ci, `total`), the object position and world contour.
 * `extra`: the object's orientation θ_o (from the state) and the annotated angles α and φ0
 * (from the row).
 */
export function poseOfScene(scene, { theta = NaN, alpha = NaN, phi0 = NaN } = {}) {
  const n1 = scene[2];
  const n2 = scene[3];
  const m = scene[4];
  let k = 5;
  const take = (count) => {
    const out = [];
    for (let i = 0; i < count; i++, k += 2) out.push([scene[k], scene[k + 1]]);
    return out;
  };
  const fingers = [take(n1 + 1), take(n2 + 1)];
  const contour = take(m);
  const [position] = take(1);
  const contacts = take(2);
  const totals = take(2);
  const normals = take(2);
  const tangents = take(2);
  const normalParts = take(2);
  const tangentialParts = take(2);
  return {
    t: scene[0],
    fingers,
    tips: fingers.map((pts) => pts[pts.length - 1]),
    contacts,
    normals,
    tangents,
    forces: [0, 1].map((i) => ({ normal: normalParts[i], tangential: tangentialParts[i], total: totals[i] })),
    object: { x: position[0], y: position[1], theta },
    contour,
    alpha,
    phi0,
    r: scene[1],
  };
}

/** The pose drawn for `row` (see `sceneOfRow`, `poseOfScene`). */
export function poseOfRow(source, dc, row, contourPoints = CONTOUR_POINTS) {
  const theta = row[dc.x[dc.x.length - 1]];
  return poseOfScene(sceneOfRow(source, dc, row, contourPoints), { theta, alpha: row[dc.alpha], phi0: row[dc.phi0] });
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
