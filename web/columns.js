// Column names of the observables rows (sim-core's order, units in the names): lookup by name, and readable labels and units for display.

/** Units as they end a column name, longest first, with how they are shown. */
const UNITS = [
  ["rad_per_s", "rad/s"],
  ["m_per_s", "m/s"],
  ["rad", "deg"],
  ["nm", "N·m"],
  ["s", "s"],
  ["m", "m"],
  ["n", "N"],
  ["j", "J"],
  ["w", "W"],
  ["1", ""],
];

/** The paper's symbols for the stems of the column names. */
const SYMBOLS = {
  t: "t", q: "q", qdot: "q̇", x_o: "x_o", y_o: "y_o", theta_o: "θ_o", xdot_o: "ẋ_o", ydot_o: "ẏ_o",
  thetadot_o: "θ̇_o", f: "f", lambda: "λ", f_c: "f_c", delta_f: "Δf", delta_lambda: "Δλ", delta_n: "ΔN",
  s_n: "S_N", phi_f: "φ_f", phi_f_geometric: "φ_f(eq.1) ", alpha: "α", phi0: "φ0", phi: "φ", gamma_s: "γs",
  phi2_minus_phi1: "φ2 − φ1", phi_t: "φ_t", interaction_length: "l", tip_distance: "‖t1t2‖",
  line_angle: "∠(t1t2, c1c2)", v: "V", w: "W", dissipated: "∫W", kinetic_energy: "K",
  actuator_work: "∫uᵀq̇", friction_needed: "|λ|/f", max_position_residual: "residual",
  max_velocity_residual: "velocity residual",
};

export const DEG_PER_RAD = 180 / Math.PI;

/** Splits a column name into stem, index suffix and unit: `f_c_1_n` → {stem "f_c", index "1", unit "n"}. */
export function parseColumn(name) {
  for (const [unit] of UNITS) {
    if (!name.endsWith(`_${unit}`)) continue;
    const head = name.slice(0, -unit.length - 1);
    const m = /^(.*?)(\d?)(?:_(\d+))?$/.exec(head);
    let stem = m[1];
    let finger = m[2];
    const index = m[3] ?? "";
    // Only the per-joint columns (q, qdot) carry a finger number; phi0's digit is its own.
    if (finger && stem !== "q" && stem !== "qdot") {
      stem = `${stem}${finger}`;
      finger = "";
    }
    return { stem, finger, index, unit };
  }
  return { stem: name, finger: "", index: "", unit: "" };
}

/** A readable label and display unit: `f_c_1_n` → {label "f_c1", unit "N"}; angles are shown in degrees. */
export function columnLabel(name) {
  const { stem, finger, index, unit } = parseColumn(name);
  const shown = UNITS.find(([u]) => u === unit)?.[1] ?? unit;
  const symbol = SYMBOLS[stem] ?? stem;
  const sub = finger ? `${finger}${index}` : index;
  return { label: sub ? `${symbol}${sub}` : symbol, unit: shown, degrees: unit === "rad" };
}

/** The columns of one run, looked up by name. */
export class Columns {
  constructor(names) {
    this.names = Array.from(names);
    this.byName = new Map(this.names.map((n, i) => [n, i]));
  }

  get count() {
    return this.names.length;
  }

  has(name) {
    return this.byName.has(name);
  }

  /** The index of column `name` (throws when there is none: a typo must not draw zeros). */
  i(name) {
    const k = this.byName.get(name);
    if (k === undefined) throw new Error(`no column ${name}`);
    return k;
  }
}
