// The columns of a run's sample rows, from sim-core's column table (wasm's `columnTable()`: each column's key, label, units and panel, and the plot panels): lookup by key, and how a person is shown each value.

/** The columns of one run, looked up by key. `table` is sim-core's column-table document. */
export class Columns {
  constructor(table) {
    this.table = table;
    this.names = table.columns.map((c) => c.key);
    this.byName = new Map(this.names.map((n, i) => [n, i]));
    this.byKey = new Map(table.columns.map((c) => [c.key, c]));
  }

  get count() {
    return this.names.length;
  }

  /** The plot panels, each `{id, title, axis, display_unit, display_scale, playground, series, references}`. */
  get panels() {
    return this.table.panels;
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

  /** The key of `quantity` at `finger` and `joint` (from 1), e.g. `("q", 1, 2)` → `q_1_2_rad`. */
  key(quantity, finger = null, joint = null) {
    const c = this.table.columns.find((c) => c.quantity === quantity && (c.finger ?? null) === finger && (c.joint ?? null) === joint);
    if (!c) throw new Error(`no column for ${quantity} ${finger ?? ""} ${joint ?? ""}`);
    return c.key;
  }

  /** The column's description: `{key, label, finger, joint, unit_symbol, display_unit, display_scale, description, panel}`. */
  describe(name) {
    return this.byKey.get(name);
  }
}
