#!/bin/bash
# The README's instruction counts per simulation step (sim_bench under callgrind, which does not
# depend on the machine's load), as a Markdown table:
#   scripts/step_instructions.sh [BOXES...]   (default 1 10 40; about a minute for each row)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=5000
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
count() {  # boxes variant: instructions per step
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" build/bench/sim_bench --run "$1" "$2" $steps \
      > /dev/null 2> "$out/log"
  local total; total=$(grep -o "Collected : [0-9]*" "$out/log" | grep -o "[0-9]*$")
  echo $(( total / steps ))
}
echo "| boxes | bare | passive | swimming | passive / bare |"
echo "|---|---|---|---|---|"
[ $# -gt 0 ] || set -- 1 10 40
for boxes in "$@"; do
  bare=$(count $boxes bare); passive=$(count $boxes passive); swimming=$(count $boxes swimming)
  python3 -c "
import sys; b, p, s = (int(x) for x in sys.argv[2:])
f = lambda n: format(n, ',').replace(',', ' ')
print('| %s | %s | %s | %s | %.3f |' % (sys.argv[1], f(b), f(p), f(s), p / b))" $boxes $bare $passive $swimming
done
