#!/bin/bash
# Goal 2 of issue 16 measured with real workers (docs/performance.md, "Generation boundaries"):
# an ero-server and WORKERS ero-worker processes of THREADS threads each on this machine,
# PROJECTS projects (seeds 1, 2, ..., submitted together) of 300 random creatures with 20 s
# tests for GENERATIONS generations. Efficiency = the workers' time evaluating (the server's
# ero_project_task_seconds_total of every project, each task's wall time as its worker measured
# it) / (WORKERS x THREADS x the wall time from the first submit to the last project's end).
# The server shares the machine's cores with the workers.
#
#   bench/worker_efficiency_bench.sh [BUILD_DIR]     (WORKERS=1 THREADS=2 GENERATIONS=10
#                                                    PROJECTS=1)
#   SERVER_FLAGS=--whole-generations ...             (each generation queued once made whole)
set -euo pipefail
B=$(cd "${1:-build}" && pwd)
WORKERS=${WORKERS:-1}
THREADS=${THREADS:-2}
GENERATIONS=${GENERATIONS:-10}
PROJECTS=${PROJECTS:-1}
PORT=${PORT:-50471}
METRICS=${METRICS:-9471}
D=$(mktemp -d /tmp/ero_worker_efficiency.XXXXXX)
# (Waited for, so that a run right after this one finds the port free again.)
trap 'kill $(jobs -p) 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$D"' EXIT
for p in $(seq "$PROJECTS"); do
  cat > "$D/spec$p.txtpb" <<SPEC
name: "worker_efficiency_$p"
seed: $p
population_size: 300
generations: $GENERATIONS
initial_population: RANDOM
evaluation { seconds: 20 environments { name: "water" } }
SPEC
done
"$B/server/ero-server" --listen 127.0.0.1:$PORT --data-dir "$D/data" ${SERVER_FLAGS:-} \
    --metrics 127.0.0.1:$METRICS --log-level warn &
sleep 1
for w in $(seq "$WORKERS"); do
  "$B/worker/ero-worker" --server 127.0.0.1:$PORT --threads "$THREADS" --name "w$w" \
      --log-level warn &
done
sleep 1
start=$(date +%s.%N)
for p in $(seq "$PROJECTS"); do
  "$B/client/ero" submit "$D/spec$p.txtpb" --server 127.0.0.1:$PORT > /dev/null
done
for p in $(seq "$PROJECTS"); do "$B/client/ero" --server 127.0.0.1:$PORT watch "$p" > /dev/null; done
end=$(date +%s.%N)
# (Python where there is no curl: the device machine's image.)
{ curl -s 127.0.0.1:$METRICS/metrics 2>/dev/null ||
  python3 -c 'import sys, urllib.request; print(urllib.request.urlopen(sys.argv[1]).read().decode())' \
      http://127.0.0.1:$METRICS/metrics; } |
  awk -v cores=$((WORKERS * THREADS)) -v projects="$PROJECTS" -v start="$start" -v end="$end" '
    BEGIN { wall = end - start }
    /^ero_project_task_seconds_total/ { busy += $2 }
    /^ero_tasks_leased_total/ { leased = $2 }
    /^ero_lease_calls_total/ { leases = $2 }
    /^ero_submit_calls_total/ { submits = $2 }
    END { printf "%d worker threads, %d project(s): %.2f s of evaluation in %.2f s: " \
                 "efficiency %.1f %%; %d tasks, %.2f lease and %.2f submit calls per task\n",
                 cores, projects, busy, wall, 100 * busy / (cores * wall), leased, leases / leased,
                 submits / leased }'
