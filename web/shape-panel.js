// The "Object shape" panel: a contour drawn in the shape editor or dropped as a file (SVG or CSV), fitted by the wasm core (grasplab-import, the very importer of `grasplab shape import`), the pockets where it is not convex shown with the offer to use its convex hull, and the shape used in the scenario (mass from a density, placed automatically), saved as JSON. The scenario then runs, shares and submits as any other.

import { fitContour, importShape } from "./pkg/grasplab_wasm.js";
import { ShapeEditor } from "./shape-editor.js";
import { download } from "./share.js";

const el = (tag, attrs = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  e.append(...children);
  return e;
};

/** Default areal density of a used shape (kg/m²): a 40 mm disc of it weighs about 75 g. */
const DEFAULT_DENSITY = 60;

export class ShapePanel {
  /**
   * `root`: the panel's element. `getScenario()`: a copy of the scenario shown;
   * `useScenario(s)`: loads a scenario (false, with the form's message, when refused).
   */
  constructor(root, { getScenario, useScenario }) {
    this.root = root;
    this.getScenario = getScenario;
    this.useScenario = useScenario;
    this.report = null;
    const canvas = el("canvas", { class: "shape-canvas", "data-testid": "shape-canvas", tabindex: "0", role: "img", "aria-label": "Shape editor: draw a closed contour, or drop an SVG or CSV file here" });
    this.editor = new ShapeEditor(canvas, { onChange: (points) => this.refit(points) });
    const button = (id, text, onclick, title = "") => el("button", { type: "button", "data-testid": id, title, onclick }, text);
    this.drawButton = button("shape-draw", "Draw", () => this.setMode("draw"), "Draw a new closed contour");
    this.editButton = button("shape-edit", "Edit", () => this.setMode("edit"), "Drag a point; drag an edge to add one; tap a point, then Delete");
    this.file = el("input", { type: "file", accept: ".svg,.csv,image/svg+xml,text/csv", "data-testid": "shape-file", onchange: () => this.file.files[0] && this.load(this.file.files[0]) });
    this.message = el("p", { class: "message", "data-testid": "shape-message", role: "status", "aria-live": "polite" });
    this.error = el("p", { class: "error", "data-testid": "shape-error", role: "alert", hidden: "" });
    this.hullButton = button("shape-hull", "Use the convex hull", () => this.use(), "Replace the contour's pockets by its convex hull and use it");
    this.hullButton.hidden = true;
    this.useButton = button("shape-use", "Use this shape", () => this.use());
    this.useButton.disabled = true;
    this.density = el("input", { type: "number", min: "0", step: "any", value: String(DEFAULT_DENSITY), "data-testid": "shape-density", "aria-label": "density (kg/m²)" });
    this.json = el("pre", { class: "shape-json", "data-testid": "shape-json" });
    canvas.addEventListener("dragover", (e) => e.preventDefault());
    canvas.addEventListener("drop", (e) => {
      e.preventDefault();
      const f = e.dataTransfer?.files?.[0];
      if (f) this.load(f);
    });
    root.append(
      el("p", { class: "hint" }, "Draw a closed contour (mouse, pen or finger), or drop an SVG (its first closed path) or a CSV of points (x_m,y_m). The core fits its convex hull, rounded within 1 % of its size."),
      el(
        "div",
        { class: "row wrap" },
        this.drawButton,
        this.editButton,
        button("shape-undo", "Undo", () => this.editor.undo(), "Undo the last edit (Ctrl+Z)"),
        button("shape-delete", "Delete point", () => this.editor.deleteSelected(), "Delete the selected point (Delete)"),
      ),
      canvas,
      el("div", { class: "row wrap" }, el("label", { class: "file" }, "Open SVG or CSV… ", this.file), el("label", {}, "density (kg/m²) ", this.density)),
      this.error,
      this.message,
      el("div", { class: "row wrap" }, this.useButton, this.hullButton, button("shape-save", "Save shape JSON", () => this.save())),
      el("details", {}, el("summary", {}, "Shape JSON (the scenario's object.shape)"), this.json),
    );
    this.setMode("draw");
    this.show(null);
  }

  setMode(mode) {
    this.editor.mode = mode;
    this.drawButton.setAttribute("aria-pressed", String(mode === "draw"));
    this.editButton.setAttribute("aria-pressed", String(mode === "edit"));
    this.editor.draw();
  }

  /** Reads a dropped or chosen file and imports it in the core. */
  async load(file) {
    const bytes = new Uint8Array(await file.arrayBuffer());
    let report;
    try {
      report = JSON.parse(importShape(file.name, bytes));
    } catch (e) {
      this.fail(e.message ?? String(e));
      return;
    }
    this.editor.setPoints(report.contour_m, { notify: false, fit: true });
    this.show(report, `${file.name}: ${report.contour_m.length} points imported.`);
  }

  /** Fits an edited or drawn contour. */
  refit(points) {
    if (points.length < 3) {
      this.show(null);
      return;
    }
    try {
      this.show(JSON.parse(fitContour(new Float64Array(points.flat()))));
    } catch (e) {
      this.fail(e.message ?? String(e));
    }
  }

  fail(text) {
    this.error.textContent = text;
    this.error.hidden = false;
    this.report = null;
    this.editor.report = null;
    this.editor.draw();
    this.useButton.disabled = true;
    this.hullButton.hidden = true;
    this.json.textContent = "";
    this.message.textContent = "";
    this.root.dataset.convex = "";
  }

  show(report, note = "") {
    this.report = report;
    this.editor.report = report;
    this.editor.draw();
    this.error.hidden = true;
    this.json.textContent = report ? JSON.stringify(report.shape, null, 2) : "";
    this.useButton.disabled = !report || !report.convex;
    this.hullButton.hidden = !report || report.convex;
    this.root.dataset.convex = report ? String(report.convex) : "";
    if (!report) {
      this.message.textContent = note;
      return;
    }
    const mm = (v) => (v * 1e3).toFixed(2);
    const hull = `hull of ${report.hull.length} vertices, fillets ≥ ${mm(report.min_fillet_radius_m)} mm, tolerance ${mm(report.tolerance_m)} mm`;
    this.message.textContent = report.convex
      ? `${note} Convex: ${hull}.`.trim()
      : `${note} Not convex at ${report.pockets.length} place${report.pockets.length === 1 ? "" : "s"} (red): ${report.pockets
          .map((p) => `points ${p.from_point}–${p.to_point}, ${mm(p.depth_m)} mm deep`)
          .join("; ")}. Use the convex hull instead? (${hull})`.trim();
  }

  /** The scenario shown with this shape: its mass from the density, placed automatically. */
  scenarioWithShape() {
    const s = this.getScenario();
    const density = Number(this.density.value);
    s.object = { mass_from_density_kg_per_m2: density, shape: this.report.shape };
    s.initial = { ...s.initial, placement: "auto" };
    return s;
  }

  use() {
    if (!this.report) return;
    if (this.useScenario(this.scenarioWithShape())) this.message.textContent = "The shape is the scenario's object: play it, share its link or submit it as a job.";
  }

  save() {
    if (this.report) download("shape.json", `${JSON.stringify(this.report.shape, null, 2)}\n`, "application/json");
  }
}
