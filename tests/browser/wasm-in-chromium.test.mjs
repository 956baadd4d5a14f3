// The served WASM package works in chromium: imported by the page's origin, it lists the
// presets and runs the Fig. 7 preset to its end with the native trajectory hash and final force.
import { assert, assertClose, env, launch, nativeRun, step } from "./lib.mjs";

const { url } = env();
const native = nativeRun("scenarios/fig7_shaping_90.json");
const browser = await launch();
try {
  const { page, errors } = browser;
  await page.goto(`${url}/`);
  const result = await step("the Fig. 7 preset runs in WASM in chromium", () =>
    page.evaluate(async () => {
      const wasm = await import("/pkg/grasplab_wasm.js");
      await wasm.default();
      const sim = wasm.Sim.fromPreset("fig7_shaping_90");
      // Frames of 1/60 s, as the page plays: the bits must not depend on them.
      while (sim.status() === "running") sim.advance(1 / 60);
      const names = sim.columnNames();
      const last = sim.observables();
      return {
        presets: wasm.presets(),
        status: sim.status(),
        hash: sim.trajectoryHash(),
        samples: sim.sampleCount(),
        f_c: [last[names.indexOf("f_c_1_n")], last[names.indexOf("f_c_2_n")]],
      };
    }),
  );
  assert(result.presets.includes("fig7_shaping_90"), `presets: ${result.presets}`);
  assert(result.status === "finished", `status ${result.status}`);
  assert(result.samples === native.samples, `${result.samples} samples vs ${native.samples}`);
  assert(
    result.hash === native.trajectory_hash,
    `hash ${result.hash} in chromium vs ${native.trajectory_hash} natively`,
  );
  for (const i of [0, 1]) {
    assertClose(result.f_c[i], native.final.contact_force_n[i], 1e-12, `f_c${i + 1}`, { relative: true });
  }
  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
  console.log(`chromium: hash ${result.hash} = native, ${result.samples} samples`);
} finally {
  await browser.close();
}
