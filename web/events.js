// The run's health events as sim-core reports them (`{kind, finger, corner, time_secs, action}`: a finger passing a kinematic singularity recorded, or the event that stopped the run), from either run source (the wasm Sim's log, the live `event` messages), shown one way: a mark at each event's time on the timeline, and the list in the numbers panel (readout.js).

import { el } from "./controls.js";

/** What the run did, in words. */
const DID = { record: "recorded", stop: "stopped the run" };

/** The most marks drawn on the timeline (sim-core keeps up to 100 events of a kind). */
const MAX_MARKS = 400;

/** Half the width of the range input's thumb (px): the track's ends are inset by it. */
const THUMB_HALF_PX = 8;

/** `finger_singular (finger 1) at 0.1212 s — recorded` */
export function eventLabel(e) {
  const where = [e.finger == null ? null : `finger ${e.finger}`, e.corner == null ? null : `corner ${e.corner}`].filter(Boolean).join(", ");
  return `${e.kind}${where ? ` (${where})` : ""} at ${e.time_secs.toFixed(4)} s — ${DID[e.action] ?? e.action}`;
}

/** `{kind: n}` of the recorded events not kept, in words (`""` when there are none). */
export function suppressedLabel(suppressed) {
  const parts = Object.entries(suppressed ?? {}).filter(([, n]) => n > 0).map(([kind, n]) => `${n} more ${kind}`);
  return parts.length ? `${parts.join(", ")} (recorded, not kept)` : "";
}

/** The events of the run shown: a run source hands over `{list, suppressed}` whole. */
export class RunEvents {
  constructor() {
    this.version = 0;
    this.clear();
  }

  clear() {
    this.replace({ list: [], suppressed: {} });
  }

  replace({ list, suppressed = {} }) {
    this.list = list;
    this.suppressed = suppressed;
    this.version += 1;
  }
}

/** The marks on the timeline: one per event between its ends, coloured and shaped by action;
 * a mark shows its label on hover or focus, and a click on it scrubs to its time. */
export class TimelineMarks {
  constructor(root, onPick) {
    this.root = root;
    this.onPick = onPick;
    this.key = "";
  }

  /** Shows `events` (a RunEvents) on a timeline from `t0` to `t1` (s). */
  show(events, t0, t1) {
    const key = `${events.version}:${t0}:${t1}`;
    if (key === this.key) return;
    this.key = key;
    const span = t1 - t0;
    const marks = span > 0 ? events.list.filter((e) => e.time_secs >= t0 && e.time_secs <= t1).slice(0, MAX_MARKS) : [];
    this.root.replaceChildren(...marks.map((e) => {
      const label = eventLabel(e);
      const f = (e.time_secs - t0) / span;
      return el("button", {
        type: "button",
        class: `event-mark ${e.action} ${f < 0.5 ? "label-right" : "label-left"}`,
        style: `left: calc(${THUMB_HALF_PX}px + ${f} * (100% - ${2 * THUMB_HALF_PX}px))`,
        "data-testid": "event-mark",
        "data-kind": e.kind,
        "data-finger": e.finger ?? "",
        "data-action": e.action,
        "data-time": String(e.time_secs),
        "data-label": label,
        "aria-label": label,
        onclick: () => this.onPick(e.time_secs),
      });
    }));
  }
}
