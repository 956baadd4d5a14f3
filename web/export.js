// The side-by-side result as files: one PNG of the three panes (each pane's canvas and caption) above the overlaid plots, the samples of each controller as CSV (the column table's keys, as `grasplab run --out` writes them), and the scenario set as JSON (the sweep file that `grasplab sweep` runs). Only pixels and text are made here; every number is the runs'.

import { download } from "./share.js";

const PANE_W = 420;
const PANE_H = 320;
const LINE_H = 18;
const PAD = 12;
const PLOT_TITLE_H = 22;

/**
 * The PNG of the panes: `title`; `panes`, each `{canvas, color, lines}` (the caption's lines of
 * text); `plots`, each `{canvas, title}`, stacked under the panes at the full width. Resolves
 * to a Blob.
 */
export function panesPng({ title, panes, plots }) {
  const captionLines = Math.max(...panes.map((p) => p.lines.length));
  const width = PAD + panes.length * (PANE_W + PAD);
  const plotW = width - 2 * PAD;
  const plotHs = plots.map((p) => Math.round((p.canvas.height / Math.max(1, p.canvas.width)) * plotW));
  const height = PAD + 28 + PANE_H + captionLines * LINE_H + PAD + plotHs.reduce((a, h) => a + h + PLOT_TITLE_H + PAD, 0);
  const c = document.createElement("canvas");
  c.width = width;
  c.height = height;
  const ctx = c.getContext("2d");
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, width, height);
  ctx.fillStyle = "#22272e";
  ctx.font = "600 16px system-ui, sans-serif";
  ctx.fillText(title, PAD, PAD + 16);
  const top = PAD + 28;
  panes.forEach((p, i) => {
    const x = PAD + i * (PANE_W + PAD);
    ctx.drawImage(p.canvas, x, top, PANE_W, PANE_H);
    ctx.strokeStyle = p.color;
    ctx.lineWidth = 3;
    ctx.strokeRect(x + 1.5, top + 1.5, PANE_W - 3, PANE_H - 3);
    ctx.font = "13px system-ui, sans-serif";
    p.lines.forEach((line, j) => {
      ctx.fillStyle = j === 0 ? p.color : "#22272e";
      ctx.fillText(line, x, top + PANE_H + (j + 1) * LINE_H - 4, PANE_W);
    });
  });
  let y = top + PANE_H + captionLines * LINE_H + PAD;
  plots.forEach((p, i) => {
    ctx.fillStyle = "#22272e";
    ctx.font = "600 13px system-ui, sans-serif";
    ctx.fillText(p.title, PAD, y + 15);
    y += PLOT_TITLE_H;
    ctx.drawImage(p.canvas, PAD, y, plotW, plotHs[i]);
    y += plotHs[i] + PAD;
  });
  return new Promise((resolve, reject) => c.toBlob((b) => (b ? resolve(b) : reject(new Error("the PNG could not be made"))), "image/png"));
}

/** The samples of one run (a History) as CSV, header `names` (the column table's keys). */
export function downloadCsv(name, history, names) {
  download(name, history.toCsv(names), "text/csv");
}

/** The scenario set (the comparison's sweep file, JSON text). */
export function downloadSet(name, sweepText) {
  download(name, sweepText.endsWith("\n") ? sweepText : `${sweepText}\n`, "application/json");
}
