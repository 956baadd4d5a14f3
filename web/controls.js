// The scenario form: controller and gains, object shape and its parameters, hand, initial pose, integrator and sampling; each input edits one field path of the scenario JSON, and sim-core's error (field path first) is shown beside the form and on the input it names.

/** A DOM element: `el("label", {class: "x"}, child…)`. */
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "class") e.className = v;
    else if (k === "dataset") Object.assign(e.dataset, v);
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : v);
  }
  e.append(...children.flat().filter((c) => c !== null && c !== undefined && c !== false));
  return e;
}

/** Splits `a.b[0].c` into keys and indices. */
export function parsePath(path) {
  const out = [];
  for (const part of path.split(".")) {
    const m = /^([^[]*)((?:\[\d+\])*)$/.exec(part);
    if (m[1]) out.push(m[1]);
    for (const i of m[2].matchAll(/\[(\d+)\]/g)) out.push(Number(i[1]));
  }
  return out;
}

export function getPath(obj, path) {
  return parsePath(path).reduce((o, k) => (o === undefined || o === null ? undefined : o[k]), obj);
}

export function setPath(obj, path, value) {
  const keys = parsePath(path);
  let o = obj;
  keys.slice(0, -1).forEach((k, i) => {
    if (o[k] === undefined || o[k] === null) o[k] = typeof keys[i + 1] === "number" ? [] : {};
    o = o[k];
  });
  const last = keys[keys.length - 1];
  if (value === undefined) delete o[last];
  else o[last] = value;
}

/** The text of an input as JSON: a number when it is one, null when empty, else the text (sim-core then says what it expected). */
export function numberOf(text) {
  const s = String(text).trim();
  if (s === "") return null;
  const n = Number(s);
  return Number.isFinite(n) ? n : s;
}

/** "a, b" → [a, b] (numbers where they parse). */
function listOf(text) {
  return String(text).split(/[,;\s]+/).filter(Boolean).map(numberOf);
}

/** A number or "k1, k2" (a per-finger gain). */
function perFingerOf(text) {
  const parts = listOf(text);
  return parts.length === 1 ? parts[0] : parts;
}

/** "x y" per line → [[x, y], …]. */
function pointsOf(text) {
  return String(text).split(/\n/).map((l) => l.trim()).filter(Boolean).map((l) => listOf(l));
}

const showList = (v) => (Array.isArray(v) ? v.join(", ") : v ?? "");
const showPoints = (v) => (Array.isArray(v) ? v.map((p) => p.join(" ")).join("\n") : "");

const SHAPES = {
  circle: { label: "circle", fields: [["radius_m", "radius (m)"]] },
  ellipse: { label: "ellipse", fields: [["semi_axis_x_m", "semi-axis x (m)"], ["semi_axis_y_m", "semi-axis y (m)"]] },
  half_disk: { label: "half disk (the paper's object)", fields: [["radius_m", "radius (m)"], ["fillet_radius_m", "corner fillet (m, optional)"]] },
  superellipse: { label: "superellipse", fields: [["a_m", "a (m)"], ["b_m", "b (m)"], ["exponent", "exponent n (≥ 2)"]] },
  rounded_polygon: { label: "rounded polygon", fields: [["vertices_m", "vertices (m): x y per line, counter-clockwise", "points"], ["fillet_radii_m", "fillet radius (m, optional)"]] },
  smooth_curve: { label: "smooth closed spline", fields: [["points_m", "points (m): x y per line, counter-clockwise", "points"]] },
};

/** A shape of `type` of about the size `s` (m), to start editing from. */
function defaultShape(type, s) {
  const ring = (n, rx, ry) => Array.from({ length: n }, (_, k) => {
    const a = (2 * Math.PI * k) / n;
    return [+(rx * Math.cos(a)).toPrecision(6), +(ry * Math.sin(a)).toPrecision(6)];
  });
  switch (type) {
    case "circle": return { type, radius_m: s };
    case "ellipse": return { type, semi_axis_x_m: s, semi_axis_y_m: +(1.25 * s).toPrecision(6) };
    case "half_disk": return { type, radius_m: s };
    case "superellipse": return { type, a_m: s, b_m: s, exponent: 4 };
    case "rounded_polygon": {
      // a hexagon with flat sides (not corners) at distance s along ±x, where the tips are
      const R = s / Math.cos(Math.PI / 6);
      const vertices = Array.from({ length: 6 }, (_, k) => {
        const a = Math.PI / 6 + (Math.PI / 3) * k;
        return [+(R * Math.cos(a)).toPrecision(6), +(R * Math.sin(a)).toPrecision(6)];
      });
      return { type, vertices_m: vertices, fillet_radii_m: +(0.15 * s).toPrecision(4) };
    }
    default: return { type: "smooth_curve", points_m: ring(8, s, +(1.2 * s).toPrecision(6)) };
  }
}

function sizeOf(shape) {
  return shape.radius_m ?? shape.semi_axis_x_m ?? shape.a_m ?? 0.02;
}

const LAWS = {
  shaping: "proposed shaping controller (eqs. 9–10)",
  tactile: "tactile controller [24]",
  estimator: "estimator controller [23]",
};

function defaultController(law, from) {
  const base = { law, kv: from.kv ?? 0.006, f_d_n: from.f_d_n ?? 4 };
  if (law === "shaping") return { ...base, gamma_s_deg: 90 };
  if (law === "tactile") return { ...base, sensor: { angle_error_deg: [0, 0], noise_std_deg: 0, noise_rate_hz: 1000, seed: 0 } };
  return { ...base, gain: 0.001 };
}

export class ScenarioForm {
  /** Renders into `form`; `onChange(scenario)` after every edit. */
  constructor(form, errorBox, onChange, mirror = null) {
    this.form = form;
    this.errorBox = errorBox;
    this.mirror = mirror; // a second place for the message (the viewer's banner)
    this.onChange = onChange;
    this.scenario = null;
    form.addEventListener("input", (e) => this.edited(e));
    form.addEventListener("change", (e) => this.edited(e));
    form.addEventListener("submit", (e) => e.preventDefault());
  }

  /** Shows `scenario` (a parsed scenario object) in the form. */
  show(scenario) {
    this.scenario = structuredClone(scenario);
    this.render();
  }

  input(path, label, kind = "number", attrs = {}) {
    const v = getPath(this.scenario, path);
    const value = kind === "list" || kind === "per-finger" ? showList(v) : kind === "points" ? showPoints(v) : v ?? "";
    const id = `f-${path.replace(/[^a-z0-9]+/gi, "-")}`;
    const common = { id, name: path, dataset: { path, kind }, "aria-describedby": "scenario-error", ...attrs };
    const control = kind === "points"
      ? el("textarea", { ...common, rows: 5, spellcheck: "false" }, String(value))
      : el("input", { ...common, type: kind === "number" ? "number" : "text", step: "any", value: String(value), inputmode: "decimal" });
    if (kind === "points") control.value = String(value);
    return el("label", { for: id }, label, control);
  }

  select(path, label, options, value, attrs = {}) {
    const id = `f-${path.replace(/[^a-z0-9]+/gi, "-")}`;
    return el("label", { for: id }, label, el("select", { id, dataset: { path, kind: "select" }, ...attrs },
      ...Object.entries(options).map(([k, text]) => el("option", { value: k, selected: k === value }, text))));
  }

  render() {
    const s = this.scenario;
    const c = s.controller;
    const shape = s.object.shape;
    const integ = s.integrator;
    const lawFields = [];
    if (c.law === "shaping") {
      if (c.gamma_s && !("gamma_s_deg" in c)) {
        lawFields.push(el("p", { class: "hint" }, `γs follows a ${c.gamma_s.type} schedule (edit it in the JSON).`));
      } else {
        lawFields.push(this.input("controller.gamma_s_deg", "γs at the start (deg)"));
      }
    } else if (c.law === "tactile") {
      lawFields.push(
        this.input("controller.sensor.angle_error_deg", "sensor error e₁, e₂ (deg)", "list"),
        this.input("controller.sensor.noise_std_deg", "sensor noise σ (deg)"),
      );
    } else {
      lawFields.push(this.input("controller.gain", "estimator gain γᵢ", "per-finger"));
    }
    const shapeInfo = SHAPES[shape.type] ?? SHAPES.circle;
    const fingersQ = s.initial.fingers.map((f, i) => (f.q_deg
      ? this.input(`initial.fingers[${i}].q_deg`, `finger ${i + 1} joints q${i + 1} (deg)`, "list")
      : this.input(`initial.fingers[${i}].q_rad`, `finger ${i + 1} joints q${i + 1} (rad)`, "list")));
    const theta = "theta_deg" in s.initial.object || !("theta_rad" in s.initial.object)
      ? this.input("initial.object.theta_deg", "θ_o (deg)")
      : this.input("initial.object.theta_rad", "θ_o (rad)");
    const integFields = integ.method === "rk4"
      ? [this.input("integrator.dt_secs", "step dt (s)")]
      : [this.input("integrator.rtol", "relative tolerance"), this.input("integrator.atol", "absolute tolerance")];

    this.form.replaceChildren(
      el("fieldset", { class: "group" }, el("legend", {}, "Controller"),
        this.select("controller.law", "law", LAWS, c.law, { "data-testid": "law" }),
        el("div", { class: "grid2" },
          this.input("controller.f_d_n", "f_d, desired force (N)"),
          this.input("controller.kv", "k_v (N·m·s/rad)", "per-finger"),
          ...lawFields)),
      el("fieldset", { class: "group" }, el("legend", {}, "Object"),
        this.select("object.shape.type", "shape", Object.fromEntries(Object.entries(SHAPES).map(([k, v]) => [k, v.label])), shape.type, { "data-testid": "shape-type" }),
        el("div", { class: "grid2" },
          ...shapeInfo.fields.map(([key, label, kind]) => this.input(`object.shape.${key}`, label, kind ?? "number")),
          this.input("object.mass_kg", "mass m_o (kg)"),
          this.input("object.inertia_kg_m2", "inertia I_o (kg·m²)"))),
      el("fieldset", { class: "group" }, el("legend", {}, "Hand"),
        el("div", { class: "grid2" },
          this.input("hand.tip_radius_m", "tip radius r (m)", "number", { "data-testid": "tip-radius" }),
          this.input("hand.fingers[1].base_m", "finger 2 base x, y (m)", "list"))),
      el("fieldset", { class: "group" }, el("legend", {}, "Initial pose"),
        el("p", { class: "hint" }, "Or drag the object in the viewer: sim-core projects the pose onto contact."),
        el("div", { class: "grid3" },
          this.input("initial.object.x_m", "x_o (m)", "number", { "data-testid": "object-x" }),
          this.input("initial.object.y_m", "y_o (m)", "number", { "data-testid": "object-y" }),
          theta),
        ...fingersQ),
      el("fieldset", { class: "group" }, el("legend", {}, "Integration"),
        el("div", { class: "grid2" },
          this.select("integrator.method", "method", { dopri5: "Dormand–Prince 5(4)", dopri5_rodas4: "DOPRI5, RODAS4 when stiff", rk4: "Runge–Kutta 4" }, integ.method),
          ...integFields,
          this.input("duration_secs", "duration (s)"),
          this.input("sample_interval_secs", "sample interval (s)"))),
    );
  }

  edited(e) {
    const t = e.target;
    const path = t.dataset?.path;
    if (!path || !this.scenario) return;
    // Text fields apply on every keystroke ("input"), selects once ("change").
    if ((e.type === "change") !== (t.dataset.kind === "select")) return;
    const s = this.scenario;
    let rerender = false;
    if (path === "controller.law") {
      s.controller = defaultController(t.value, s.controller);
      rerender = true;
    } else if (path === "object.shape.type") {
      // A centred shape goes between the fingertips at the start, sized to touch them, so that
      // sim-core can project the pose onto contact (the app knows where the tips are).
      const place = t.value === "half_disk" ? null : this.placeHint?.();
      if (place) {
        s.initial.object.x_m = +place.x.toFixed(6);
        s.initial.object.y_m = +place.y.toFixed(6);
      }
      s.object.shape = defaultShape(t.value, +(place?.size ?? sizeOf(s.object.shape)).toPrecision(4));
      rerender = true;
    } else if (path === "integrator.method") {
      // The two adaptive methods share their tolerances; switching between them keeps them.
      const tol = s.integrator.rtol === undefined ? { rtol: 1e-8, atol: 1e-10 } : { rtol: s.integrator.rtol, atol: s.integrator.atol };
      s.integrator = t.value === "rk4" ? { method: "rk4", dt_secs: 1e-4 } : { method: t.value, ...tol };
      rerender = true;
    } else {
      const kind = t.dataset.kind;
      let value;
      if (kind === "list") value = listOf(t.value);
      else if (kind === "per-finger") value = perFingerOf(t.value);
      else if (kind === "points") value = pointsOf(t.value);
      else value = numberOf(t.value);
      // An emptied optional field is left out rather than sent as null.
      const optional = /fillet|noise_std/.test(path);
      setPath(s, path, value === null && optional ? undefined : value);
    }
    if (rerender) this.render();
    this.onChange(structuredClone(s), { path });
  }

  /** Shows sim-core's message (or clears it with null), marking the input of its field path. */
  showError(message) {
    for (const i of this.form.querySelectorAll("[aria-invalid]")) i.removeAttribute("aria-invalid");
    const box = this.errorBox;
    if (this.mirror) {
      this.mirror.hidden = !message;
      this.mirror.textContent = message ?? "";
    }
    if (!message) {
      box.hidden = true;
      box.textContent = "";
      return;
    }
    const m = /^([^\s:]+): ([\s\S]*)$/.exec(message);
    box.replaceChildren(...(m ? [el("span", { class: "field-path" }, m[1]), `: ${m[2]}`] : [message]));
    box.hidden = false;
    if (m) {
      const field = [...this.form.querySelectorAll("[data-path]")].find((i) => m[1] === i.dataset.path || m[1].startsWith(`${i.dataset.path}[`) || m[1].startsWith(`${i.dataset.path}.`));
      field?.setAttribute("aria-invalid", "true");
    }
  }
}
