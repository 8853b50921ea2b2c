#!/bin/bash
# The integration check of a run's creature with and without collisions between its own parts
# (docs/physics.md, "Collisions"):
#   scripts/collision_check.sh RUN_FOLDER GENOME [--check-seeds N]
# RUN_FOLDER holds the run's spec.txtpb; ERO_BIN names another `ero`.
set -euo pipefail
if [ $# -lt 2 ] || [ ! -f "$1/spec.txtpb" ] || [ ! -f "$2" ]; then
  echo "usage: $0 RUN_FOLDER GENOME [ero simulate --check flags]" >&2
  echo "(RUN_FOLDER/spec.txtpb and GENOME must exist)" >&2
  exit 2
fi
run=$1 genome=$2; shift 2
ero=${ERO_BIN:-$(dirname "$0")/../build/client/ero}
spec=$(mktemp --suffix=.txtpb); trap 'rm -f "$spec"' EXIT
# The spec as run with self_collision off (its physics block holds every field, as ero run writes).
grep -v "self_collision" "$run/spec.txtpb" | sed 's/^\(    max_joint_speed: .*\)$/\1\n    self_collision: false/' > "$spec"
grep -q "self_collision: false" "$spec" || { echo "error: $run/spec.txtpb has no physics block to change" >&2; exit 1; }
echo "== self-collision on"
"$ero" simulate "$genome" --project "$run" --check "$@"
echo "== self-collision off"
"$ero" simulate "$genome" --project "$spec" --check "$@"
