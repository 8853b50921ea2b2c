#!/usr/bin/env bash
# libFuzzer on what strangers send ERO: project specs, genome files and packed genomes in tasks
# (docs/reliability.md).
# Builds build-fuzz/ with clang, AddressSanitizer and UBSan, then runs each target for SECONDS
# (default 60) from the example specs and creatures. Crashes are written to build-fuzz/crashes/.
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
./scripts/setup.sh
for p in clang libclang-rt-dev; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    sudo_cmd=(); [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends clang libclang-rt-dev
    break
  fi
done
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DERO_FUZZ=ON -DERO_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target spec_fuzz genome_fuzz packed_fuzz
mkdir -p build-fuzz/crashes
declare -A seeds=([spec_fuzz]=examples/thesis [genome_fuzz]=examples/creatures
               [packed_fuzz]=examples/creatures)
for target in spec_fuzz genome_fuzz packed_fuzz; do
  corpus="build-fuzz/corpus/$target"
  mkdir -p "$corpus"
  echo "fuzz: $target for ${seconds}s" >&2
  "build-fuzz/tests/fuzz/$target" -max_total_time="$seconds" -print_final_stats=1 \
    -artifact_prefix=build-fuzz/crashes/ "$corpus" "${seeds[$target]}"
done
