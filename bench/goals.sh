#!/bin/bash
# The figures of issue 16's summary table (docs/performance.md, "Where the six goals stand"):
# each goal's command from its section, one after another, 1.5 minutes on 2 cores; the
# generations efficiency_bench models go on to pool_bench as projects on one pool. Goal 5's
# soak (10 minutes) and goal 2 with real workers have commands of their own there.
#
#   bench/goals.sh [BUILD_DIR]      (build; the benchmarks: cmake --build build --target
#                                   wire_bench dispatch_bench efficiency_bench pool_bench
#                                   generation_bench)
#
# Inputs, from results folders (which git ignores): SHORT, the final population of
# `ero run examples/swimming_short.txtpb` (results/swimming_short/final_population.json), and
# FULL, the folder of docs/results.md's 150-generation chapter-4 runs (results/full, with
# ch4_swimming_{fitness,novelty}/seed_{4,5}/final_population.json). A goal whose input is
# missing is named and passed over.
set -uo pipefail
BUILD=${1:-build}
B=$BUILD/bench
SHORT=${SHORT:-results/swimming_short/final_population.json}
FULL=${FULL:-results/full}
for b in wire_bench dispatch_bench efficiency_bench pool_bench generation_bench; do
  [ -x "$B/$b" ] || { echo "goals: $B/$b is missing (cmake --build $BUILD --target $b)" >&2; exit 1; }
done
GEN=$(mktemp -d /tmp/ero_goals.XXXXXX)
trap 'rm -rf "$GEN"' EXIT
echo "== $(nproc) cores:$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
echo "== goal 6: wire_bench --from $SHORT"
if [ -f "$SHORT" ]; then "$B/wire_bench" --from "$SHORT" | tail -n 30
else echo "(no $SHORT: run ero run examples/swimming_short.txtpb --out results/swimming_short)"; fi
echo "== goal 1: dispatch_bench --workers 1000 --seconds 4 --batch B, B = 1, 8, 32"
lines=2  # (the header once)
for b in 1 8 32; do
  "$B/dispatch_bench" --workers 1000 --seconds 4 --batch $b | tail -n $lines
  lines=1
done
echo "== goal 2: efficiency_bench on four final populations, round trips of 1 and 0.2 ms"
# shellcheck disable=SC2086  # (the words of $c are meant to be split)
for L in 1 0.2; do for c in "fitness 4" "fitness 5" "novelty 4" "novelty 5"; do
  set -- $c
  P=$FULL/ch4_swimming_$1/seed_$2/final_population.json
  echo "-- $1 seed $2, --latency-ms $L"
  if [ -f "$P" ]; then
    "$B/efficiency_bench" --from "$P" --spec "examples/thesis/ch4_swimming_$1.txtpb" \
        --workers 2,20,100,260 --latency-ms $L --save-generation "$GEN/$1_$2.txt" | tail -n 5
  else echo "(no $P)"; fi
done; done
echo "== goals 2 and 3: pool_bench, those generations as projects on one pool"
SAVED=""
for f in fitness_4 fitness_5 novelty_4 novelty_5; do
  [ -f "$GEN/$f.txt" ] && SAVED="$SAVED${SAVED:+,}$GEN/$f.txt"
done
if [ -n "$SAVED" ]; then
  for L in 1 0.2; do
    "$B/pool_bench" --generation "$SAVED" --projects 1,2,4,8 \
        --workers 20,100,260 --latency-ms $L | tail -n 14
  done
else echo "(no generations: the populations above are missing)"; fi
echo "== goal 4: generation_bench"
"$B/generation_bench" --population 300 --grow 9:11 --generations 20 | tail -n 4
P=$FULL/ch4_swimming_fitness/seed_5/final_population.json
if [ -f "$P" ]; then "$B/generation_bench" --from "$P" --generations 20 | tail -n 4
else echo "(no $P)"; fi
"$B/generation_bench" --population 10000 --grow 9:11 --generations 5 | tail -n 4
