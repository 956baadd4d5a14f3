// The live-parameter panel: the γs slider with its ramp time and profile (Remark 1), f_d, k_v and the tactile law's sensor error [24]; turns edits into the `set` change objects of the live protocol and shows the law's parameters after a change.

import { numberOf } from "./controls.js";

const $ = (id) => document.getElementById(id);

export class LivePanel {
  /** `apply(change)` sends a change object (docs/live-protocol.md) to the run in charge. */
  constructor(apply) {
    this.apply = apply;
    const gamma = () => apply({
      gamma_s_deg: numberOf($("gamma-number").value),
      gamma_s_ramp_secs: numberOf($("gamma-ramp").value),
      gamma_s_profile: $("gamma-profile").value,
    });
    $("gamma-slider").addEventListener("input", (e) => {
      $("gamma-number").value = e.target.value;
    });
    $("gamma-slider").addEventListener("change", gamma);
    $("gamma-number").addEventListener("change", (e) => {
      $("gamma-slider").value = e.target.value;
      gamma();
    });
    $("live-fd").addEventListener("change", (e) => apply({ f_d_n: numberOf(e.target.value) }));
    $("live-kv").addEventListener("change", (e) => {
      const parts = e.target.value.split(/[,;\s]+/).filter(Boolean).map(numberOf);
      apply({ kv: parts.length === 1 ? parts[0] : parts });
    });
    for (const id of ["live-e1", "live-e2"]) {
      $(id).addEventListener("change", () => apply({ sensor_error_deg: [numberOf($("live-e1").value), numberOf($("live-e2").value)] }));
    }
  }

  /** A line under the panel (red when `error`). */
  say(text, error = false) {
    const m = $("live-message");
    m.textContent = text;
    m.classList.toggle("error", error);
  }

  /** Says what the law's parameters `p` are now (a `set`'s answer). */
  describe(p) {
    const parts = [`f_d = ${p.f_d_n} N`, `k_v = ${[].concat(p.kv).join(", ")}`];
    if (p.gamma_s_deg !== null && p.gamma_s_deg !== undefined) {
      parts.unshift(`γs = ${(+p.gamma_s_deg).toFixed(2)}°`);
      if (p.gamma_s_target_deg !== null && p.gamma_s_target_deg !== undefined) {
        parts.push(`→ ${(+p.gamma_s_target_deg).toFixed(2)}° by t = ${(+p.gamma_s_settles_at_secs).toFixed(3)} s`);
      }
    }
    if (p.sensor_error_deg) parts.push(`sensor error ${p.sensor_error_deg.join(", ")}°`);
    this.say(`now: ${parts.join(" · ")}`);
  }

  /** Shows the parameters `p` of the law in charge (`law` when `p` has none) and enables the fields that law has. */
  sync(p, law = p?.law) {
    const shaping = law === "shaping";
    const tactile = law === "tactile";
    const g = p?.gamma_s_target_deg ?? p?.gamma_s_deg;
    if (shaping && Number.isFinite(g)) {
      $("gamma-slider").value = String(g);
      $("gamma-number").value = String(+(+g).toFixed(6));
    }
    for (const id of ["gamma-slider", "gamma-number", "gamma-ramp", "gamma-profile"]) $(id).disabled = !shaping;
    for (const id of ["live-e1", "live-e2"]) $(id).disabled = !tactile;
    if (p) {
      $("live-fd").value = String(p.f_d_n);
      $("live-kv").value = [].concat(p.kv).join(", ");
      if (p.sensor_error_deg) [$("live-e1").value, $("live-e2").value] = p.sensor_error_deg.map(String);
    }
  }
}
