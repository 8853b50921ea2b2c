#!/usr/bin/env bash
# The main job on one machine: set-up, build, then a short evolution of swimming creatures
# (examples/swimming_short.txtpb) with the embedded server and one worker thread per core, and
# finally the best creature of the last generation evaluated again from its results folder.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
./build/client/ero run examples/swimming_short.txtpb --out results/swimming_short --overwrite
last=$(ls results/swimming_short/best | tail -n 1)
echo
./build/client/ero simulate "results/swimming_short/best/$last" --project results/swimming_short
