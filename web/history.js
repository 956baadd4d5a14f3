// The samples of the current run kept column by column (Float64Arrays that grow), for the plots, the timeline and the CSV export: the one store of the page's rows, filled from the wasm run's transfer buffer or straight from a live session's frames (binary frames' rows read in place as Float64Arrays), with the number of each run's first sample kept and the samples a frame said were missed counted.

/** Most rows kept; beyond, the oldest half is dropped (the timeline then starts later). */
export const MAX_ROWS = 200_000;

export class History {
  constructor(columnCount) {
    this.width = columnCount;
    this.clear();
  }

  clear() {
    this.length = 0;
    this.capacity = 1024;
    this.cols = Array.from({ length: this.width }, () => new Float64Array(this.capacity));
    this.dropped = 0;
    /** The run's number of the next sample expected, and the samples it lost (never here). */
    this.next = 0;
    this.missed = 0;
    this.version = (this.version ?? 0) + 1;
  }

  grow(needed) {
    if (needed <= this.capacity) return;
    let cap = this.capacity;
    while (cap < needed) cap *= 2;
    this.cols = this.cols.map((c) => {
      const bigger = new Float64Array(cap);
      bigger.set(c.subarray(0, this.length));
      return bigger;
    });
    this.capacity = cap;
  }

  /**
   * Appends rows given flat, row after row, `width` values each in the order of `map` (the
   * column of each value; default: every column in order); columns `map` leaves out are NaN.
   * `first` is the run's number of the first row (default: the next expected); rows before it
   * that never came are counted in `missed`. Returns how many rows were appended.
   */
  appendRows(flat, { width = this.width, map = null, first = this.next } = {}) {
    const rows = width > 0 ? Math.floor(flat.length / width) : 0;
    if (first > this.next) this.missed += first - this.next;
    this.next = Math.max(this.next, first + rows);
    if (rows === 0) return 0;
    if (this.length + rows > MAX_ROWS) this.dropOldest(Math.max(this.length + rows - MAX_ROWS, MAX_ROWS >> 1));
    this.grow(this.length + rows);
    const at0 = this.length;
    if (map) for (const col of this.cols) col.fill(NaN, at0, at0 + rows);
    for (let j = 0; j < width; j++) {
      const col = this.cols[map ? map[j] : j];
      let at = at0;
      for (let r = 0; r < rows; r++) col[at++] = flat[r * width + j];
    }
    this.length += rows;
    return rows;
  }

  dropOldest(n) {
    n = Math.min(n, this.length);
    for (const c of this.cols) c.copyWithin(0, n, this.length);
    this.length -= n;
    this.dropped += n;
    this.version += 1;
  }

  /** Column `j` over the kept rows (a view, valid until the next append). */
  column(j) {
    return this.cols[j].subarray(0, this.length);
  }

  /** Row `k` as a Float64Array. */
  row(k) {
    const out = new Float64Array(this.width);
    for (let j = 0; j < this.width; j++) out[j] = this.cols[j][k];
    return out;
  }

  last() {
    return this.length ? this.row(this.length - 1) : null;
  }

  /** The index of the last row at or before time `t` (column 0 is time). */
  indexAt(t) {
    const time = this.cols[0];
    let lo = 0;
    let hi = this.length - 1;
    if (hi < 0) return -1;
    if (t >= time[hi]) return hi;
    if (t <= time[0]) return 0;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (time[mid] <= t) lo = mid;
      else hi = mid;
    }
    return lo;
  }

  /** The rows as CSV text with `names` as the header (numbers round-trip exactly). */
  toCsv(names) {
    const lines = [names.join(",")];
    for (let k = 0; k < this.length; k++) {
      const cells = new Array(this.width);
      for (let j = 0; j < this.width; j++) {
        const v = this.cols[j][k];
        cells[j] = Number.isFinite(v) ? String(v) : "";
      }
      lines.push(cells.join(","));
    }
    return `${lines.join("\n")}\n`;
  }
}
