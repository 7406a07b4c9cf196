#!/usr/bin/env bash
# Deterministic per-step instruction counts of Controller::step on this host (x86-64),
# with callgrind: every 50th step of the default mission, then adversarial cases.
# Usage: .ci/host-stepcost.sh [ppc|pd ...]   (default: both). Needs valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p sim-host --example stepcost
bin="$PWD/target/release/examples/stepcost"
for law in "${@:-ppc pd}"; do
  for l in $law; do
    dir=$(mktemp -d)
    (cd "$dir" && valgrind --tool=callgrind --collect-atstart=no \
        --toggle-collect='stepcost::measured_step' --dump-after='stepcost::measured_step' \
        --dump-instr=no --callgrind-out-file=cg.out "$bin" "$l" > labels.txt 2> valgrind.log)
    echo "== $l: instructions per Controller::step (x86-64, callgrind Ir)"
    # labels.txt: "<dump number> <category...>"; cg.out.<n>: "summary: <Ir>".
    while read -r n label; do
      ir=$(grep -m1 '^summary:' "$dir/cg.out.$n" | awk '{print $2}')
      case "$label" in mission*) label=mission ;; flight*) label=flight ;; esac
      printf '%s\t%s\n' "$label" "$ir"
    done < "$dir/labels.txt" | sort -t$'\t' -k1,1 -k2,2n | awk -F'\t' '
      function flush() { if (n) printf "%-28s %6d %8d %8d %8d\n", cat, n, v[1], v[int((n+1)/2)], v[n] }
      BEGIN { printf "%-28s %6s %8s %8s %8s\n", "category", "calls", "min", "median", "max" }
      $1 != cat { flush(); cat = $1; n = 0 }
      { v[++n] = $2 }
      END { flush() }'
    rm -rf "$dir"
  done
done
