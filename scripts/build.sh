#!/usr/bin/env bash
# Configures and builds ERO in ./build (Release), after installing what is missing; arguments go
# to CMake's configure step (docker/Dockerfile: -DERO_BUILD_TESTS=OFF -DERO_GIT_COMMIT=...).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build build -j"$jobs"
