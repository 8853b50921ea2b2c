#!/bin/bash
# scripts/device_kit.sh packs binaries that need nothing of the machine they go to but glibc:
# every library each loads resolves inside the kit, none is missing, and each starts with the
# kit's libraries (--version, or generation_bench's one generation at 20).
#
#   device_kit_test.sh BUILD_DIR
set -euo pipefail
B=$(cd "$1" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
KIT=$T/kit
"$(dirname "$0")/../scripts/device_kit.sh" "$B" "$KIT" > "$T/log"
export LD_LIBRARY_PATH=$KIT/lib
glibc='/(ld-linux[^/]*|lib(c|m|pthread|dl|rt|resolv|util|anl))\.so[^/]*$'
status=0
for b in server/ero-server worker/ero-worker client/ero bench/dispatch_bench bench/generation_bench; do
  [ -x "$KIT/$b" ] || { echo "FAIL: $b is not in the kit"; status=1; continue; }
  ldd "$KIT/$b" > "$T/ldd"
  if grep -q "not found" "$T/ldd"; then
    echo "FAIL: $b: $(grep "not found" "$T/ldd")"
    status=1
  fi
  outside=$(awk '/=> \//{ print $3 }' "$T/ldd" | grep -v "^$KIT/lib/" | grep -vE "$glibc" || true)
  if [ -n "$outside" ]; then
    echo "FAIL: $b loads from outside the kit:" $outside
    status=1
  fi
done
for b in server/ero-server worker/ero-worker client/ero; do
  "$KIT/$b" --version > /dev/null || { echo "FAIL: the kit's $b does not start"; status=1; }
done
"$KIT/bench/generation_bench" --population 20 --generations 1 > /dev/null ||
  { echo "FAIL: the kit's generation_bench does not run"; status=1; }
grep -q "GLIBC_2" "$KIT/GLIBC" || { echo "FAIL: the kit does not say which glibc it needs"; status=1; }
[ $status -eq 0 ] && echo "the kit: $(tail -n 1 "$T/log")"
exit $status
