// Shared helpers of the browser tests (tests/browser/*.test.mjs, run by tests/browser.rs):
// Debian's chromium through playwright-core with a fresh profile, the environment the runner
// gives, screenshots, and assertions that say what differed.
import { execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { chromium } from "playwright-core";

/** What tests/browser.rs passes: the server's base URL (no trailing slash), the grasplab
 * binary, the screenshot folder and the chromium executable. */
export function env() {
  const need = (name) => {
    const value = process.env[name];
    if (!value) throw new Error(`${name} is not set (run the browser tests through tests/browser.rs)`);
    return value;
  };
  return {
    url: need("GRASPLAB_URL").replace(/\/$/, ""),
    bin: need("GRASPLAB_BIN"),
    screenshots: need("GRASPLAB_SCREENSHOTS"),
    chromium: process.env.CHROMIUM || "/usr/bin/chromium",
  };
}

/** The flags that work on this machine (DEVELOPERS.md). */
export const CHROMIUM_FLAGS = [
  "--headless",
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
];

/** Launches chromium with a fresh user-data-dir; `close()` also removes the profile. Console
 * errors, uncaught page errors and failed loads (HTTP >= 400) are collected in `errors`; a
 * test that expects a failed request should take it out of `errors` itself. */
export async function launch({ viewport = { width: 1280, height: 800 }, hasTouch = false } = {}) {
  const profile = mkdtempSync(join(tmpdir(), "grasplab-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: env().chromium,
    headless: true,
    args: CHROMIUM_FLAGS,
    viewport,
    hasTouch,
    acceptDownloads: true,
  });
  const page = context.pages()[0] ?? (await context.newPage());
  page.setDefaultTimeout(30_000);
  const errors = [];
  const watch = (p) => {
    p.on("pageerror", (e) => errors.push(`page error: ${e.message}`));
    p.on("console", (m) => {
      // Failed loads are reported with their URL by the response handler below.
      if (m.type() === "error" && !m.text().startsWith("Failed to load resource")) {
        errors.push(`console error: ${m.text()}`);
      }
    });
    p.on("response", (r) => {
      // The browser asks for /favicon.ico by itself; every other failed load is the page's.
      if (r.status() >= 400 && new URL(r.url()).pathname !== "/favicon.ico") {
        errors.push(`HTTP ${r.status()} for ${r.url()}`);
      }
    });
  };
  watch(page);
  context.on("page", watch);
  return {
    context,
    page,
    errors,
    async close() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/** Saves a PNG of `page` as `<name>.png` in the screenshot folder; returns its path. */
export async function shot(page, name) {
  const dir = env().screenshots;
  mkdirSync(dir, { recursive: true });
  const path = join(dir, `${name}.png`);
  await page.screenshot({ path });
  return path;
}

/** Throws unless `actual` is within `tol` of `expected` (absolute, or relative to |expected|
 * when `relative` is set). */
export function assertClose(actual, expected, tol, what, { relative = false } = {}) {
  const bound = relative ? tol * Math.abs(expected) : tol;
  if (!(Number.isFinite(actual) && Math.abs(actual - expected) <= bound)) {
    throw new Error(`${what}: ${actual} vs ${expected} (tolerance ${bound})`);
  }
}

/** Throws with `what` unless `condition` holds. */
export function assert(condition, what) {
  if (!condition) throw new Error(what);
}

/** Runs `body` as a named test step, printing its outcome and its time. */
export async function step(name, body) {
  const start = Date.now();
  try {
    const value = await body();
    console.log(`ok   ${name} (${Date.now() - start} ms)`);
    return value;
  } catch (e) {
    console.log(`FAIL ${name} (${Date.now() - start} ms)`);
    throw e;
  }
}

/** `grasplab run SCENARIO --json` (the binary under test; a path from the repository root). */
export function nativeRun(scenario) {
  return JSON.parse(execFileSync(env().bin, ["run", scenario, "--json"], { encoding: "utf8" }));
}

/** The full-precision value (`data-value`) of the playground's element `data-testid=id`. */
export async function value(page, id) {
  return page.getAttribute(`[data-testid="${id}"]`, "data-value");
}

/** [`value`] as a number. */
export async function number(page, id) {
  return Number(await value(page, id));
}

/** Opens the playground with `query` (e.g. `?preset=fig7_shaping_90`) and waits until it is
 * ready (the wasm core loaded, the scenario built). */
export async function openPlayground(page, query = "") {
  await page.goto(`${env().url}/${query}`);
  await page.waitForSelector("body[data-ready=true]", { timeout: 20_000 });
}

/** Named test steps that go on after a failure: `test(name, body)`, `fail(error)` for a
 * failure outside a step, and `finish()`, which prints the tally and exits 1 on a failure. */
export function suite() {
  let failures = 0;
  return {
    async test(name, body) {
      try {
        await step(name, body);
      } catch (e) {
        failures += 1;
        console.log(`     ${e.stack ?? e.message}`);
      }
    },
    fail(e) {
      failures += 1;
      console.log(e.stack ?? e.message);
    },
    finish() {
      console.log(failures ? `${failures} failed` : "all passed");
      process.exit(failures ? 1 : 0);
    },
  };
}
