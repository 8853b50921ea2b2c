#!/bin/bash
# Issue 16's figures on a many-core machine, in one run of a few minutes (docs/performance.md,
# "Not measured yet"): goal 1's dispatch through one server with 1 000 simulated workers, goal
# 2 with real ero-workers on every core but two (left to the server), each against the server
# that queues generations whole, and goal 4's serial part at 10 000 on that machine's cores.
# KIT_DIR is scripts/device_kit.sh's (binaries and their libraries, for a machine that has
# none of ERO's packages); a build folder does as well.
#
#   bench/many_core.sh [KIT_DIR]      (.devkit; the tables also go to $OUT/many_core.txt when
#                                     $OUT is set, as on the device machine)
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
KIT=$(cd "${1:-.devkit}" 2>/dev/null && pwd) || { echo "many_core: no kit at ${1:-.devkit}" >&2; exit 1; }
for b in server/ero-server worker/ero-worker client/ero bench/dispatch_bench bench/generation_bench; do
  [ -x "$KIT/$b" ] || { echo "many_core: $KIT/$b is missing (scripts/device_kit.sh)" >&2; exit 1; }
done
export LD_LIBRARY_PATH=$KIT/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
{
CORES=$(nproc)
THREADS=$((CORES > 4 ? CORES - 2 : 2))
echo "== $CORES cores:$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2);" \
     "$(ldd --version | head -1); the kit needs $(cat "$KIT/GLIBC" 2>/dev/null || echo '?')"
echo "== goal 1: dispatch_bench --workers 1000 --seconds 4 --batch B, for B = 1, 8, 32"
lines=2  # (the header once)
for b in 1 8 32; do
  "$KIT/bench/dispatch_bench" --workers 1000 --seconds 4 --batch $b | tail -n $lines
  lines=1
done
echo "== goal 2: bench/worker_efficiency_bench.sh, $THREADS worker threads"
for cfg in "1 $THREADS" "$((THREADS / 4)) 4" "$THREADS 1"; do
  set -- $cfg
  [ "$1" -ge 1 ] || continue
  for flags in "" "--whole-generations"; do
    echo "-- WORKERS=$1 THREADS=$2 SERVER_FLAGS='$flags'"
    SERVER_FLAGS="$flags" WORKERS=$1 THREADS=$2 "$HERE/worker_efficiency_bench.sh" "$KIT" |
        tail -n 1
  done
done
echo "== goal 4: generation_bench --population 10000 --grow 9:11 --generations 5"
"$KIT/bench/generation_bench" --population 10000 --grow 9:11 --generations 5 | tail -n 6
} 2>&1 | tee "${OUT:-/tmp}/many_core.txt"
