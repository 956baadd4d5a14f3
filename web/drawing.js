// The poses the viewer draws, from the app's state: the shown row and what draws it (wasm's scene of its state, through one source in both modes), the trails of the fingertips and the object, the object's outline at a dragged pose, and where a new shape fits between the fingertips.

import { CONTOUR_POINTS, poseOfRow, poseOfScene, stateOfRow } from "./geometry.js";

/** Trail points drawn at most. */
const TRAIL_POINTS = 500;

/** The row shown (the cursor's, or the latest; before any sample the run's current state). */
export function shownRow(app) {
  const h = app.history;
  if (h && h.length) {
    const k = app.cursor === null ? h.length - 1 : h.indexAt(app.cursor);
    return { row: h.row(k), index: k };
  }
  return { row: app.run.currentRow(), index: -1 };
}

/**
 * What draws a row: wasm's scene of the row's state, from the live session's Geometry (built
 * from the scenario the server accepted) in server mode once it started, else from the page's
 * Sim of the same scenario. One path for both run sources.
 */
export function drawSource(app) {
  return (app.mode === "server" && app.live?.geometry) || app.run;
}

/** The pose of `row` (default: the shown row). */
export function poseAt(app, row = shownRow(app).row) {
  return poseOfRow(drawSource(app), app.dc, row);
}

/** The fingertip centres of history row `k` (wasm's), kept while the history keeps its rows. */
function tipsAt(app, k) {
  const h = app.history;
  if (app.tips.version !== h.version) app.tips = { version: h.version, at: new Map() };
  let tips = app.tips.at.get(k);
  if (!tips) {
    tips = poseOfRow(drawSource(app), app.dc, h.row(k), 3).tips;
    app.tips.at.set(k, tips);
  }
  return tips;
}

/** The paths of the fingertips and of the object's centre up to history row `index` (-1: the
 * latest), at most TRAIL_POINTS points; `previous` is returned while nothing changed. */
export function trailsOf(app, index, previous) {
  const h = app.history;
  const key = `${h.version}:${index}:${h.length}`;
  if (key === app.trailsKey) return previous;
  app.trailsKey = key;
  const last = index < 0 ? h.length - 1 : index;
  const every = Math.max(1, Math.ceil((last + 1) / TRAIL_POINTS));
  const tips = [[], []];
  const object = [];
  const [xo, yo] = app.dc.x.slice(-3);
  for (let k = 0; k <= last; k += every) {
    const [t1, t2] = tipsAt(app, k);
    tips[0].push(t1);
    tips[1].push(t2);
    object.push([h.cols[xo][k], h.cols[yo][k]]);
  }
  return { tips, object };
}

/** The object's world outline at the dragged pose `p` (wasm's contour there, the fingers as
 * shown), or null. */
export function outlineAt(app, p) {
  const s = stateOfRow(app.dc, shownRow(app).row);
  s.x.set([p.x, p.y, p.theta], s.x.length - 3);
  try {
    return poseOfScene(app.run.sceneOf(s.t, s.x, null, CONTOUR_POINTS)).contour;
  } catch {
    return null;
  }
}

/** Where a new centred shape goes: midway between the fingertips at the start, touching both. */
export function placeHint(app) {
  const row = app.history.length ? app.history.row(0) : app.run.currentRow();
  const pose = poseOfRow(drawSource(app), app.dc, row, 3);
  const [t1, t2] = pose.tips;
  const size = Math.hypot(t2[0] - t1[0], t2[1] - t1[1]) / 2 - pose.r;
  return { x: (t1[0] + t2[0]) / 2, y: (t1[1] + t2[1]) / 2, size };
}
