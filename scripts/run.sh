#!/usr/bin/env bash
# The main job on one machine: set-up, build, then evaluate every example creature for 60
# simulated seconds in water and print how far each swam.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
printf '%-22s %8s %12s %s\n' creature parts "fitness (m)" "stopped"
for genome in examples/creatures/*.json; do
  ./build/client/ero simulate "$genome" --seconds 60 --json > build/last_result.json
  python3 - "$genome" build/last_result.json <<'PY'
import json, os, sys
r = json.load(open(sys.argv[2]))
name = os.path.splitext(os.path.basename(sys.argv[1]))[0]
print(f"{name:<22} {r['parts']:>8} {r['fitness']:>12.2f} {r['stop_reason'].lower()}")
PY
done
