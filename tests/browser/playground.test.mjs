// The playground in the browser (WASM mode), driven through its controls: the Fig. 7 preset played in frames gives the native final numbers and trajectory hash; the viewer draws sim-core's scene; a γs change mid-run reshapes the fingers to eq. 27; a negative tip radius shows sim-core's field-path message and the page goes on; a finger through a kinematic singularity is one recorded event on the timeline; screenshots at 1280×800 and 390×844.
import { readFileSync } from "node:fs";
import { assert, assertClose, launch, nativeRun, number, openPlayground, shot, suite, value } from "./lib.mjs";

const native = nativeRun("scenarios/fig7_shaping_90.json");

/** Finger 1's middle joint passes through q2 = 0: one recorded finger_singular event. */
const SINGULAR = "sim-core/tests/data/ellipse_finger1_through_q2_zero.json";
const nativeSingular = nativeRun(SINGULAR);

/** Longest wait for a run of 5 simulated seconds to finish in the page (ms). */
const RUN_TIMEOUT = 60_000;

const open = (page, query = "?preset=fig7_shaping_90") => openPlayground(page, query);

async function waitStatus(page, status, timeout = RUN_TIMEOUT) {
  await page.waitForSelector(`body[data-run-status="${status}"]`, { timeout });
}

/** Waits until the shown simulated time reaches `t` (s). */
async function waitTime(page, t, timeout = RUN_TIMEOUT) {
  await page.waitForFunction((t) => Number(document.querySelector('[data-testid="sim-time"]').dataset.value) >= t, t, { timeout });
}

const browser = await launch({ viewport: { width: 1280, height: 800 } });
const { test, fail, finish } = suite();
let gammaChangedAt = 1;

try {
  const { page, errors } = browser;

  await test("Fig. 7 played in frames at 10× gives the native final f_c, φ2 − φ1 and trajectory hash", async () => {
    await open(page);
    assert((await page.inputValue('[data-testid="preset"]')) === "fig7_shaping_90", "the preset picker shows fig7_shaping_90");
    await page.selectOption('[data-testid="speed"]', "10");
    await page.click('[data-testid="play"]');
    await waitStatus(page, "running", 10_000);
    await waitStatus(page, "finished");
    const fc = [await number(page, "fc1"), await number(page, "fc2")];
    for (const i of [0, 1]) {
      assertClose(fc[i], native.final.contact_force_n[i], 1e-9, `final f_c${i + 1} in the page vs grasplab run`, { relative: true });
    }
    const diff = await number(page, "phi-diff");
    assertClose(diff, native.final.finger_angle_diff_deg, 1e-9, "final φ2 − φ1 (deg) vs grasplab run", { relative: true });
    assertClose(await number(page, "phi0"), native.final.phi0_deg, 1e-9, "final φ0 (deg)", { relative: true });
    assertClose(await number(page, "sim-time"), native.end_time_secs, 1e-12, "end time");
    assert((await number(page, "samples")) === native.samples, `samples ${await value(page, "samples")} vs ${native.samples}`);
    const hash = await value(page, "hash");
    assert(/^[0-9a-f]{16}$/.test(native.trajectory_hash ?? ""), `grasplab run --json has a trajectory_hash (${native.trajectory_hash})`);
    assert(hash === native.trajectory_hash, `hash in the page ${hash} vs native ${native.trajectory_hash}`);
    // Played in frames (each advance a frame's wall time × 10), not in one go.
    const frames = await page.evaluate(() => window.grasplab.app.history.length);
    assert(frames === native.samples, `the history has every sample (${frames})`);
    console.log(`     f_c = ${fc.join(", ")} N, φ2 − φ1 = ${diff}°, hash ${hash} = native`);
  });

  await test("the viewer draws sim-core's scene (fingers, contour, contacts, normals, forces) at scrubbed samples", async () => {
    const worst = await page.evaluate(async () => {
      const { poseOfScene } = await import("/geometry.js");
      const { app, viewer, scrubTo } = window.grasplab;
      const m = viewer.pose.contour.length;
      let worst = 0;
      for (const k of [0, 250, 1000, 5000]) {
        // What the viewer draws once the timeline shows sample k, against wasm's sceneAt(k).
        scrubTo(app.history.row(k)[0]);
        const drawn = viewer.pose;
        const s = poseOfScene(app.run.sim.sceneAt(k, m));
        const d = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);
        const all = (a, b, scale = 1) => a.forEach((p, i) => { worst = Math.max(worst, d(p, b[i]) * scale); });
        s.fingers.forEach((pts, i) => all(pts, drawn.fingers[i]));
        all(s.contour, drawn.contour);
        all(s.contacts, drawn.contacts);
        all(s.normals, drawn.normals);
        all(s.tangents, drawn.tangents);
        for (const part of ["total", "normal", "tangential"]) {
          all(s.forces.map((f) => f[part]), drawn.forces.map((f) => f[part]), 1e-3);
        }
        if (drawn.t !== s.t || drawn.r !== s.r) worst = Infinity;
      }
      scrubTo(Infinity);
      return worst;
    });
    assert(worst < 1e-12, `the drawn geometry differs from sceneAt by ${worst}`);
    // The timeline scrubs back: the readout and the plots' cursor follow it.
    await page.fill('[data-testid="timeline"]', "0.5");
    await page.waitForFunction(() => Math.abs(Number(document.querySelector('[data-testid="sim-time"]').dataset.value) - 0.5) < 2e-3, null, { timeout: 5000 });
    const cursor = await page.evaluate(() => window.grasplab.plots.cursorT);
    assertClose(cursor, 0.5, 2e-3, "the plots' cursor after scrubbing");
    await page.keyboard.press("End");
  });

  await test("moving the γs slider mid-run reshapes the fingers: φ2 − φ1 → φ0 + γs (eq. 27)", async () => {
    await open(page);
    await page.selectOption('[data-testid="speed"]', "2");
    await page.click('[data-testid="play"]');
    await waitTime(page, 1.0, 20_000);
    await page.fill('[data-testid="gamma-slider"]', "45");
    await page.waitForFunction(() => /→ 45\.00°/.test(document.querySelector('[data-testid="live-message"]').textContent), null, { timeout: 5000 });
    const changedAt = await page.evaluate(() => window.grasplab.app.lastSet.t);
    gammaChangedAt = changedAt;
    await waitStatus(page, "finished");
    const gs = await number(page, "gamma-s");
    const diff = await number(page, "phi-diff");
    const phi0 = await number(page, "phi0");
    assertClose(gs, 45, 1e-9, "γs at the end (deg)");
    const residual = diff - (phi0 + gs);
    assertClose(residual, 0, 0.01, `eq. 27 residual φ2 − φ1 − (φ0 + γs) (deg) at t = 5 s, γs set at t = ${changedAt.toFixed(3)} s`);
    assert(native.final.finger_angle_diff_deg - diff > 30, `the shaping followed: φ2 − φ1 = ${diff}° (was ${native.final.finger_angle_diff_deg}° at γs = 90°)`);
    for (const i of [1, 2]) assertClose(await number(page, `fc${i}`), 4, 1e-6, `f_c${i} after the change`);
    const predicted = await number(page, "pred-phi-diff");
    assertClose(diff, predicted, 0.05, "φ2 − φ1 vs the predicted rest (the ghost) after the change");
    console.log(`     γs 90° → 45° at t = ${changedAt.toFixed(3)} s: φ2 − φ1 = ${diff.toFixed(6)}°, φ0 = ${phi0.toFixed(6)}°, residual ${residual.toExponential(2)}°`);
  });

  await test("screenshot at 1280×800 (scrubbed back into the reshaping after the γs change)", async () => {
    const t = await page.evaluate(() => {
      const h = window.grasplab.app.history;
      return h.length ? h.cols[0][h.length - 1] : 0;
    });
    assert(t === 5, `the γs run is still shown (t = ${t})`);
    await page.fill('[data-testid="timeline"]', String(gammaChangedAt + 0.45));
    await page.evaluate(() => document.activeElement?.blur());
    await page.waitForTimeout(300);
    const path = await shot(page, "playground-1280x800");
    console.log(`     ${path}`);
  });

  await test("a negative tip radius shows sim-core's message with the field path, and nothing breaks", async () => {
    await open(page);
    await page.fill('[data-testid="tip-radius"]', "-0.01");
    const box = page.locator('[data-testid="scenario-error"]');
    await box.waitFor({ state: "visible", timeout: 5000 });
    const text = (await box.textContent()).trim();
    assert(text.startsWith("hand.tip_radius_m:"), `the message starts with the field path: "${text}"`);
    assert(/must be > 0/.test(text) && /-0\.01/.test(text), `the message says what is wrong: "${text}"`);
    assert((await page.getAttribute('[data-testid="tip-radius"]', "aria-invalid")) === "true", "the input is marked invalid");
    // The page still works: the previous run stays, a valid value clears the message and plays.
    await page.fill('[data-testid="tip-radius"]', "0.01");
    await box.waitFor({ state: "hidden", timeout: 5000 });
    await page.selectOption('[data-testid="speed"]', "max");
    await page.click('[data-testid="play"]');
    await waitStatus(page, "finished");
    assert((await value(page, "hash")) === native.trajectory_hash, "after the fix the run is Fig. 7's again");
    console.log(`     shown: "${text}"`);
  });

  await test("dragging the object sets the initial pose (projected onto contact); too far, sim-core's message shows over the viewer", async () => {
    await open(page);
    const at = (dx, dy) => page.evaluate(([dx, dy]) => {
      const v = window.grasplab.viewer;
      const o = v.pose.object;
      const r = v.canvas.getBoundingClientRect();
      // a point inside the half disk (its arc bulges toward −x), moved by (dx, dy) m
      const p = v.toScreen([o.x - 0.006 + dx, o.y + dy]);
      return [r.left + p[0], r.top + p[1]];
    }, [dx, dy]);
    const x0 = Number(await page.inputValue('[data-testid="object-x"]'));
    const [sx, sy] = await at(0, 0);
    const [ex, ey] = await at(0.0005, 0);
    await page.mouse.move(sx, sy);
    await page.mouse.down();
    await page.mouse.move(ex, ey, { steps: 6 });
    await page.mouse.up();
    await page.waitForFunction((x0) => Math.abs(Number(document.querySelector('[data-testid="object-x"]').value) - x0 - 0.0005) < 1e-4, x0, { timeout: 5000 });
    assert(await page.locator('[data-testid="scenario-error"]').isHidden(), "a small move projects onto contact without an error");
    assert((await page.inputValue('[data-testid="preset"]')) === "", "the dragged scenario is an edited one");
    const [fx, fy] = await at(0.03, 0.01);
    const [gx, gy] = await at(0, 0);
    await page.mouse.move(gx, gy);
    await page.mouse.down();
    await page.mouse.move(fx, fy, { steps: 6 });
    await page.mouse.up();
    const banner = page.locator('[data-testid="viewer-message"]');
    await banner.waitFor({ state: "visible", timeout: 5000 });
    const text = await banner.textContent();
    assert(/^initial: finger \d: /.test(text), `the viewer says why the pose cannot be projected: "${text}"`);
    const x1 = Number(await page.inputValue('[data-testid="object-x"]'));
    assertClose(x1, x0 + 0.0005, 1e-4, "the refused drag leaves the last good pose");
    console.log(`     shown: "${text}"`);
  });

  await test("the estimator controller [23] (Fig. 16) in the page: f_c settles near 7.78 N, no predicted rest", async () => {
    await open(page, "?preset=fig5_estimator");
    await page.selectOption('[data-testid="speed"]', "max");
    await page.click('[data-testid="play"]');
    await waitStatus(page, "finished");
    assertClose(await number(page, "fc1"), 7.7857, 1e-3, "f_c1 at the end (N)");
    // Section III-A for [23]: the force at rest is f_d/(2r)(l + 2r cos φ0), not f_d; it holds.
    assertClose(await number(page, "fd"), await number(page, "fc1"), 1e-4, "[23]'s predicted force at rest (N)");
    assert(await page.isVisible('[data-testid="fc1"].good'), "f_c1 is marked as settled on [23]'s statement");
    assert(/f_d\/\(2r\)/.test(await page.textContent("#readout table")), "the row names [23]'s statement");
    assert(/needs the shaping controller/.test(await page.textContent('[data-testid="readout-note"]')), "the readout says why there is no ghost");
  });

  await test("Samples CSV exports the run: a header of column names and one row per sample", async () => {
    const [download] = await Promise.all([page.waitForEvent("download", { timeout: 10_000 }), page.click('[data-testid="export-csv"]')]);
    const text = (await import("node:fs")).readFileSync(await download.path(), "utf8");
    const lines = text.trim().split("\n");
    const header = lines[0].split(",");
    assert(header[0] === "t_s" && header.includes("f_c_1_n") && header.includes("phi2_minus_phi1_rad"), `header: ${lines[0].slice(0, 80)}…`);
    assert(lines.length === native.samples + 1, `${lines.length - 1} rows`);
    assert(download.suggestedFilename() === "fig5_estimator-samples.csv", download.suggestedFilename());
  });

  await test("the keyboard drives playback: Space plays and pauses, → steps 10 ms, ← scrubs back", async () => {
    await open(page);
    await page.focus('[data-testid="viewer"]');
    await page.keyboard.press("Space");
    await waitStatus(page, "running", 10_000);
    await waitTime(page, 0.3, 10_000); // far enough from t = 0 for ← to go back 0.1 s
    await page.keyboard.press("Space");
    await waitStatus(page, "paused", 10_000);
    const t0 = await number(page, "sim-time");
    await page.keyboard.press("ArrowRight");
    await page.waitForFunction((t0) => Number(document.querySelector('[data-testid="sim-time"]').dataset.value) > t0, t0, { timeout: 5000 });
    const t1 = await number(page, "sim-time");
    assert(t1 - t0 > 0.009 && t1 - t0 < 0.02, `→ stepped by ${t1 - t0} s`);
    await page.keyboard.press("ArrowLeft");
    await page.waitForFunction((t1) => Number(document.querySelector('[data-testid="sim-time"]').dataset.value) < t1 - 0.05, t1, { timeout: 5000 });
    assertClose(await number(page, "sim-time"), t1 - 0.1, 2e-3, "← went back 0.1 s");
    assert((await page.getAttribute('[data-testid="play"]', "aria-pressed")) === "false", "the play button says it is not playing");
  });

  await test("the share link reproduces an edited scenario", async () => {
    await open(page);
    await page.fill('[data-testid="object-x"]', "0.0176");
    await page.waitForFunction(() => location.hash.startsWith("#s="), null, { timeout: 5000 });
    const link = page.url();
    await page.goto("about:blank");
    await page.goto(link);
    await page.waitForSelector("body[data-ready=true]", { timeout: 20_000 });
    const x = await page.inputValue('[data-testid="object-x"]');
    assert(Number(x) === 0.0176, `the link's scenario has x_o = 0.0176 (got ${x})`);
    assert((await page.inputValue('[data-testid="preset"]')) === "", "and is marked as edited");
  });

  await test("a finger through q2 = 0 (the scenario in the share link): one recorded finger_singular mark for finger 1 at t ≈ 0.1212 s on the timeline, and the run finishes; screenshot", async () => {
    const text = JSON.stringify(JSON.parse(readFileSync(SINGULAR, "utf8")));
    await page.goto("about:blank");
    await open(page, `#s=${Buffer.from(text).toString("base64url")}`);
    assert((await page.inputValue('[data-testid="scenario-json"]')).includes("ellipse_finger1_through_q2_zero"), "the link's scenario is loaded");
    await page.selectOption('[data-testid="speed"]', "max");
    await page.click('[data-testid="play"]');
    await waitStatus(page, "finished");
    assert((await value(page, "status")) === "finished", `the status reads ${await value(page, "status")}`);
    const marks = await page.$$eval('[data-testid="event-mark"]', (ms) => ms.map((m) => {
      const r = m.getBoundingClientRect();
      return { kind: m.dataset.kind, finger: m.dataset.finger, action: m.dataset.action, t: Number(m.dataset.time), label: m.getAttribute("aria-label"), x: r.left + r.width / 2 };
    }));
    assert(marks.length === 1, `one mark on the timeline (${JSON.stringify(marks)})`);
    const [mark] = marks;
    assert(mark.kind === "finger_singular" && mark.finger === "1" && mark.action === "record", `a recorded finger_singular of finger 1: ${JSON.stringify(mark)}`);
    assertClose(mark.t, 0.12116761, 1e-6, "the event's time (s)");
    const [expected] = nativeSingular.events;
    assert(nativeSingular.events.length === 1 && expected.kind === "finger_singular", `grasplab run --json has the same one event: ${JSON.stringify(nativeSingular.events)}`);
    assertClose(mark.t, expected.time_secs, 1e-12, "the event's time vs grasplab run (s)");
    const label = "finger_singular (finger 1) at 0.1212 s — recorded";
    assert(mark.label === label, `the mark's label: "${mark.label}"`);
    const listed = await page.$$eval('[data-testid="event"]', (ls) => ls.map((l) => l.textContent));
    assert(listed.length === 1 && listed[0] === label, `the numbers panel lists it: ${JSON.stringify(listed)}`);
    // The mark sits at its time along the track (inset by half the thumb at each end).
    const box = await page.locator('[data-testid="timeline"]').boundingBox();
    const end = await number(page, "sim-time");
    assertClose(end, 2, 1e-12, "the run's end (s)");
    assertClose(mark.x, box.x + 8 + (mark.t / end) * (box.width - 16), 1, "the mark's x on the timeline (px)");
    // A click on the mark shows the event's time.
    await page.click('[data-testid="event-mark"]');
    await page.waitForFunction((t) => Math.abs(Number(document.querySelector('[data-testid="sim-time"]').dataset.value) - t) < 1.5e-3, mark.t, { timeout: 5000 });
    await page.hover('[data-testid="event-mark"]');
    await page.waitForTimeout(200);
    console.log(`     ${label} (native ${expected.time_secs} s); ${await shot(page, "playground-finger-singular-1280x800")}`);
    await page.keyboard.press("End");
  });

  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
} catch (e) {
  fail(e);
} finally {
  await browser.close();
}

// The phone-sized layout: the controls stack under the canvas, nothing is wider than the screen.
const phone = await launch({ viewport: { width: 390, height: 844 } });
try {
  await test("a phone-sized viewport (390×844): controls under the canvas, no sideways scrolling; screenshot; then 1024×768", async () => {
    const { page, errors } = phone;
    await open(page);
    await page.selectOption('[data-testid="speed"]', "max");
    await page.click('[data-testid="play"]');
    await waitStatus(page, "finished");
    const canvas = await page.locator('[data-testid="viewer"]').boundingBox();
    const controls = await page.locator("aside.controls").boundingBox();
    assert(canvas.width <= 390 && canvas.height > 200, `the canvas fits the screen (${canvas.width}×${canvas.height})`);
    assert(controls.y >= canvas.y + canvas.height, "the controls come after the canvas");
    const wide = await page.evaluate(() => document.documentElement.scrollWidth);
    assert(wide <= 390, `the page is ${wide} px wide`);
    await page.evaluate(() => window.scrollTo(0, 0));
    console.log(`     ${await shot(page, "playground-390x844")}`);
    // A tablet width (two columns, the page's height free): the canvas keeps a bounded height.
    await page.setViewportSize({ width: 1024, height: 768 });
    await page.waitForTimeout(500);
    const tablet = await page.locator('[data-testid="viewer"]').boundingBox();
    assert(tablet.height > 250 && tablet.height <= 768 * 0.6, `the canvas at 1024×768 is ${tablet.height} px high`);
    assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
  });
} finally {
  await phone.close();
}

finish();
