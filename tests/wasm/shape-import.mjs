// Imports shape files in WebAssembly (the `wasm-bindgen --target web` package of
// scripts/build-wasm.sh, loaded synchronously) with the page's `importShape`, and prints one
// JSON line per file: {file, report}. tests/shapes.rs compares each report's shape with what
// `grasplab shape import` writes for the same file.
//
//   node tests/wasm/shape-import.mjs [--pkg web/pkg] FILE...
import { readFileSync } from "node:fs";
import { basename, join, resolve } from "node:path";
import { pathToFileURL } from "node:url";

const args = process.argv.slice(2);
let pkg = "web/pkg";
const files = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--pkg") pkg = args[++i];
  else files.push(args[i]);
}

const glue = await import(pathToFileURL(resolve(pkg, "grasplab_wasm.js")).href);
glue.initSync({ module: readFileSync(join(pkg, "grasplab_wasm_bg.wasm")) });

for (const file of files) {
  const report = JSON.parse(glue.importShape(basename(file), readFileSync(file)));
  process.stdout.write(`${JSON.stringify({ file, report })}\n`);
}
