// The playground against the server: server mode runs Fig. 7 over the live WebSocket (binary frames carry every sample, the page's history holds exactly the samples of the in-browser run of the same scenario, bit for bit, with its trajectory hash; the plots fill as in the browser; the final numbers agree with WASM and grasplab run; a γs change goes over the socket; a health event arrives as a message and is marked on the timeline as in WASM); a batch run job shows its results and links; a 2-point sweep submitted from the sweep editor finishes, its plot shows the chosen columns (a bad choice refused with the field), and its CSV downloads with one row per run.
import { readFileSync } from "node:fs";
import { assert, assertClose, launch, nativeRun, number, openPlayground, shot, suite, value } from "./lib.mjs";

const native = nativeRun("scenarios/fig7_shaping_90.json");

const open = openPlayground;

/** The live session's `start` (sent) and `started` messages and its binary frames' headers (test 1's run). */
const session = { start: null, started: null, frames: [] };

/** The header of a binary frame (docs/live-protocol.md), read here on its own. */
function frameHeader(bytes) {
  const magic = [...bytes.subarray(0, 4)].join(",");
  return {
    magic,
    width: bytes.readUInt32LE(4),
    seq: Number(bytes.readBigUInt64LE(8)),
    first: Number(bytes.readBigUInt64LE(16)),
    count: bytes.readUInt32LE(24),
    missed: Number(bytes.readBigUInt64LE(32)),
    t: bytes.readDoubleLE(40),
    length: bytes.length,
  };
}

const browser = await launch({ viewport: { width: 1280, height: 800 } });
const { test, fail, finish } = suite();

try {
  const { page, errors } = browser;

  await test("server mode: Fig. 7 over the live WebSocket, every sample in binary frames, plotted as in the browser, final numbers as in WASM and grasplab run", async () => {
    await open(page, "?preset=fig7_shaping_90&mode=server");
    assert(await page.isChecked('[data-testid="mode-server"]'), "the link's mode=server selects server mode");
    await page.selectOption('[data-testid="speed"]', "max");
    const sockets = [];
    page.on("websocket", (ws) => {
      sockets.push(ws.url());
      ws.on("framesent", ({ payload }) => {
        const msg = typeof payload === "string" ? JSON.parse(payload) : null;
        if (msg?.type === "start") session.start = msg;
      });
      ws.on("framereceived", ({ payload }) => {
        if (typeof payload !== "string") session.frames.push(frameHeader(payload));
        else if (JSON.parse(payload).type === "started") session.started = JSON.parse(payload);
      });
    });
    await page.click('[data-testid="play"]');
    await page.waitForSelector('body[data-run-status="finished"]', { timeout: 60_000 });
    assert(sockets.some((u) => u.endsWith("/api/v1/live")), `a live WebSocket was opened (${sockets.join(", ")})`);
    assert(session.start?.format === "binary" && session.start.columns === undefined, `the page subscribes to binary frames of every column: ${JSON.stringify({ format: session.start?.format, columns: session.start?.columns })}`);
    const { frames } = session;
    const width = session.started.columns.length;
    assert(frames.length >= 150, `${frames.length} binary frames arrived`);
    let next = 0;
    for (const f of frames) {
      assert(f.magic === "71,76,70,1" && f.width === width && f.missed === 0 && f.first === next, `frame ${f.seq}: GLF v1, ${f.width} columns, rows from ${f.first} (expected ${next}), ${f.missed} missed`);
      assert(f.length === 48 + 8 * f.count * f.width, `frame ${f.seq}: 48 bytes and its rows`);
      next += f.count;
    }
    assert(next === native.samples, `the frames carry every sample (${next} of ${native.samples})`);
    const seen = await page.evaluate(() => {
      const { app, plots } = window.grasplab;
      return { live: { frames: app.live.frames, samples: app.live.samples, missed: app.live.missed }, history: app.history.length, plotted: plots.plots.map((p) => p.data[0].length) };
    });
    assert(seen.live.frames === frames.length && seen.live.samples === native.samples && seen.live.missed === 0, `the page read them all: ${JSON.stringify(seen.live)}`);
    assert(seen.history === native.samples, `the history has every sample (${seen.history})`);
    assert(seen.plotted.every((n) => n === native.samples), `every plot has every sample, as in the browser (${seen.plotted.join(", ")})`);
    const fc = [await number(page, "fc1"), await number(page, "fc2")];
    const diff = await number(page, "phi-diff");
    for (const i of [0, 1]) {
      assertClose(fc[i], native.final.contact_force_n[i], 1e-9, `f_c${i + 1} at the server's last sample vs grasplab run (= WASM's)`, { relative: true });
    }
    assertClose(diff, native.final.finger_angle_diff_deg, 1e-9, "φ2 − φ1 (deg) at the last sample", { relative: true });
    assertClose(await number(page, "sim-time"), native.end_time_secs, 1e-9, "the last sample's time");
    assert((await value(page, "hash")) === native.trajectory_hash, `the session's hash ${await value(page, "hash")} is grasplab run's ${native.trajectory_hash}`);
    console.log(`     ${frames.length} binary frames, ${next} samples; f_c = ${fc.join(", ")} N, φ2 − φ1 = ${diff}° (native ${native.final.finger_angle_diff_deg}°)`);
  });

  await test("server mode: the samples kept are the in-browser run's of the same scenario, bit for bit", async () => {
    const result = await page.evaluate(async (scenario) => {
      const { Sim } = await import("/pkg/grasplab_wasm.js");
      const { app } = window.grasplab;
      // The in-browser run of the scenario the session was started with, to its end in one go.
      const sim = new Sim(JSON.stringify(scenario));
      sim.runToEnd();
      const want = sim.samplesSince(0);
      const width = sim.columnCount();
      const names = sim.columnNames();
      const h = app.history;
      const bits = new BigUint64Array(2);
      const f = new Float64Array(bits.buffer);
      let differ = 0;
      let firstDiffer = null;
      for (let k = 0; k < h.length; k++) {
        for (let j = 0; j < width; j++) {
          f[0] = h.cols[j][k];
          f[1] = want[k * width + j];
          if (bits[0] !== bits[1]) {
            differ += 1;
            firstDiffer ??= { k, column: names[j], server: f[0], browser: f[1] };
          }
        }
      }
      const out = { rows: h.length, wantRows: want.length / width, differ, firstDiffer, hash: sim.trajectoryHash(), serverHash: app.live.summary?.trajectory_hash, sameNames: names.join() === app.live.started.columns.join() };
      sim.free();
      return out;
    }, session.start.scenario);
    assert(result.sameNames, "the session's columns are the in-browser run's");
    assert(result.rows === result.wantRows, `as many samples as the in-browser run (${result.rows} vs ${result.wantRows})`);
    assert(result.differ === 0, `every value is the in-browser run's bit for bit (${result.differ} differ; first ${JSON.stringify(result.firstDiffer)})`);
    assert(result.serverHash === result.hash, `the session's trajectory hash ${result.serverHash} is the in-browser run's ${result.hash}`);
    console.log(`     ${result.rows} samples × ${session.started.columns.length} columns equal bit for bit; hash ${result.hash}`);
  });

  await test("server mode: a frame that says samples were missed (a slow page): the rows that came are kept in place, the missed ones counted", async () => {
    const got = await page.evaluate(async () => {
      const { readFrame } = await import("/live-run.js");
      const { History } = await import("/history.js");
      // Binary frames of 2 columns as docs/live-protocol.md lays them out.
      const frame = (seq, first, count, missed) => {
        const buffer = new ArrayBuffer(48 + 16 * count);
        const v = new DataView(buffer);
        [0x47, 0x4c, 0x46, 1].forEach((b, i) => v.setUint8(i, b));
        v.setUint32(4, 2, true);
        v.setBigUint64(8, BigInt(seq), true);
        v.setBigUint64(16, BigInt(first), true);
        v.setUint32(24, count, true);
        v.setBigUint64(32, BigInt(missed), true);
        v.setFloat64(40, (first + count) / 1000, true);
        const rows = new Float64Array(buffer, 48);
        for (let r = 0; r < count; r++) rows.set([(first + r) / 1000, first + r], 2 * r);
        return buffer;
      };
      const h = new History(3);
      const read = [frame(0, 0, 4, 0), frame(2, 10, 3, 6)].map(readFrame);
      // Subscribed columns 2 and 0 of the page's 3 (column 1 stays NaN).
      for (const f of read) h.appendRows(f.rows, { width: f.width, map: [0, 2], first: f.first });
      return { missed: h.missed, next: h.next, length: h.length, t: [...h.column(0)], c2: [...h.column(2)], c1: [...h.column(1)], inPlace: read[1].rows.byteOffset, header: read[1] };
    });
    assert(got.missed === 6 && got.next === 13 && got.length === 7, `6 missed, 7 kept, next 13: ${JSON.stringify(got)}`);
    assert(got.c2.join() === "0,1,2,3,10,11,12" && got.c1.every(Number.isNaN), `the rows that came, in their columns: ${got.c2.join()}`);
    assert(got.inPlace === 48 && got.header.seq === 2 && got.header.missed === 6 && got.header.t === 0.013, `rows read in place after the header: ${JSON.stringify(got.header)}`);
  });

  await test("server mode: the drawn geometry of a sample is wasm's geometry of that sample's state", async () => {
    const result = await page.evaluate(async (scenario) => {
      const { Geometry } = await import("/pkg/grasplab_wasm.js");
      const { poseOfScene, stateOfRow } = await import("/geometry.js");
      const { app, viewer, scrubTo } = window.grasplab;
      // The model built afresh from the scenario the session was started with, and each
      // sample's own state.
      const geometry = new Geometry(JSON.stringify(scenario));
      const m = viewer.pose.contour.length;
      let worst = 0;
      const d = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);
      const all = (a, b, scale = 1) => a.forEach((p, i) => { worst = Math.max(worst, d(p, b[i]) * scale); });
      const times = [];
      const h = app.history;
      for (const k of [0, 1, 40, Math.floor(h.length / 2), h.length - 1]) {
        const row = h.row(k);
        const s = stateOfRow(app.dc, row);
        const want = poseOfScene(geometry.sceneOf(s.t, s.x, s.forces, m));
        scrubTo(s.t);
        const drawn = viewer.pose;
        times.push([drawn.t, s.t]);
        want.fingers.forEach((pts, i) => all(pts, drawn.fingers[i]));
        all(want.contour, drawn.contour);
        all(want.contacts, drawn.contacts);
        all(want.normals, drawn.normals);
        all(want.tangents, drawn.tangents);
        for (const part of ["total", "normal", "tangential"]) {
          all(want.forces.map((f) => f[part]), drawn.forces.map((f) => f[part]), 1e-3);
        }
        if (drawn.object.theta !== s.x[s.x.length - 1]) worst = Infinity;
      }
      geometry.free();
      scrubTo(Infinity);
      return { worst, times, source: app.live?.geometry ? "session" : "page" };
    }, session.start.scenario);
    assert(result.source === "session", "server samples are drawn through the session's Geometry");
    for (const [drawn, sent] of result.times) assert(drawn === sent, `the sample at t = ${sent} s is the one drawn (${drawn})`);
    assert(result.worst < 1e-12, `the drawn geometry differs from wasm's geometry of the samples' states by ${result.worst}`);
    // No kinematics left in the page's geometry module: every point and vector is wasm's.
    const js = readFileSync("web/geometry.js", "utf8");
    for (const banned of ["Math.cos", "Math.sin", "Math.atan2", "length_m", "phi_t"]) {
      assert(!js.includes(banned), `web/geometry.js does not use ${banned}`);
    }
    console.log(`     ${result.times.length} samples drawn as wasm's Geometry of their states (worst ${result.worst.toExponential(2)})`);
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
    // At 5× every sample arrives too (the plots are as fine as the in-browser run's).
    const kept = await page.evaluate(() => ({ history: window.grasplab.app.history.length, missed: window.grasplab.app.live.missed }));
    assert(kept.history === native.samples && kept.missed === 0, `at 5×: ${kept.history} samples kept of ${native.samples}, ${kept.missed} missed`);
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

  await test("a 2-point sweep from the sweep editor finishes, its plot shows the chosen columns (a bad choice refused naming y), and its CSV downloads with one row per run", async () => {
    await page.fill('[data-testid="sweep-path"]', "controller.gamma_s_deg");
    await page.fill('[data-testid="sweep-values"]', "45, 90");
    await page.click('[data-testid="submit-sweep"]');
    const job = page.locator('li.job[data-kind="sweep"]').first();
    await job.locator('[data-testid="sweep-table"]').waitFor({ timeout: 120_000 });
    assert((await job.getAttribute("data-state")) === "succeeded", "the sweep succeeded");
    const rows = await job.locator('[data-testid="sweep-table"] tbody tr').count();
    assert(rows === 2, `the per-run table has ${rows} rows`);
    // The sweep's plot: the server's SVG of the chosen columns, redrawn when they change.
    const shownPlot = async (query) => page.waitForFunction(([id, q]) => {
      const img = document.querySelector(`li.job[data-job-id="${id}"] [data-testid="sweep-plot"]`);
      return img && img.complete && img.naturalWidth > 0 && (img.dataset.query ?? "").includes(q) && img.naturalWidth;
    }, [await job.getAttribute("data-job-id"), query], { timeout: 30_000 });
    const width = await (await shownPlot("value=phi0_rad")).jsonValue();
    assert(width === 1200, `the plot is the figures' 1200 px wide: ${width}`);
    const xs = await job.locator('[data-testid="plot-x"] option').allTextContents();
    assert(xs.join() === "controller.gamma_s_deg", `x offers the swept parameters: ${xs}`);
    await job.locator('[data-testid="plot-value"]').selectOption("f_c_1_n");
    await shownPlot("value=f_c_1_n");
    const svg = await page.evaluate(async (href) => (await fetch(href)).text(), await job.locator('[data-testid="plot-svg"]').getAttribute("href"));
    assert(svg.includes("f_c1 (N)") && svg.includes("finished (2 runs)"), "the SVG plots f_c1 of both runs");
    await job.locator('[data-testid="plot-y"]').selectOption("controller.gamma_s_deg");
    const refusal = job.locator('[data-testid="plot-error"]');
    await refusal.waitFor({ state: "visible", timeout: 20_000 });
    const message = await refusal.textContent();
    assert(message.startsWith("y: ") && message.includes("already the x parameter"), `the refusal names y: ${message}`);
    // That 422 was asked for: out of the page's errors.
    const refused = errors.findIndex((e) => e.startsWith("HTTP 422 ") && e.includes("/plot.svg?"));
    assert(refused >= 0, "the refused plot request was seen");
    errors.splice(refused, 1);
    await job.locator('[data-testid="plot-y"]').selectOption("");
    await refusal.waitFor({ state: "hidden", timeout: 20_000 });
    await job.locator('[data-testid="sweep-plot"]').scrollIntoViewIfNeeded();
    await shot(page, "playground-sweep-plot-1280x800");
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
