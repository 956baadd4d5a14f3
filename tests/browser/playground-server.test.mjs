// The playground against the server: server mode runs Fig. 7 over the live WebSocket (frames arrive, the plots fill, the final numbers agree with WASM and grasplab run, a γs change goes over the socket, a health event arrives as a message and is marked on the timeline as in WASM); a batch run job shows its results and links; a 2-point sweep submitted from the sweep editor finishes and its CSV downloads with one row per run.
import { readFileSync } from "node:fs";
import { assert, assertClose, launch, nativeRun, number, openPlayground, shot, suite, value } from "./lib.mjs";

const native = nativeRun("scenarios/fig7_shaping_90.json");

const open = openPlayground;

/** The live session's `start` (sent) and `frame` (received) messages (test 1's run). */
const session = { start: null, frames: [] };

const browser = await launch({ viewport: { width: 1280, height: 800 } });
const { test, fail, finish } = suite();

try {
  const { page, errors } = browser;

  await test("server mode: Fig. 7 over the live WebSocket, frames plotted, final numbers as in WASM and grasplab run", async () => {
    await open(page, "?preset=fig7_shaping_90&mode=server");
    assert(await page.isChecked('[data-testid="mode-server"]'), "the link's mode=server selects server mode");
    await page.selectOption('[data-testid="speed"]', "max");
    const sockets = [];
    page.on("websocket", (ws) => {
      sockets.push(ws.url());
      const parse = (payload) => (typeof payload === "string" ? JSON.parse(payload) : null);
      ws.on("framesent", ({ payload }) => {
        const msg = parse(payload);
        if (msg?.type === "start") session.start = msg;
      });
      ws.on("framereceived", ({ payload }) => {
        const msg = parse(payload);
        if (msg?.type === "frame") session.frames.push(msg);
      });
    });
    await page.click('[data-testid="play"]');
    await page.waitForSelector('body[data-run-status="finished"]', { timeout: 60_000 });
    assert(sockets.some((u) => u.endsWith("/api/v1/live")), `a live WebSocket was opened (${sockets.join(", ")})`);
    const frames = await page.evaluate(() => window.grasplab.app.live.frames);
    const plotted = await page.evaluate(() => window.grasplab.plots.plots.map((p) => p.data[0].length));
    // speed "max" at 30 frames per second of the server's frame grid: 5 s / (1/30 s) + frame 0
    assert(frames >= 150, `${frames} frames arrived`);
    assert(plotted.every((n) => n === frames), `every plot has every frame (${plotted.join(", ")} of ${frames})`);
    const fc = [await number(page, "fc1"), await number(page, "fc2")];
    const diff = await number(page, "phi-diff");
    for (const i of [0, 1]) {
      assertClose(fc[i], native.final.contact_force_n[i], 1e-9, `f_c${i + 1} at the server's last frame vs grasplab run (= WASM's)`, { relative: true });
    }
    assertClose(diff, native.final.finger_angle_diff_deg, 1e-9, "φ2 − φ1 (deg) at the last frame", { relative: true });
    assertClose(await number(page, "sim-time"), native.end_time_secs, 1e-9, "the last frame's time");
    console.log(`     ${frames} frames; f_c = ${fc.join(", ")} N, φ2 − φ1 = ${diff}° (native ${native.final.finger_angle_diff_deg}°)`);
  });

  await test("server mode: the drawn geometry of a frame is wasm's geometry of that frame's state", async () => {
    assert(session.start && session.frames.length >= 150, `the session's messages were seen (${session.frames.length} frames)`);
    const { frames } = session;
    const picked = [0, 1, 40, Math.floor(frames.length / 2), frames.length - 1].map((k) => frames[k]);
    const result = await page.evaluate(async ({ scenario, picked }) => {
      const { Geometry } = await import("/pkg/grasplab_wasm.js");
      const { poseOfScene } = await import("/geometry.js");
      const { app, viewer, scrubTo } = window.grasplab;
      // The model built afresh from the scenario the session was started with, and each
      // frame's own state.
      const geometry = new Geometry(JSON.stringify(scenario));
      const m = viewer.pose.contour.length;
      let worst = 0;
      const d = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);
      const all = (a, b, scale = 1) => a.forEach((p, i) => { worst = Math.max(worst, d(p, b[i]) * scale); });
      const times = [];
      for (const f of picked) {
        const o = f.state.object;
        const x = [...f.state.q_rad.flat(), o.x_m, o.y_m, o.theta_rad];
        const forces = [...f.observables.f_n, ...f.observables.lambda_n];
        const want = poseOfScene(geometry.sceneOf(f.t, x, forces, m));
        scrubTo(f.t);
        const drawn = viewer.pose;
        times.push([drawn.t, f.t]);
        want.fingers.forEach((pts, i) => all(pts, drawn.fingers[i]));
        all(want.contour, drawn.contour);
        all(want.contacts, drawn.contacts);
        all(want.normals, drawn.normals);
        all(want.tangents, drawn.tangents);
        for (const part of ["total", "normal", "tangential"]) {
          all(want.forces.map((f) => f[part]), drawn.forces.map((f) => f[part]), 1e-3);
        }
        if (drawn.object.theta !== o.theta_rad) worst = Infinity;
      }
      geometry.free();
      scrubTo(Infinity);
      return { worst, times, source: app.live?.geometry ? "session" : "page" };
    }, { scenario: session.start.scenario, picked });
    assert(result.source === "session", "server frames are drawn through the session's Geometry");
    for (const [drawn, sent] of result.times) assert(drawn === sent, `the frame at t = ${sent} s is the one drawn (${drawn})`);
    assert(result.worst < 1e-12, `the drawn geometry differs from wasm's geometry of the frames' states by ${result.worst}`);
    // No kinematics left in the page's geometry module: every point and vector is wasm's.
    const js = readFileSync("web/geometry.js", "utf8");
    for (const banned of ["Math.cos", "Math.sin", "Math.atan2", "length_m", "phi_t"]) {
      assert(!js.includes(banned), `web/geometry.js does not use ${banned}`);
    }
    console.log(`     ${picked.length} frames drawn as wasm's Geometry of their states (worst ${result.worst.toExponential(2)})`);
  });

  await test("server mode: a γs change goes over the socket and the run settles on eq. 27", async () => {
    await page.selectOption('[data-testid="speed"]', "5");
    // The speed is fixed at a session's start: leave server mode and come back for a new one.
    await page.check('[data-testid="mode-wasm"]');
    await page.check('[data-testid="mode-server"]');
    await page.click('[data-testid="play"]');
    await page.waitForFunction(() => Number(document.querySelector('[data-testid="sim-time"]').dataset.value) >= 1, null, { timeout: 20_000 });
    await page.fill('[data-testid="gamma-number"]', "120");
    await page.dispatchEvent('[data-testid="gamma-number"]', "change");
    await page.waitForFunction(() => /→ 120\.00°/.test(document.querySelector('[data-testid="live-message"]').textContent), null, { timeout: 5000 });
    await page.waitForSelector('body[data-run-status="finished"]', { timeout: 30_000 });
    const gs = await number(page, "gamma-s");
    const residual = (await number(page, "phi-diff")) - ((await number(page, "phi0")) + gs);
    assertClose(gs, 120, 1e-9, "γs at the end");
    assertClose(residual, 0, 0.01, "eq. 27 residual (deg)");
    assertClose(await number(page, "pred-phi-diff"), await number(page, "phi-diff"), 0.05, "the ghost (predicted rest under the new γs) vs the server's last frame, φ2 − φ1 (deg)");
    console.log(`     eq. 27 residual ${residual.toExponential(2)}° after γs → 120° over the socket`);
  });

  await test("server mode: a finger through q2 = 0 sends one finger_singular event, marked on the timeline as in WASM", async () => {
    const file = "sim-core/tests/data/ellipse_finger1_through_q2_zero.json";
    const [expected] = nativeRun(file).events;
    const text = JSON.stringify(JSON.parse(readFileSync(file, "utf8")));
    const messages = [];
    page.on("websocket", (ws) => ws.on("framereceived", ({ payload }) => {
      const msg = typeof payload === "string" ? JSON.parse(payload) : null;
      if (msg?.type === "event") messages.push(msg);
    }));
    await page.goto("about:blank");
    await open(page, `?mode=server#s=${Buffer.from(text).toString("base64url")}`);
    await page.selectOption('[data-testid="speed"]', "max");
    await page.click('[data-testid="play"]');
    await page.waitForSelector('body[data-run-status="finished"]', { timeout: 60_000 });
    assert(messages.length === 1 && messages[0].event.kind === "finger_singular", `one event message: ${JSON.stringify(messages)}`);
    const marks = await page.$$eval('[data-testid="event-mark"]', (ms) => ms.map((m) => ({ kind: m.dataset.kind, finger: m.dataset.finger, action: m.dataset.action, t: Number(m.dataset.time), label: m.getAttribute("aria-label") })));
    assert(marks.length === 1, `one mark on the timeline (${JSON.stringify(marks)})`);
    const [mark] = marks;
    assert(mark.kind === "finger_singular" && mark.finger === "1" && mark.action === "record", `a recorded finger_singular of finger 1: ${JSON.stringify(mark)}`);
    assertClose(mark.t, expected.time_secs, 1e-12, "the event's time vs grasplab run (s)");
    assert(mark.label === "finger_singular (finger 1) at 0.1212 s — recorded", `the mark's label: "${mark.label}"`);
    const listed = await page.$$eval('[data-testid="event"]', (ls) => ls.map((l) => l.textContent));
    assert(listed.length === 1 && listed[0] === mark.label, `the numbers panel lists it: ${JSON.stringify(listed)}`);
    console.log(`     event message at frame t = ${messages[0].t}: ${mark.label}`);
  });

  await test("a run job: submitted, followed to succeeded, summary shown, links to CSV, figures and Rerun", async () => {
    await open(page, "?preset=fig7_shaping_90");
    await page.click('[data-testid="submit-run"]');
    const job = page.locator('li.job[data-kind="run"]').first();
    await job.locator('[data-testid="job-final"]').waitFor({ timeout: 60_000 });
    assert((await job.getAttribute("data-state")) === "succeeded", `the job succeeded (${await job.getAttribute("data-state")})`);
    const id = await job.getAttribute("data-job-id");
    const final = await job.locator('[data-testid="job-final"]').textContent();
    assert(/f_c = 4, 4 N/.test(final), `the job's final line: ${final}`);
    assert((await job.locator('[data-testid="job-rerun"]').getAttribute("href")) === `rerun.html?job=${id}`, "Open in Rerun links rerun.html?job=ID");
    const csv = await page.evaluate(async (href) => (await fetch(href)).text(), await job.locator('[data-testid="job-csv"]').getAttribute("href"));
    assert(csv.trim().split("\n").length === native.samples + 1, `samples.csv has ${native.samples} rows and a header`);
  });

  await test("a 2-point sweep from the sweep editor finishes and its CSV downloads with one row per run", async () => {
    await page.fill('[data-testid="sweep-path"]', "controller.gamma_s_deg");
    await page.fill('[data-testid="sweep-values"]', "45, 90");
    await page.click('[data-testid="submit-sweep"]');
    const job = page.locator('li.job[data-kind="sweep"]').first();
    await job.locator('[data-testid="sweep-table"]').waitFor({ timeout: 120_000 });
    assert((await job.getAttribute("data-state")) === "succeeded", "the sweep succeeded");
    const rows = await job.locator('[data-testid="sweep-table"] tbody tr').count();
    assert(rows === 2, `the per-run table has ${rows} rows`);
    const href = await job.locator('[data-testid="job-csv"]').getAttribute("href");
    const [download] = await Promise.all([
      page.waitForEvent("download", { timeout: 20_000 }),
      page.evaluate((href) => {
        const a = document.createElement("a");
        a.href = href;
        a.download = "";
        document.body.append(a);
        a.click();
        a.remove();
      }, href),
    ]);
    const path = await download.path();
    const text = (await import("node:fs")).readFileSync(path, "utf8");
    const lines = text.trim().split("\n");
    const header = lines[0].split(",");
    assert(lines.length === 3, `the CSV has a header and 2 rows: ${lines.length} lines`);
    const col = (name) => header.indexOf(name);
    assert(col("controller.gamma_s_deg") > 0 && col("f_c_1_n") > 0 && col("phi2_minus_phi1_rad") > 0, `header: ${lines[0]}`);
    const cells = lines.slice(1).map((l) => l.split(","));
    assert(cells.map((c) => Number(c[col("controller.gamma_s_deg")])).join() === "45,90", "one row per γs");
    assert(cells.every((c) => c[col("status")] === "finished"), "both runs finished");
    assertClose(Number(cells[1][col("phi2_minus_phi1_rad")]) * 180 / Math.PI, native.final.finger_angle_diff_deg, 1e-9, "the γs = 90° row's φ2 − φ1 (rad in the CSV) = Fig. 7's (deg in the summary)", { relative: true });
    await shot(page, "playground-jobs-1280x800");
    console.log(`     ${download.suggestedFilename()}: ${lines.length - 1} rows`);
  });

  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
} catch (e) {
  fail(e);
} finally {
  await browser.close();
}

finish();
