#!/usr/bin/env bash
# The main job on one machine: set-up, build, then swim every example creature for 60 simulated
# seconds in water and print how far each got.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
./build/client/ero simulate examples/creatures/*.json --seconds 60
