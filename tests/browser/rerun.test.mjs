// rerun.html embeds the Rerun web viewer on a job's recording: a short run is submitted over
// REST, and once it has succeeded the page opens its recording.rrd in the viewer (the
// recording's id is the job's, its size what the server sent), with a screenshot. A server
// built without the `rerun` feature answers 501 for recordings: then the page must say so, and
// the viewer part is skipped with a note (the feature's CI step runs it with such a server).
import { assert, env, launch, shot, step } from "./lib.mjs";

const { url } = env();

async function json(response) {
  const text = await response.text();
  try {
    return JSON.parse(text);
  } catch {
    throw new Error(`HTTP ${response.status}, not JSON: ${text.slice(0, 200)}`);
  }
}

/** Submits the Fig. 7 preset cut to 0.5 s and waits until it has succeeded; its id. */
async function shortRun() {
  const scenario = await json(await fetch(`${url}/api/v1/presets/fig7_shaping_90`));
  scenario.duration_secs = 0.5;
  const submitted = await fetch(`${url}/api/v1/jobs`, {
    method: "POST",
    headers: { "content-type": "application/json" },
    body: JSON.stringify({ scenario }),
  });
  const job = await json(submitted);
  assert(submitted.status === 202, `submit: HTTP ${submitted.status} ${JSON.stringify(job)}`);
  const deadline = Date.now() + 60_000;
  for (;;) {
    const now = await json(await fetch(`${url}/api/v1/jobs/${job.id}`));
    if (now.state === "succeeded") return job.id;
    assert(["queued", "running"].includes(now.state), `job ${job.id}: ${JSON.stringify(now)}`);
    assert(Date.now() < deadline, `job ${job.id} still ${now.state}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

/** Opens rerun.html for `id` and waits until it has left the loading state. */
async function open(page, id) {
  await page.goto(`${url}/rerun.html?job=${encodeURIComponent(id)}`);
  await page.waitForFunction(() => document.body.dataset.state !== "loading", null, {
    timeout: 120_000,
  });
  return page.evaluate(() => ({
    state: document.body.dataset.state,
    status: document.getElementById("status").textContent,
    message: document.getElementById("message").textContent,
  }));
}

/** Takes the failed loads of `path` (expected) out of the page's errors. */
function expectFailedLoad(errors, path) {
  for (let i = errors.length - 1; i >= 0; i--) {
    if (errors[i].startsWith("HTTP ") && errors[i].includes(path)) errors.splice(i, 1);
  }
}

const id = await step("a short run succeeds", shortRun);
const recording = await fetch(`${url}/api/v1/jobs/${id}/recording.rrd`);
const browser = await launch();
try {
  const { page, errors } = browser;
  if (recording.status === 501) {
    const body = await json(recording);
    assert(body.error.code === "not_implemented", `501 with ${JSON.stringify(body)}`);
    await step("without the feature the page says how to get recordings", async () => {
      const seen = await open(page, id);
      assert(seen.state === "unavailable", `state ${seen.state}: ${seen.status}`);
      assert(seen.message.includes("--features rerun"), `message: ${seen.message}`);
    });
    expectFailedLoad(errors, "/recording.rrd");
    assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
    console.log(
      "skipped: the viewer part needs a server built with --features rerun (recording.rrd answered 501 not_implemented)",
    );
  } else {
    assert(recording.status === 200, `recording.rrd: HTTP ${recording.status}`);
    const bytes = (await recording.arrayBuffer()).byteLength;
    assert(bytes > 100_000, `a ${bytes}-byte recording`);
    const seen = await step("the viewer opens the job's recording", () => open(page, id));
    assert(seen.state === "loaded", `state ${seen.state}: ${seen.status} ${seen.message}`);
    const info = await page.evaluate(() => ({
      bytes: window.grasplabRerun.bytes,
      recording: window.grasplabRerun.recording,
    }));
    assert(info.bytes === bytes, `the page got ${info.bytes} bytes, the server sent ${bytes}`);
    assert(info.recording.application_id === "grasplab", JSON.stringify(info.recording));
    assert(info.recording.recording_id === id, `recording ${info.recording.recording_id}, job ${id}`);
    assert(/^0\.33\./.test(info.recording.version ?? ""), `SDK version ${info.recording.version}`);
    await step("the viewer's canvas fills the page under the header", async () => {
      const box = await page.locator("#viewer canvas").boundingBox();
      assert(box && box.width >= 1200 && box.height >= 700, `canvas ${JSON.stringify(box)}`);
      assert(Math.round(box.y) === 36, `canvas at y = ${box?.y}`);
    });
    // Let the viewer ingest and draw the recording (a software rasterizer here).
    await page.waitForTimeout(4000);
    console.log(`screenshot: ${await shot(page, "rerun-viewer")}`);
    await step("an unknown job gets a message, not a viewer", async () => {
      const other = await browser.context.newPage();
      const unknown = await open(other, "0123456789abcdef0123456789abcdef");
      assert(unknown.state === "error", `state ${unknown.state}`);
      assert(unknown.message.includes("No such job"), `message: ${unknown.message}`);
      assert((await other.locator("canvas").count()) === 0, "no viewer for an unknown job");
      await other.close();
    });
    expectFailedLoad(errors, "/jobs/0123456789abcdef0123456789abcdef/recording.rrd");
    assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
    console.log(`rerun viewer: job ${id}, ${bytes} bytes, Rerun ${info.recording.version}`);
  }
} finally {
  await browser.close();
}
