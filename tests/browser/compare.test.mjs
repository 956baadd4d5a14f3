// The three controllers side by side in the page, on an object that is not a preset (a seeded random convex shape of uniform density, placed automatically, from the share link): each pane's trajectory hash and status equal `grasplab run --json` of its scenario in the exported set, and `grasplab sweep` of the set gives the same statuses; the tactile law [24] with ±5° of sensor error stops and its pane shows the health event grasplab run reports; the PNG, the CSV of each controller (value for value `grasplab run --out`'s samples.csv) and the set download and parse; a refused option shows sim-core's field path; a 390×844 touch viewport works; screenshots of each state.
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { assert, env, launch, nativeRun, openPlayground, suite } from "./lib.mjs";

const LAWS = ["shaping", "tactile", "estimator"];
/** Longest wait for the three runs to end in the page (ms). */
const RUN_TIMEOUT = 120_000;

/** The example sweep's random shape (seed 3), 3 s of simulation. */
const base = JSON.parse(readFileSync("scenarios/sweeps/random_shapes.json", "utf8")).base;
const scenario = { ...base, name: "random_shape_3", duration_secs: 3, object: { ...base.object, shape: { ...base.object.shape, seed: 3 } } };
const link = `#s=${Buffer.from(JSON.stringify(scenario)).toString("base64url")}`;

const work = mkdtempSync(join(tmpdir(), "grasplab-compare-"));
const { test, fail, finish } = suite();

/** Saves a PNG of `locator` (or the page) as `<name>.png` in the screenshot folder. */
async function shotOf(target, name) {
  const path = join(env().screenshots, `${name}.png`);
  await target.screenshot({ path });
  console.log(`     ${path}`);
}

/** The download a click on `selector` starts: its name and its bytes. */
async function downloaded(page, selector) {
  const [d] = await Promise.all([page.waitForEvent("download", { timeout: 15_000 }), page.click(selector)]);
  return { name: d.suggestedFilename(), bytes: readFileSync(await d.path()) };
}

/** The panes as the page shows them. */
function panes(page) {
  return page.$$eval('[data-testid="compare-pane"]', (ps) => ps.map((p) => ({
    law: p.dataset.law,
    status: p.dataset.status,
    hash: p.dataset.hash,
    samples: Number(p.dataset.samples),
    event: p.querySelector('[data-testid="compare-event"]').hidden ? null : p.querySelector('[data-testid="compare-event"]').textContent,
  })));
}

async function runSideBySide(page, { tap = false } = {}) {
  await page.selectOption('[data-testid="compare-speed"]', "max");
  if (tap) await page.tap('[data-testid="compare-run"]');
  else await page.click('[data-testid="compare-run"]');
  await page.waitForSelector('[data-testid="compare"][data-state="done"]', { timeout: RUN_TIMEOUT });
  return panes(page);
}

/** `grasplab run FILE --out DIR`'s samples.csv of `s`, and its summary. */
function cliRun(s, name) {
  const file = join(work, `${name}.json`);
  writeFileSync(file, JSON.stringify(s));
  const out = join(work, name);
  execFileSync(env().bin, ["run", file, "--out", out], { encoding: "utf8" });
  return { file, summary: nativeRun(file), csv: readFileSync(join(out, "samples.csv"), "utf8") };
}

/** The cells of one CSV line; a quoted cell (the sweep's JSON parameter values) may hold
 * commas and doubled quotes. */
function cells(line) {
  const out = [];
  let cell = "";
  let quoted = false;
  for (let i = 0; i < line.length; i++) {
    const c = line[i];
    if (quoted && c === '"' && line[i + 1] === '"') {
      cell += '"';
      i++;
    } else if (c === '"') {
      quoted = !quoted;
    } else if (c === "," && !quoted) {
      out.push(cell);
      cell = "";
    } else {
      cell += c;
    }
  }
  out.push(cell);
  return out;
}

/** Throws unless two CSV texts have the same header and the same numbers, cell for cell. */
function sameCsv(page, cli, what) {
  const a = page.trim().split("\n");
  const b = cli.trim().split("\n");
  assert(a[0] === b[0], `${what}: the header differs from grasplab run's (${a[0].slice(0, 60)}… vs ${b[0].slice(0, 60)}…)`);
  assert(a.length === b.length, `${what}: ${a.length - 1} rows vs grasplab run's ${b.length - 1}`);
  for (let k = 1; k < a.length; k++) {
    const x = a[k].split(",");
    const y = b[k].split(",");
    for (let j = 0; j < x.length; j++) {
      const same = x[j] === "" || y[j] === "" ? x[j] === y[j] : Number(x[j]) === Number(y[j]);
      if (!same) throw new Error(`${what}: row ${k}, column ${b[0].split(",")[j]}: ${x[j]} vs grasplab run's ${y[j]}`);
    }
  }
}

const browser = await launch({ viewport: { width: 1280, height: 800 } });
let shown = null;
try {
  const { page, errors } = browser;

  await test("the three controllers side by side on a random convex shape: each pane's hash and status are grasplab run's of its scenario in the exported set", async () => {
    await openPlayground(page, link);
    assert((await page.inputValue('[data-testid="preset"]')) === "", "the link's scenario is not a preset");
    await page.fill('[data-testid="compare-gamma"]', "120");
    shown = await runSideBySide(page);
    assert(shown.map((p) => p.law).join() === LAWS.join(), `the panes are ${shown.map((p) => p.law)}`);
    const set = await downloaded(page, '[data-testid="compare-json"]');
    assert(set.name === "random_shape_3-comparison.json", set.name);
    const sweep = JSON.parse(set.bytes.toString("utf8"));
    assert(sweep.parameters.length === 1 && sweep.parameters[0].path === "controller", `the set is a sweep of controller: ${JSON.stringify(sweep.parameters).slice(0, 80)}`);
    const controllers = sweep.parameters[0].values;
    assert(controllers.map((c) => c.law).join() === LAWS.join(), `the set's laws: ${controllers.map((c) => c.law)}`);
    assert(controllers[0].gamma_s_deg === 120, `γs chosen: ${JSON.stringify(controllers[0])}`);
    assert(JSON.stringify(controllers[1].sensor.angle_error_deg) === "[5,-5]", `[24]'s error: ${JSON.stringify(controllers[1].sensor)}`);
    const shape = sweep.base.object.shape;
    assert(shape.type === "random_convex" && shape.seed === 3 && sweep.base.initial.placement === "auto", `the set's object is the page's: ${JSON.stringify(shape)}`);
    for (const [i, pane] of shown.entries()) {
      // What `grasplab sweep` makes of run i: the base with the listed controller.
      const { summary } = cliRun({ ...sweep.base, controller: controllers[i] }, `set-${i}`);
      assert(/^[0-9a-f]{16}$/.test(summary.trajectory_hash ?? ""), `grasplab run --json has a hash (${summary.trajectory_hash})`);
      assert(pane.hash === summary.trajectory_hash, `${pane.law}: the pane's hash ${pane.hash} vs grasplab run's ${summary.trajectory_hash}`);
      assert(pane.status === summary.status, `${pane.law}: the pane's status ${pane.status} vs grasplab run's ${summary.status}`);
      assert(pane.samples === summary.samples, `${pane.law}: ${pane.samples} samples vs ${summary.samples}`);
      console.log(`     ${pane.law}: ${pane.status}, ${pane.samples} samples, hash ${pane.hash} = grasplab run`);
    }
    const setFile = join(work, "set.json");
    writeFileSync(setFile, set.bytes);
    const rows = execFileSync(env().bin, ["sweep", setFile], { encoding: "utf8" }).trim().split("\n");
    const header = cells(rows[0]);
    const status = header.indexOf("status");
    assert(rows.length === 4 && status >= 0, `grasplab sweep ran the set: ${rows.length - 1} rows, header ${rows[0].slice(0, 60)}…`);
    const swept = rows.slice(1).map((r) => cells(r)[status]);
    assert(swept.join() === shown.map((p) => p.status).join(), `grasplab sweep's statuses ${swept} vs the panes' ${shown.map((p) => p.status)}`);
  });

  await test("the tactile law with ±5° of sensor error stops, and its pane says where and why (grasplab run's stop event)", async () => {
    const tactile = shown.find((p) => p.law === "tactile");
    const { summary } = cliRun(JSON.parse(readFileSync(join(work, "set-1.json"), "utf8")), "tactile-again");
    assert(summary.status !== "finished" && summary.stop, `grasplab run says [24] stops: ${summary.status}`);
    const stop = summary.events.find((e) => e.action === "stop");
    const where = [stop.finger == null ? null : `finger ${stop.finger}`, stop.corner == null ? null : `corner ${stop.corner}`].filter(Boolean).join(", ");
    const label = `${stop.kind}${where ? ` (${where})` : ""} at ${stop.time_secs.toFixed(4)} s — stopped the run`;
    assert(tactile.event === label, `the pane shows "${tactile.event}", grasplab run's event is "${label}"`);
    for (const p of shown.filter((p) => p.status === "finished")) assert(p.event === null, `${p.law} finished and shows no stop`);
    console.log(`     [24]: ${tactile.event}`);
    await page.locator('[data-testid="compare"]').scrollIntoViewIfNeeded();
    await shotOf(page.locator('[data-testid="compare"] .compare-panes'), "compare-random-shape-panes-1280x800");
    await shotOf(page.locator('[data-testid="compare"] .compare-plots'), "compare-random-shape-plots-1280x800");
  });

  await test("each controller's samples CSV equals grasplab run --out's samples.csv, key for key and value for value", async () => {
    for (const [i, law] of LAWS.entries()) {
      const csv = await downloaded(page, `[data-testid="compare-csv"][data-law="${law}"]`);
      assert(csv.name === `random_shape_3-${law}-samples.csv`, csv.name);
      sameCsv(csv.bytes.toString("utf8"), readFileSync(join(work, `set-${i}`, "samples.csv"), "utf8"), `${law}'s CSV`);
    }
  });

  await test("the PNG of the panes downloads and is a PNG of the composed size", async () => {
    const png = await downloaded(page, '[data-testid="compare-png"]');
    assert(png.name === "random_shape_3-comparison.png", png.name);
    const signature = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
    assert(signature.every((b, i) => png.bytes[i] === b), "the file starts with the PNG signature");
    assert(png.bytes.toString("latin1", 12, 16) === "IHDR", "its first chunk is IHDR");
    const [w, h] = [png.bytes.readUInt32BE(16), png.bytes.readUInt32BE(20)];
    assert(w === 12 + 3 * (420 + 12), `three panes wide: ${w} px`);
    assert(h > 320 + 3 * 100, `panes above three plots: ${h} px high`);
    writeFileSync(join(env().screenshots, "compare-export.png"), png.bytes);
    console.log(`     ${w}×${h} px, ${png.bytes.length} bytes; ${join(env().screenshots, "compare-export.png")}`);
  });

  await test("a refused option shows sim-core's message with the field path, and the shown comparison stays", async () => {
    await page.fill('[data-testid="compare-e1"]', "500");
    await page.click('[data-testid="compare-run"]');
    const box = page.locator('[data-testid="compare-error"]');
    await box.waitFor({ state: "visible", timeout: 5000 });
    const text = await box.textContent();
    assert(text.startsWith("controller.sensor.angle_error_deg"), `the message names the field: "${text}"`);
    assert((await panes(page)).length === 3, "the three panes stay");
    await page.fill('[data-testid="compare-e1"]', "5");
    console.log(`     shown: "${text}"`);
  });

  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
} catch (e) {
  fail(e);
} finally {
  await browser.close();
}

const phone = await launch({ viewport: { width: 390, height: 844 }, hasTouch: true });
try {
  await test("a phone (390×844, touch): tapped, the three run side by side on the preset, the panes fit the screen; screenshot", async () => {
    const { page, errors } = phone;
    await openPlayground(page, "?preset=fig7_shaping_90");
    const done = await runSideBySide(page, { tap: true });
    const native = nativeRun("scenarios/fig7_shaping_90.json");
    assert(done[0].hash === native.trajectory_hash, `the proposed law's pane is Fig. 7's run (${done[0].hash} vs ${native.trajectory_hash})`);
    assert(done[1].status !== "finished" && done[1].event, `[24] with ±5° stops on the paper's object too: ${done[1].status}`);
    const wide = await page.evaluate(() => document.documentElement.scrollWidth);
    assert(wide <= 390, `the page is ${wide} px wide`);
    for (const box of await page.locator('[data-testid="compare-pane"]').evaluateAll((ps) => ps.map((p) => p.getBoundingClientRect().toJSON()))) {
      assert(box.left >= 0 && box.right <= 390, `a pane spans ${box.left}–${box.right} px`);
    }
    await page.locator('[data-testid="compare"]').scrollIntoViewIfNeeded();
    await shotOf(page, "compare-390x844");
    assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
  });
} finally {
  await phone.close();
  rmSync(work, { recursive: true, force: true });
}

finish();
