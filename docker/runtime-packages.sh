#!/bin/bash
# The Debian packages that hold every shared library BINARY... loads (ldd, then dpkg -S), one
# per line, sorted: what a runtime image of those binaries must install. DeployTest holds
# docker/Dockerfile's lists to it.
#   docker/runtime-packages.sh build/server/ero-server
set -euo pipefail
libs=()
for binary in "$@"; do
  listed=$(ldd "$binary") || { echo "error: ldd $binary failed" >&2; exit 2; }
  while read -r lib; do libs+=("$lib"); done < <(
    echo "$listed" | awk '/=> \// {print $3} /^\t\/[^ ]* \(/ {print $1}')
done
# Debian 12 merged /lib into /usr/lib: a file is registered under one of its names; ask for all
# of them at once and keep, for each library, the package of the first name found.
names=()
for lib in "${libs[@]}"; do
  real=$(realpath "$lib")
  names+=("$lib" "$real" "/usr$lib" "${real#/usr}")
done
declare -A owner
while IFS= read -r line; do
  path=${line##*: }
  package=${line%%: /*}
  owner[$path]=${package%%:*}  # "libfoo1:amd64" -> "libfoo1"
done < <(dpkg -S "${names[@]}" 2>/dev/null || true)
for lib in "${libs[@]}"; do
  real=$(realpath "$lib")
  found=
  for path in "$lib" "$real" "/usr$lib" "${real#/usr}"; do
    found=${owner[$path]:-}
    [ -n "$found" ] && break
  done
  [ -n "$found" ] || { echo "error: no package holds $lib" >&2; exit 2; }
  echo "$found"
done | sort -u
