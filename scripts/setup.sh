#!/usr/bin/env bash
# Installs the Debian packages ERO builds with, and nothing when all of them are there; with
# --test also what the tests need beyond the build (Chromium, Slurm, YAML tools).
# Idempotent: safe to run before every build. Needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libode-dev libeigen3-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev libcli11-dev libsqlite3-dev openssl
  libgtest-dev libgmock-dev
  libjs-three libjs-chart.js libcpp-httplib-dev libssl-dev prometheus-cpp-dev libjemalloc-dev
)
if [ "${1:-}" = "--test" ]; then
  # Chromium for the browser tests; a one-node Slurm cluster (SlurmTest); Python's YAML and
  # docker-compose to check the Kubernetes manifests and the compose file (DeployTest).
  packages+=(chromium slurm-wlm munge python3 python3-yaml docker-compose)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
