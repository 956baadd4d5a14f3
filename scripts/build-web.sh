#!/usr/bin/env bash
# Builds everything the playground serves that is not in git: the WASM package (web/pkg/, by
# scripts/build-wasm.sh) and the npm packages it imports, copied into web/vendor/ (uPlot, the
# Rerun web viewer). npm packages come from the registry with `npm ci` (package-lock.json);
# nothing is downloaded when the page runs. Both output folders are git-ignored.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/build-wasm.sh web/pkg

command -v npm >/dev/null || scripts/apt-install.sh "the playground's npm packages" nodejs npm
# npm ci only when the lock file changed since the last install (a copy of it is the stamp).
stamp=node_modules/.grasplab-package-lock.json
if ! cmp -s package-lock.json "$stamp" 2>/dev/null; then
  npm ci --no-audit --no-fund --ignore-scripts
  cp package-lock.json "$stamp"
fi

rm -rf web/vendor
mkdir -p web/vendor/uplot web/vendor/rerun-web-viewer web/vendor/swagger-ui
cp node_modules/uplot/dist/uPlot.esm.js node_modules/uplot/dist/uPlot.min.css \
  node_modules/uplot/LICENSE web/vendor/uplot/
cp node_modules/@rerun-io/web-viewer/{index.js,re_viewer.js,re_viewer_bg.wasm,package.json} \
  web/vendor/rerun-web-viewer/
cp node_modules/swagger-ui-dist/{swagger-ui-bundle.js,swagger-ui.css,LICENSE} web/vendor/swagger-ui/
echo "web/pkg and web/vendor are ready"
