#!/bin/bash
# The serial part of each generation boundary as a real server measures it, and the writing that
# the next generation's evaluation overlaps (the rows, the next generation's speciation, the
# checkpoint; docs/performance.md, goal 3): an
# ero-server with its data dir, one ero-worker with 2 threads, a project of 300 creatures with
# 2 s tests for 40 generations (short tests, so that the boundaries are a large part of the run).
#
#   bench/boundary_bench.sh [BUILD_DIR]        prints the server's counters and their means
#   SERVER_FLAGS=--whole-generations ...       (each generation queued once made whole)
set -euo pipefail
B=$(cd "${1:-build}" && pwd)
D=$(mktemp -d /tmp/ero_boundary_bench.XXXXXX)
PORT=${PORT:-50461}
METRICS=${METRICS:-9461}
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$D"' EXIT
cat > "$D/spec.txtpb" <<SPEC
name: "boundary_bench"
seed: 1
population_size: 300
generations: 40
initial_population: MINIMAL
evaluation { seconds: 2 fitness: DISTANCE environments { name: "water" } }
SPEC
"$B/server/ero-server" --listen 127.0.0.1:$PORT --data-dir "$D/data" ${SERVER_FLAGS:-} \
    --metrics 127.0.0.1:$METRICS --log-level warn &
sleep 1
"$B/worker/ero-worker" --server 127.0.0.1:$PORT --threads 2 --log-level warn &
"$B/client/ero" submit "$D/spec.txtpb" --server 127.0.0.1:$PORT > /dev/null
until "$B/client/ero" status 1 --server 127.0.0.1:$PORT 2>/dev/null | grep -qi finished; do
  sleep 1
done
curl -s 127.0.0.1:$METRICS/metrics | grep -E '^ero_(generation_boundar|checkpoint_write)' |
  awk '{ v[$1] = $2; print }
       END { n = v["ero_generation_boundaries_total"]
             b = 1000 * v["ero_generation_boundary_seconds_total"] / n
             w = 1000 * v["ero_checkpoint_write_seconds_total"] / n
             printf "per boundary: %.1f ms waited for, %.1f ms of rows, speciation and checkpoint overlapped " \
                    "(%.1f ms when it was waited for too)\n", b, w, b + w }'
