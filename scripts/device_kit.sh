#!/bin/bash
# Packs what bench/many_core.sh needs into KIT_DIR (default .devkit, ignored by git), for a
# machine that has none of ERO's packages and no network: the built ero-server, ero-worker, ero,
# dispatch_bench and generation_bench, stripped, and every shared library they load but glibc's
# own (which the other machine must have, of the version printed here or newer). Then, on the
# device machine (docs/performance.md, "Not measured yet"):
#
#   scripts/device_kit.sh [BUILD_DIR] [KIT_DIR]     here, after ./scripts/build.sh
#   bench/many_core.sh .devkit                      there, with .devkit carried
set -euo pipefail
B=$(cd "${1:-build}" && pwd)
KIT=${2:-.devkit}
# (Only a kit of its own is replaced: a folder without its GLIBC file is not removed.)
if [ -e "$KIT" ] && [ ! -f "$KIT/GLIBC" ]; then
  echo "device_kit: $KIT exists and is not a kit: name another folder" >&2
  exit 1
fi
rm -rf "$KIT"
mkdir -p "$KIT/lib" "$KIT/server" "$KIT/worker" "$KIT/client" "$KIT/bench"
binaries=(server/ero-server worker/ero-worker client/ero bench/dispatch_bench
          bench/generation_bench)
for b in "${binaries[@]}"; do
  [ -x "$B/$b" ] || { echo "device_kit: $B/$b is not built (./scripts/build.sh)" >&2; exit 1; }
  strip --strip-unneeded -o "$KIT/$b" "$B/$b"
done
# glibc's libraries stay behind: the loader and libc must come as a pair from the other machine.
glibc='^(ld-linux.*|libc|libm|libpthread|libdl|librt|libresolv|libutil|libanl)\.so'
for b in "${binaries[@]}"; do
  if ldd "$B/$b" | grep "not found" >&2; then
    echo "device_kit: $B/$b needs a library this machine does not have" >&2
    exit 1
  fi
done
for b in "${binaries[@]}"; do
  ldd "$B/$b" | awk '/=> \//{ print $3 }'
done | sort -u | while read -r lib; do
  name=$(basename "$lib")
  if [[ ! $name =~ $glibc ]]; then cp -L "$lib" "$KIT/lib/$name"; fi
done
files=("$KIT"/lib/*)
for b in "${binaries[@]}"; do files+=("$KIT/$b"); done
glibc_needed=$(objdump -T "${files[@]}" | grep -o 'GLIBC_[0-9][0-9.]*' | sort -V -u | tail -1)
echo "$glibc_needed" > "$KIT/GLIBC"
echo "device_kit: $(du -sh "$KIT" | cut -f1) in $KIT ($(ls "$KIT/lib" | wc -l) libraries);" \
     "the other machine needs ${glibc_needed/_/ } or newer"
