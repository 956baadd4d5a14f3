// A long sweep job followed by the playground while its events socket drops: the test cuts the socket after a few events and refuses the next attempts, so the page falls back to reading the job (its progress keeps moving), then lets it reconnect: the page asks for the events after the last id it got (`?after=`), gets the missed ones from the next id on, and the job reaches its results. Then a server with a token: the page sends the token the user gives (jobs and the live session), and without it the job is refused.
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { createInterface } from "node:readline";
import { assert, env, launch, shot, suite } from "./lib.mjs";

/** Points of the sweep, each SECS of simulated time (about 0.3 s of work on the 2-core
 * development machine, one after the other on the test's one worker): long enough that it is
 * still running when the page reconnects. */
const POINTS = 30;
const SECS = 600;

const browser = await launch({ viewport: { width: 1280, height: 800 } });
const { test, fail, finish } = suite();

/** A `grasplab serve` of this test's own (with `args`), on a free port; `stop()` ends it. */
async function ownServer(args) {
  const data = mkdtempSync(join(tmpdir(), "grasplab-resume-"));
  const child = spawn(env().bin, ["serve", "--addr", "127.0.0.1:0", "--data-dir", data, "--web-dir", "web", ...args], { stdio: ["ignore", "pipe", "inherit"], env: { ...process.env, RUST_LOG: "warn" } });
  const line = await new Promise((resolve, reject) => {
    createInterface({ input: child.stdout }).once("line", resolve);
    child.once("exit", (code) => reject(new Error(`grasplab serve exited (${code})`)));
  });
  const url = line.split(/\s+/).find((w) => w.startsWith("http://")).replace(/\/$/, "");
  return {
    url,
    async stop() {
      child.kill("SIGTERM");
      await new Promise((resolve) => child.once("exit", resolve));
      rmSync(data, { recursive: true, force: true });
    },
  };
}

/** Waits until `condition()` holds (at most `ms`). */
async function until(condition, what, ms = 30_000) {
  const deadline = Date.now() + ms;
  while (!condition()) {
    if (Date.now() > deadline) throw new Error(`timed out: ${what}`);
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
}

try {
  const { page, errors } = browser;

  await test(`a ${POINTS}-point sweep: its events socket drops, the page polls the job meanwhile, reconnects after its last id and gets the missed events from the next one, then shows the results`, async () => {
    const sockets = []; // per connection: {url, ids: ids forwarded to the page}
    let allow = false; // whether a reconnection may reach the server
    await page.routeWebSocket(/\/api\/v1\/jobs\/[^/]+\/events/, (ws) => {
      const seen = { url: ws.url(), ids: [], refused: false, cut: false };
      sockets.push(seen);
      if (sockets.length > 1 && !allow) {
        seen.refused = true;
        ws.close({ code: 4000, reason: "refused by the test" });
        return;
      }
      const server = ws.connectToServer();
      server.onMessage((message) => {
        // Nothing after the cut reaches the page (a sweep's chunk logs its runs' events in one
        // burst, some of which arrive while the socket closes).
        if (seen.cut) return;
        seen.ids.push(JSON.parse(message).id);
        ws.send(message);
        // The first connection is cut after three events.
        if (sockets.length === 1 && seen.ids.length === 3) {
          seen.cut = true;
          ws.close({ code: 4000, reason: "dropped by the test" });
          server.close();
        }
      });
    });
    // A server of its own: one worker running the sweep's chunks of 5 runs in turn, and a
    // heartbeat every 0.5 s (the job's progress, read while the socket is down, moves at once).
    const server = await ownServer(["--workers", "1", "--sweep-chunk-runs", "5", "--heartbeat-ms", "500", "--lease-ms", "3000"]);
    try {
      await page.goto(`${server.url}/?preset=fig7_shaping_90`);
      await page.waitForSelector("body[data-ready=true]", { timeout: 20_000 });
      await page.fill('[data-testid="sweep-path"]', "controller.gamma_s_deg");
      await page.fill('[data-testid="sweep-values"]', `40:140:${POINTS}`);
      await page.click("text=+ parameter");
      await page.locator('[data-testid="sweep-path"]').nth(1).fill("duration_secs");
      await page.locator('[data-testid="sweep-values"]').nth(1).fill(String(SECS));
      await page.click('[data-testid="submit-sweep"]');
      const job = page.locator('li.job[data-kind="sweep"]').first();
      const sel = `li.job[data-job-id="${await job.getAttribute("data-job-id")}"]`;
      await page.waitForSelector(`${sel}[data-events="down"]`, { timeout: 30_000 });
      const dropped = await job.getAttribute("data-last-event");
      assert(dropped === String(sockets[0].ids.at(-1)), `the page's last id (${dropped}) is the last event it got (${sockets[0].ids})`);
      // While the socket is down, the job's progress keeps moving (read from the job).
      const before = Number(await job.locator("progress").getAttribute("value"));
      await page.waitForFunction(([s, b]) => Number(document.querySelector(`${s} progress`).value) > b, [sel, before], { timeout: 60_000 });
      assert((await job.getAttribute("data-events")) === "down", "it moved while the socket was down");
      await until(() => sockets.length >= 2, "the page tries the socket again");
      assert(sockets.slice(1).every((s) => s.refused), `every attempt so far refused (${sockets.length - 1})`);
      allow = true;
      await page.waitForSelector(`${sel}[data-events="open"], ${sel}[data-events="closed"]`, { timeout: 30_000 });
      await job.locator('[data-testid="sweep-table"]').waitFor({ timeout: 180_000 });
      assert((await job.getAttribute("data-state")) === "succeeded", "the sweep succeeded");
      const rows = await job.locator('[data-testid="sweep-table"] tbody tr').count();
      assert(rows === POINTS, `the table has ${POINTS} rows (${rows})`);
      const resumed = sockets.filter((s) => !s.refused).slice(1);
      assert(resumed.length >= 1, "the page reconnected");
      const first = resumed[0];
      assert(new URL(first.url).searchParams.get("after") === dropped, `it asked for the events after ${dropped}: ${first.url}`);
      assert(first.ids[0] === Number(dropped) + 1, `the first event it got is the next one (${first.ids[0]})`);
      const all = [...sockets[0].ids.slice(1), ...resumed.flatMap((s) => s.ids)];
      assert(all.every((id, k) => k === 0 || id === all[k - 1] + 1), `no event twice, none skipped: ${all.join(",")}`);
      await shot(page, "jobs-resume-1280x800");
      console.log(`     dropped after event ${dropped}; ${sockets.length - 1 - resumed.length} refused attempts; resumed at ${first.ids[0]}; last ${all.at(-1)}`);
    } finally {
      await page.unrouteAll();
      await server.stop();
    }
  });

  await test("a server with a token: without it the page's job is refused; with it (the server token field) the job runs and a live session opens", async () => {
    const server = await ownServer(["--token", "browser-t0ken"]);
    try {
      await page.goto(`${server.url}/?preset=fig7_shaping_90`);
      await page.waitForSelector("body[data-ready=true]", { timeout: 20_000 });
      await page.click('[data-testid="submit-run"]');
      const refusal = page.locator('[data-testid="jobs-error"]');
      await refusal.waitFor({ state: "visible" });
      assert(/bearer token/.test(await refusal.textContent()), `the refusal says why: ${await refusal.textContent()}`);
      // The refused request is this test's: not a page error.
      const at = errors.findIndex((e) => e.startsWith("HTTP 401"));
      assert(at >= 0, "a 401 was seen");
      errors.splice(at, 1);
      await page.fill('[data-testid="server-token"]', "browser-t0ken");
      await page.click('[data-testid="submit-run"]');
      const job = page.locator('li.job[data-kind="run"]').first();
      await job.locator('[data-testid="job-final"]').waitFor({ timeout: 60_000 });
      assert((await job.getAttribute("data-state")) === "succeeded", "the job succeeded");
      // Listen from the socket's creation on: `started` may come before a later
      // ws.waitForEvent would be attached.
      let timer;
      const started = new Promise((resolve, reject) => {
        timer = setTimeout(() => reject(new Error("no `started` within 20 s")), 20_000);
        page.on("websocket", (ws) => {
          if (!ws.url().includes("/api/v1/live")) return;
          ws.on("framereceived", (f) => {
            if (typeof f.payload === "string" && JSON.parse(f.payload).type === "started") resolve(ws);
          });
        });
      });
      await page.check('[data-testid="mode-server"]');
      await page.click('[data-testid="play"]');
      const ws = await started.finally(() => clearTimeout(timer));
      assert(new URL(ws.url()).searchParams.get("access_token") === "browser-t0ken", "the live session carries the token");
      await page.goto("about:blank");
    } finally {
      await server.stop();
    }
  });

  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
} catch (e) {
  fail(e);
} finally {
  await browser.close();
}

finish();
