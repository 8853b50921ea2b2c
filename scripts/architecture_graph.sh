#!/usr/bin/env bash
# Regenerates docs/images/targets.svg, the picture in docs/architecture.md: ERO's libraries and
# executables and what links what, from CMake's own graph of the build (cmake --graphviz),
# without the tests, the benchmarks and the outside libraries. Needs graphviz's `dot`
# (apt-get install graphviz). Usage: scripts/architecture_graph.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
[ -f "$build/CMakeCache.txt" ] || { echo "$build: not a configured build folder (run scripts/build.sh)" >&2; exit 2; }
command -v dot >/dev/null || { echo "dot not found: apt-get install graphviz" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cat > "$build/CMakeGraphVizOptions.cmake" <<'OPTIONS'
set(GRAPHVIZ_GRAPH_NAME "ero")
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_INTERFACE_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
set(GRAPHVIZ_IGNORE_TARGETS "ero_tests;ero_warnings;ero_allocator;ero_lease_model;calibrate;.*_bench;.*_fuzz")
OPTIONS
cmake --graphviz="$out/targets.dot" "$build" > /dev/null
# Top (executables) to bottom (proto), links implied by others left out (tred).
sed -i 's/^digraph "ero" {/digraph "ero" {\n  node [fontname="Helvetica", fontsize=11];/' "$out/targets.dot"
# (CMake's legend left out.)
awk '/subgraph clusterLegend/ {skip = 1} skip && /^}/ {skip = 0; next} !skip' "$out/targets.dot" \
  > "$out/plain.dot"
tred "$out/plain.dot" > "$out/reduced.dot"
dot -Tsvg "$out/reduced.dot" -o "$root/docs/images/targets.svg"
echo "docs/images/targets.svg: $(grep -c '<g id="node' "$root/docs/images/targets.svg") targets"
