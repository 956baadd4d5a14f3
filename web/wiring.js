// The playground's controls wired to the app's actions: preset and mode pickers, play, step, reset, speed, the timeline, zoom, layers, the force scale, the scenario JSON, share and export, and the keyboard.

import { bindKeys } from "./keys.js";
import { download, linkFor } from "./share.js";

const $ = (id) => document.getElementById(id);

/**
 * Binds the page's controls. `a`: `{app, viewer, livePanel, loadScenario, presetScenario,
 * setMode, toggle, step, reset, render, isServer}`.
 */
export function bindControls(a) {
  const { app, viewer, livePanel, loadScenario, presetScenario, setMode, toggle, step, reset, render, isServer } = a;
  $("preset").addEventListener("change", (e) => {
    if (e.target.value) loadScenario(presetScenario(e.target.value), { preset: e.target.value, fit: true });
  });
  for (const r of document.querySelectorAll('input[name="mode"]')) r.addEventListener("change", () => r.checked && setMode(r.value));
  $("play").addEventListener("click", toggle);
  $("step").addEventListener("click", step);
  $("reset").addEventListener("click", reset);
  $("speed").addEventListener("change", (e) => {
    app.speed = e.target.value === "max" ? "max" : Number(e.target.value);
    if (isServer() && app.live && app.live.phase !== "closed") livePanel.say("The server run keeps its speed; the new one applies at the next start (Reset or another preset).");
  });
  $("timeline").addEventListener("input", (e) => {
    const t = Number(e.target.value);
    app.cursor = t >= Number(e.target.max) ? null : t;
    app.dirty = true;
    render();
  });
  $("follow").addEventListener("click", () => {
    app.cursor = null;
    app.dirty = true;
    render();
  });
  $("zoom-in").addEventListener("click", () => viewer.zoom(1.25));
  $("zoom-out").addEventListener("click", () => viewer.zoom(0.8));
  $("zoom-fit").addEventListener("click", () => viewer.fit());
  for (const c of document.querySelectorAll("[data-layer]")) {
    c.addEventListener("change", () => {
      viewer.layers[c.dataset.layer] = c.checked;
      app.trailsKey = "";
      app.dirty = true;
      render();
    });
  }
  $("force-scale").addEventListener("input", (e) => {
    const v = Number(e.target.value);
    if (v > 0) {
      viewer.forceScale = v / 1000;
      viewer.draw();
    }
  });
  // JSON, share, export
  $("json-apply").addEventListener("click", () => loadScenario($("scenario-json").value, { fit: true }));
  $("copy-link").addEventListener("click", async () => {
    const href = linkFor({ preset: app.preset, scenario: app.scenario, mode: app.mode });
    try {
      await navigator.clipboard.writeText(href);
      $("share-message").textContent = "Link copied: it reproduces this scenario.";
    } catch {
      $("share-message").textContent = href;
    }
  });
  $("export-csv").addEventListener("click", () => {
    download(`${app.scenario.name}-samples.csv`, app.history.toCsv(app.run.columns.names), "text/csv");
  });
  $("export-json").addEventListener("click", () => {
    download(`${app.scenario.name}.json`, `${JSON.stringify(app.scenario, null, 2)}\n`, "application/json");
  });
  $("import-json").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (file) loadScenario(await file.text(), { fit: true });
    e.target.value = "";
  });
  const latest = () => app.history.cols[0][app.history.length - 1];
  bindKeys({
    toggle,
    right: () => (app.cursor !== null ? (app.cursor = Math.min(app.cursor + 0.1, latest())) : step()),
    left: () => {
      if (app.history.length) app.cursor = Math.max((app.cursor ?? latest()) - 0.1, app.history.cols[0][0]);
    },
    home: () => {
      if (app.history.length) app.cursor = app.history.cols[0][0];
    },
    end: () => {
      app.cursor = null;
    },
    reset,
    fit: () => viewer.fit(),
    zoomIn: () => viewer.zoom(1.25),
    zoomOut: () => viewer.zoom(0.8),
    after: () => {
      app.dirty = true;
      render();
    },
  });
}
