// rerun.html?job=ID: the Rerun web viewer (@rerun-io/web-viewer 0.33.0, from vendor/) on the
// recording of a finished run job, GET api/v1/jobs/ID/recording.rrd (a server built with the
// `rerun` feature). The page's state is on <body data-state>: loading, loaded, error, or
// unavailable (no recording: a server without the feature); the browser test reads it.
import { WebViewer } from "./vendor/rerun-web-viewer/index.js";

const statusLine = document.getElementById("status");
const message = document.getElementById("message");
const download = document.getElementById("download");

/** Shows `text` in the header (and, for failures, as the page's message). */
function show(state, text, detail = "") {
  document.body.dataset.state = state;
  statusLine.textContent = text;
  message.replaceChildren();
  if (state === "error" || state === "unavailable") {
    const p = document.createElement("p");
    p.textContent = text;
    message.append(p);
    if (detail) {
      const d = document.createElement("p");
      d.innerHTML = detail;
      message.append(d);
    }
  }
}

/** What a failed request for the recording means, from its status and error body. */
function explain(status, body) {
  const said = body?.error?.message ?? `HTTP ${status}`;
  switch (status) {
    case 404:
      return ["error", `No such job: ${said}.`, "Submit a run in the <a href=\"./\">playground</a> and open its recording from there."];
    case 409:
      return ["error", `No recording for this job: ${said}.`, "Recordings exist for runs that have succeeded; wait until the job has finished."];
    case 501:
      return ["unavailable", "This server has no Rerun recordings: it was built without the rerun feature.", "Build it with <code>cargo build --release -p grasplab --features rerun</code>, or write a recording on the command line: <code>grasplab run SCENARIO --rrd out.rrd</code> (see docs/rerun.md)."];
    default:
      return ["error", `The recording could not be loaded: ${said}.`, ""];
  }
}

async function main() {
  const id = new URLSearchParams(window.location.search).get("job");
  if (!id) {
    show("error", "No job given.", "Open <code>rerun.html?job=ID</code>; the playground links here from a finished run.");
    return;
  }
  const url = `api/v1/jobs/${encodeURIComponent(id)}/recording.rrd`;
  show("loading", `Loading the recording of job ${id}…`);
  let response;
  try {
    response = await fetch(url);
  } catch (e) {
    show("error", `Cannot reach the server: ${e.message}.`);
    return;
  }
  if (!response.ok) {
    const body = await response.json().catch(() => null);
    show(...explain(response.status, body));
    return;
  }
  const bytes = new Uint8Array(await response.arrayBuffer());
  download.href = url;
  download.download = `${id}.rrd`;
  download.hidden = false;

  const viewer = new WebViewer();
  window.grasplabRerun = { id, bytes: bytes.length, viewer, timeline: null, recording: null };
  viewer.on("recording_open", (event) => {
    window.grasplabRerun.recording = event;
    show("loaded", `Job ${id}: ${(bytes.length / 1e6).toFixed(1)} MB recording (Rerun ${event.version ?? "?"}).`);
  });
  viewer.on("timeline_change", (event) => {
    window.grasplabRerun.timeline = event.timeline;
  });
  show("loading", `Starting the viewer for job ${id}…`);
  try {
    await viewer.start(null, document.getElementById("viewer"), {
      width: "100%",
      height: "100%",
      hide_welcome_screen: true,
    });
  } catch (e) {
    show("error", `The Rerun viewer did not start: ${e.message ?? e}.`);
    return;
  }
  const channel = viewer.open_channel(`grasplab job ${id}`);
  channel.send_rrd(bytes);
  channel.close();
}

main();
