// Runs presets to their end in WebAssembly (the `wasm-bindgen --target web` package of
// scripts/build-wasm.sh, loaded synchronously) and prints one JSON line per preset: its status,
// sample count, trajectory hash (of the run in one go, and in frames of 1/60 s) and the best
// wall time of `repeats` runs. wasm/tests/parity.rs
// compares the hashes with native runs of the same presets and the times with native speed.
//
//   node tests/wasm/parity.mjs [--pkg web/pkg] [--repeats 3] preset...
import { readFileSync } from "node:fs";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { performance } from "node:perf_hooks";

const args = process.argv.slice(2);
let pkg = "web/pkg";
let repeats = 3;
const names = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--pkg") pkg = args[++i];
  else if (args[i] === "--repeats") repeats = Number(args[++i]);
  else names.push(args[i]);
}
if (names.length === 0) names.push("fig7_shaping_90", "fig5_estimator");

const glue = await import(pathToFileURL(resolve(pkg, "grasplab_wasm.js")).href);
glue.initSync({ module: readFileSync(join(pkg, "grasplab_wasm_bg.wasm")) });
const { Sim, presets } = glue;

const known = presets();
let failed = false;
for (const name of names) {
  if (!known.includes(name)) {
    console.error(`unknown preset ${name}; presets: ${known.join(", ")}`);
    failed = true;
    continue;
  }
  let best = Infinity;
  let result;
  for (let r = 0; r < repeats; r++) {
    const start = performance.now();
    const sim = Sim.fromPreset(name);
    sim.runToEnd();
    const ms = performance.now() - start;
    best = Math.min(best, ms);
    result = {
      preset: name,
      status: sim.status(),
      samples: sim.sampleCount(),
      end_time_secs: sim.time(),
      hash: sim.trajectoryHash(),
    };
    sim.free();
  }
  // As a page advances it: frames of 1/60 s (must give the same bits as the run in one go).
  const framed = Sim.fromPreset(name);
  while (framed.status() === "running") framed.advance(1 / 60);
  result.hash_frames = framed.trajectoryHash();
  framed.free();
  console.log(JSON.stringify({ ...result, wall_ms: best }));
}

// The error path: a bad scenario must throw an Error naming the field, not trap.
try {
  new Sim('{"name": 1}');
  console.error("a bad scenario did not throw");
  failed = true;
} catch (e) {
  if (!(e instanceof Error) || !e.message.startsWith("name")) {
    console.error(`unexpected error for a bad scenario: ${e}`);
    failed = true;
  }
}
process.exit(failed ? 1 : 0);
