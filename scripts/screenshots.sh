#!/usr/bin/env bash
# Regenerates the README's pictures (docs/images/) the way the browser tests see the pages:
# headless Chromium, WebGL through SwiftShader. A short evolution of swimmers (100 x 20, about
# 3 minutes on 2 cores), then the page of its last best creature and the run's report; then
# the live dashboard of a second run, taken once a generation ends while it is open.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh --test
./scripts/build.sh
out=results/screenshots
mkdir -p "$out" docs/images
build/client/ero run examples/swimming_short.txtpb --population 100 --generations 20 \
    --out "$out/run" --overwrite --quiet
last=$(ls "$out/run/best" | tail -n 1)
build/client/ero view "$out/run/best/$last" --project "$out/run" -o "$out/creature.html"
build/client/ero report "$out/run" -o "$out/report.html"
shoot() { # url size picture [flags]: the picture once the page has loaded
  chromium --headless --no-sandbox --use-gl=swiftshader --enable-unsafe-swiftshader \
      --user-data-dir="$out/chromium-profile" --hide-scrollbars --window-size="$2" \
      ${4:-} --screenshot="$3" "$1" 2>/dev/null
}
# Files: three seconds of the page's own (virtual) time first, for the charts and the 3D view.
shoot "file://$PWD/$out/creature.html#t=40" 1200,700 docs/images/creature.png --virtual-time-budget=3000
shoot "file://$PWD/$out/report.html" 1200,1500 docs/images/report.png --virtual-time-budget=3000
build/client/ero run examples/swimming_short.txtpb --population 100 --generations 40 \
    --out "$out/live" --overwrite --quiet --http 127.0.0.1:0 > "$out/live.log" 2>&1 &
run=$!
trap 'kill $run 2>/dev/null || true' EXIT
until grep -q "dashboard at" "$out/live.log"; do sleep 0.2; done
url=$(grep -o "http://[^ ]*" "$out/live.log")
sleep 30  # a few generations in
# The live page: its load waits until the generation in progress ends (#selftest, docs/dashboard.md).
shoot "${url}#selftest=1" 1200,1500 docs/images/dashboard.png
ls -l docs/images
