// The samples of the current run kept column by column (Float64Arrays that grow), for the plots, the timeline and the CSV export.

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

  /** Appends rows given flat, row after row (`width` values each); returns how many. */
  appendFlat(flat) {
    const rows = Math.floor(flat.length / this.width);
    if (rows === 0) return 0;
    if (this.length + rows > MAX_ROWS) this.dropOldest(Math.max(this.length + rows - MAX_ROWS, MAX_ROWS >> 1));
    this.grow(this.length + rows);
    const w = this.width;
    for (let j = 0; j < w; j++) {
      const col = this.cols[j];
      let at = this.length;
      for (let r = 0; r < rows; r++) col[at++] = flat[r * w + j];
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
