#!/usr/bin/env bash
# The README's sample outputs, regenerated from real runs of the commands it shows, so that they
# cannot drift: each block between "<!-- sample NAME -->" and "<!-- /sample -->" is replaced.
#   scripts/readme_samples.sh          every sample; run.sh's is run.sh's own run (about 9
#                                      minutes on 2 cores)
#   scripts/readme_samples.sh quick    the quick look only (seconds)
# ReadmeTest reruns the quick look in every test run and compares it with the README (all but
# the evals/s timings), and checks run.sh's sample against itself and its spec.
set -euo pipefail
cd "$(dirname "$0")/.."
ero=build/client/ero
which=${1:-all}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# replace NAME FILE: the README's block NAME becomes FILE's lines, in a ``` block.
replace() {
  awk -v name="$1" -v file="$2" '
    $0 == "<!-- sample " name " -->" {
      print; print "```"
      while ((getline line < file) > 0) print line
      print "```"; skip = 1; next
    }
    skip && $0 == "<!-- /sample -->" { skip = 0 }
    !skip { print }' README.md > "$tmp/README.md"
  cat "$tmp/README.md" > README.md
}

"$ero" run examples/quick_look.txtpb --threads 2 --out results/quick_look --overwrite > "$tmp/quick"
replace quick "$tmp/quick"

if [ "$which" = all ]; then
  # run.sh's two commands (without its set-up and build), condensed: the first two generations,
  # the last two, and the re-evaluation's genome, fitness and recorded lines.
  "$ero" run examples/swimming_short.txtpb --out results/swimming_short --overwrite > "$tmp/run"
  last=$(ls results/swimming_short/best | tail -n 1)
  "$ero" simulate "results/swimming_short/best/$last" --project results/swimming_short > "$tmp/sim"
  {
    grep -v '^gen ' "$tmp/run" | head -n 1
    grep '^gen ' "$tmp/run" | head -n 2
    echo "..."
    grep '^gen ' "$tmp/run" | tail -n 2
    grep '^results in' "$tmp/run"
    echo
    grep '^genome' "$tmp/sim"
    echo "..."
    grep -E '^(fitness|recorded)' "$tmp/sim"
  } > "$tmp/run.sh"
  replace run.sh "$tmp/run.sh"
fi
echo "README.md samples regenerated ($which)"
