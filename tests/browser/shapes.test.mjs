// The object shape panel in the browser: a contour drawn with synthetic pointer events is fitted by wasm, used in the scenario (the share link carries it inline, Save gives its JSON) and run to the native trajectory hash, in the page and as a batch job; an SVG dropped and a CSV opened in the page give the shape `grasplab shape import` writes for the same file; a non-convex drawing gets the hull offer; editing and undo; the three controllers side by side on an imported shape, each pane's hash the CLI's; a bad file gets the importer's message; a 390×844 touch screen draws with touch events. Screenshots of each state.
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { basename, join } from "node:path";
import { assert, env, launch, nativeRun, openPlayground, shot, suite, value } from "./lib.mjs";

const FIXTURES = "tests/data/shapes";
const tmp = mkdtempSync(join(tmpdir(), "grasplab-shapes-"));

/** `grasplab shape import FILE --out …` (with `extra` flags): the shape it writes. */
function cliImport(file, extra = []) {
  const out = join(tmp, "shape.json");
  execFileSync(env().bin, ["shape", "import", file, "--out", out, ...extra], { encoding: "utf8" });
  return JSON.parse(readFileSync(out, "utf8"));
}

/** The contour `[[x, y], …]` (CSS px in the page) of a closed curve around the canvas centre:
 * `radius(angle)` as a fraction of the canvas width. */
async function curveOnCanvas(page, radius, n = 48) {
  const box = await page.locator('[data-testid="shape-canvas"]').boundingBox();
  const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
  return Array.from({ length: n }, (_, k) => {
    const a = (2 * Math.PI * k) / n;
    const r = radius(a) * box.width;
    return [cx + r * Math.cos(a), cy - r * Math.sin(a)];
  });
}

/** Draws `points` with the mouse: pointerdown, pointermove along them, pointerup. */
async function drawWithMouse(page, points) {
  await page.click('[data-testid="shape-draw"]');
  await page.mouse.move(...points[0]);
  await page.mouse.down();
  for (const p of points.slice(1)) await page.mouse.move(...p, { steps: 2 });
  await page.mouse.up();
}

/** Drops the file at `path` on the shape canvas (a drop event carrying it, as a drag from the
 * desktop does). */
async function dropFile(page, path) {
  const bytes = [...readFileSync(path)];
  await page.evaluate(([name, data]) => {
    const transfer = new DataTransfer();
    transfer.items.add(new File([new Uint8Array(data)], name));
    const canvas = document.querySelector('[data-testid="shape-canvas"]');
    canvas.dispatchEvent(new DragEvent("drop", { dataTransfer: transfer, bubbles: true, cancelable: true }));
  }, [basename(path), bytes]);
}

const shownShape = async (page) => JSON.parse(await page.textContent('[data-testid="shape-json"]'));
const convexFlag = (page) => page.getAttribute('[data-testid="panel-shape"]', "data-convex");
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

/** Waits until the run shown has ended (finished or stopped). */
async function waitEnded(page) {
  await page.waitForFunction(() => !["running", "ready", "paused", undefined].includes(document.body.dataset.runStatus) && window.grasplab.app.history.length > 1, null, { timeout: 120_000 });
}

const { test, fail, finish } = suite();
const browser = await launch({ viewport: { width: 1280, height: 800 } });
let drawn = null;
try {
  const { page, errors } = browser;
  await openPlayground(page, "?preset=fig7_shaping_90");
  await page.locator('[data-testid="panel-shape"]').scrollIntoViewIfNeeded();

  await test("a contour drawn with the mouse is convex, used in the scenario and runs to the native hash", async () => {
    // A slightly egg-shaped closed curve, 40 mm across (the canvas shows 100 mm).
    await drawWithMouse(page, await curveOnCanvas(page, (a) => 0.2 + 0.02 * Math.cos(a)));
    assert((await convexFlag(page)) === "true", `the drawing is convex (${await page.textContent('[data-testid="shape-message"]')})`);
    const shape = await shownShape(page);
    assert(shape.type === "rounded_polygon" && shape.vertices_m.length >= 10, `a rounded polygon of ${shape.vertices_m.length} vertices`);
    console.log(`     ${await shot(page, "shapes-drawn-1280x800")}`);
    await page.click('[data-testid="shape-use"]');
    const scenario = await page.evaluate(() => window.grasplab.app.scenario);
    assert(same(scenario.object.shape, shape), "the scenario's object is the drawn shape");
    assert(scenario.initial.placement === "auto" && scenario.object.mass_from_density_kg_per_m2 > 0, "placed automatically, mass from the density");
    const link = await page.evaluate(() => location.hash);
    assert(link.startsWith("#s="), `the share link carries the scenario inline (${link.slice(0, 12)}…)`);
    const linked = JSON.parse(Buffer.from(link.slice(3), "base64url").toString("utf8"));
    assert(same(linked.object.shape, shape), "the share link's scenario has the drawn shape inline");
    const [saved] = await Promise.all([page.waitForEvent("download", { timeout: 15_000 }), page.click('[data-testid="shape-save"]')]);
    assert(saved.suggestedFilename() === "shape.json", saved.suggestedFilename());
    assert(same(JSON.parse(readFileSync(await saved.path(), "utf8")), shape), "the saved JSON is the shape");
    await page.selectOption('[data-testid="speed"]', "max");
    await page.click('[data-testid="play"]');
    await waitEnded(page);
    const file = join(tmp, "drawn.json");
    writeFileSync(file, JSON.stringify(scenario));
    const native = nativeRun(file);
    const hash = await value(page, "hash");
    assert(hash === native.trajectory_hash, `page hash ${hash} vs grasplab run ${native.trajectory_hash} (${native.status})`);
    console.log(`     ${native.status}, hash ${hash} = native; ${await shot(page, "shapes-drawn-run-1280x800")}`);
    drawn = { hash, status: native.status };
  });

  await test("the drawn shape submitted as a batch job runs on the server to the same hash", async () => {
    await page.click('[data-testid="submit-run"]');
    const job = page.locator('li.job[data-kind="run"]').first();
    await job.locator('[data-testid="job-final"]').waitFor({ timeout: 120_000 });
    assert((await job.getAttribute("data-state")) === "succeeded", `the job succeeded (${await job.getAttribute("data-state")})`);
    const id = await job.getAttribute("data-job-id");
    const summary = await page.evaluate(async (i) => (await fetch(`/api/v1/jobs/${i}/summary`)).json(), id);
    assert(summary.trajectory_hash === drawn.hash, `the job's hash ${summary.trajectory_hash} vs the page's ${drawn.hash}`);
    assert(summary.status === drawn.status, `the job's status ${summary.status} vs ${drawn.status}`);
    await job.scrollIntoViewIfNeeded();
    console.log(`     job ${id.slice(0, 8)}: ${summary.status}, hash ${summary.trajectory_hash}; ${await shot(page, "shapes-drawn-job-1280x800")}`);
    await page.locator('[data-testid="panel-shape"]').scrollIntoViewIfNeeded();
  });

  await test("editing: drag a point, undo restores it; delete a point", async () => {
    await page.click('[data-testid="shape-edit"]');
    const before = await shownShape(page);
    const box = await page.locator('[data-testid="shape-canvas"]').boundingBox();
    // The drawing's first point is at angle 0: right of the centre by 0.22 of the width.
    const p = [box.x + box.width / 2 + 0.22 * box.width, box.y + box.height / 2];
    await page.mouse.move(...p);
    await page.mouse.down();
    await page.mouse.move(p[0] + 0.08 * box.width, p[1], { steps: 4 });
    await page.mouse.up();
    const moved = await shownShape(page);
    assert(!same(moved, before), "moving a point changes the fit");
    await page.click('[data-testid="shape-undo"]');
    assert(same(await shownShape(page), before), "undo restores the shape");
    await page.mouse.click(...p);
    await page.click('[data-testid="shape-delete"]');
    assert(!same(await shownShape(page), before), "deleting the selected point changes the fit");
    console.log(`     ${await shot(page, "shapes-edited-1280x800")}`);
  });

  await test("a non-convex drawing shows its pockets and the hull offer, which loads the hull", async () => {
    // A five-pointed star: five pockets.
    await drawWithMouse(page, await curveOnCanvas(page, (a) => 0.13 + 0.07 * Math.cos(5 * a), 60));
    assert((await convexFlag(page)) === "false", "the star is not convex");
    assert(await page.isVisible('[data-testid="shape-hull"]'), "the hull is offered");
    assert(await page.isDisabled('[data-testid="shape-use"]'), "the drawing itself cannot be used");
    const message = await page.textContent('[data-testid="shape-message"]');
    assert(/Not convex at 5 places/.test(message), message);
    console.log(`     ${message.slice(0, 90)}…; ${await shot(page, "shapes-nonconvex-1280x800")}`);
    await page.click('[data-testid="shape-hull"]');
    const shape = await shownShape(page);
    const scenario = await page.evaluate(() => window.grasplab.app.scenario);
    assert(same(scenario.object.shape, shape), "the hull is the scenario's object");
  });

  for (const [name, how] of [["egg.svg", "dropped"], ["rounded.csv", "opened"], ["notched.csv", "opened"]]) {
    await test(`${name} ${how} in the page equals grasplab shape import`, async () => {
      if (how === "dropped") await dropFile(page, join(FIXTURES, name));
      else await page.setInputFiles('[data-testid="shape-file"]', join(FIXTURES, name));
      await page.waitForFunction((n) => document.querySelector('[data-testid="shape-message"]').textContent.includes(n), name);
      const cli = cliImport(join(FIXTURES, name), name === "notched.csv" ? ["--hull"] : []);
      const shown = await shownShape(page);
      assert(same(shown, cli), `${name}: the page's shape equals the CLI's`);
      assert((await convexFlag(page)) === String(name !== "notched.csv"), `${name}: convex flag`);
      console.log(`     ${shown.vertices_m.length} vertices, equal; ${await shot(page, `shapes-import-${name.replace(".", "-")}-1280x800`)}`);
    });
  }

  await test("an imported shape used, the three controllers side by side on it: each pane's hash is grasplab run's of its scenario in the exported set", async () => {
    await page.setInputFiles('[data-testid="shape-file"]', join(FIXTURES, "rounded.csv"));
    await page.waitForFunction(() => document.querySelector('[data-testid="panel-shape"]').dataset.convex === "true");
    await page.click('[data-testid="shape-use"]');
    await page.selectOption('[data-testid="compare-speed"]', "max");
    await page.click('[data-testid="compare-run"]');
    await page.waitForSelector('[data-testid="compare"][data-state="done"]', { timeout: 120_000 });
    const panes = await page.$$eval('[data-testid="compare-pane"]', (ps) => ps.map((p) => ({ law: p.dataset.law, status: p.dataset.status, hash: p.dataset.hash })));
    const [set] = await Promise.all([page.waitForEvent("download", { timeout: 15_000 }), page.click('[data-testid="compare-json"]')]);
    const sweep = JSON.parse(readFileSync(await set.path(), "utf8"));
    assert(same(sweep.base.object.shape, cliImport(join(FIXTURES, "rounded.csv"))), "the set's object is the CLI's import of rounded.csv");
    const controllers = sweep.parameters[0].values;
    assert(panes.length === 3 && controllers.length === 3, `${panes.length} panes, ${controllers.length} runs in the set`);
    for (const [i, pane] of panes.entries()) {
      const file = join(tmp, `rounded-${pane.law}.json`);
      writeFileSync(file, JSON.stringify({ ...sweep.base, controller: controllers[i] }));
      const native = nativeRun(file);
      assert(controllers[i].law === pane.law, `run ${i} of the set is ${controllers[i].law}, the pane ${pane.law}`);
      assert(pane.hash === native.trajectory_hash && pane.status === native.status, `${pane.law}: the pane's ${pane.status} ${pane.hash} vs grasplab run's ${native.status} ${native.trajectory_hash}`);
      console.log(`     ${pane.law}: ${pane.status}, hash ${pane.hash} = grasplab run`);
    }
    await page.locator('[data-testid="compare"] .compare-panes').screenshot({ path: join(env().screenshots, "shapes-compare-rounded-csv-1280x800.png") });
    await page.locator('[data-testid="panel-shape"]').scrollIntoViewIfNeeded();
  });

  await test("a bad file gets the importer's message naming its line", async () => {
    await page.setInputFiles('[data-testid="shape-file"]', join(FIXTURES, "broken.csv"));
    await page.waitForSelector('[data-testid="shape-error"]:not([hidden])');
    const text = await page.textContent('[data-testid="shape-error"]');
    assert(text === "broken.csv line 4: y_m is not a finite number: `0.0O5`", text);
    await page.setInputFiles('[data-testid="shape-file"]', join(FIXTURES, "open.svg"));
    await page.waitForFunction(() => document.querySelector('[data-testid="shape-error"]').textContent.startsWith("open.svg"));
    assert((await page.textContent('[data-testid="shape-error"]')).startsWith("open.svg: no closed path"), "open.svg's message");
    console.log(`     ${await shot(page, "shapes-bad-file-1280x800")}`);
  });

  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
} catch (e) {
  fail(e);
} finally {
  await browser.close();
}

// A phone: 390×844 with touch; the contour drawn with touch events (CDP), no sideways scroll.
const phone = await launch({ viewport: { width: 390, height: 844 }, hasTouch: true });
try {
  await test("390×844 with touch: a finger draws a contour; the panel fits the screen", async () => {
    const { page, context, errors } = phone;
    await openPlayground(page, "?preset=fig7_shaping_90");
    await page.locator('[data-testid="shape-canvas"]').scrollIntoViewIfNeeded();
    await page.tap('[data-testid="shape-draw"]');
    const points = await curveOnCanvas(page, (a) => 0.25 + 0.02 * Math.sin(2 * a), 40);
    const cdp = await context.newCDPSession(page);
    const touch = (type, [x, y]) => cdp.send("Input.dispatchTouchEvent", { type, touchPoints: type === "touchEnd" ? [] : [{ x, y }], timestamp: Date.now() / 1000 });
    await touch("touchStart", points[0]);
    for (const p of [...points.slice(1), points[0]]) await touch("touchMove", p);
    // The finger rests before it lifts: a lift in motion starts a fling, and the browser takes
    // the next tap for the one that stops the fling (no click).
    await new Promise((done) => setTimeout(done, 150));
    await touch("touchMove", points[0]);
    await touch("touchEnd", points[0]);
    await page.waitForFunction(() => document.querySelector('[data-testid="panel-shape"]').dataset.convex === "true");
    const box = await page.locator('[data-testid="shape-canvas"]').boundingBox();
    assert(box.width <= 390 && box.height > 200, `the shape canvas fits (${box.width}×${box.height})`);
    const wide = await page.evaluate(() => document.documentElement.scrollWidth);
    assert(wide <= 390, `the page is ${wide} px wide`);
    await page.tap('[data-testid="shape-use"]');
    const shape = await shownShape(page);
    // The click follows the touch asynchronously: wait for it, then say what the page shows.
    await page
      .waitForFunction((want) => JSON.stringify(window.grasplab.app.scenario.object.shape) === want, JSON.stringify(shape), { timeout: 5000 })
      .catch(() => {});
    const used = await page.evaluate(() => window.grasplab.app.scenario.object.shape);
    const refusal = await page.textContent('[data-testid="scenario-error"]');
    assert(same(used, shape), `the touch-drawn shape is used (the page says: ${await page.textContent('[data-testid="shape-message"]')} ${refusal})`);
    console.log(`     ${await shot(page, "shapes-touch-390x844")}`);
    assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
  });
} finally {
  await phone.close();
  rmSync(tmp, { recursive: true, force: true });
}

finish();
