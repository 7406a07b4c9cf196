#!/usr/bin/env bash
# MISRA C:2012 check of the C header (docs/C-API.md, "MISRA C:2012"): cppcheck's MISRA
# addon (Debian's cppcheck) on a translation unit that includes
# controller-ffi/include/dsr_controller.h, compiled as C99. Passes when every finding
# located in the header is a rule listed as a deviation below (and in the docs); any
# other rule fails the check, naming the line. The cFS / F Prime examples are shown for
# information only (framework stubs, not the product). Assumes setup-c-api.sh has run.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/misra
mkdir -p "$out"
# Deviations (docs/C-API.md): 2.5 (advisory) "a macro declaration is unused": a library
# interface declares its codes and bits for every caller; no one translation unit uses all.
deviations="2.5"
header=controller-ffi/include/dsr_controller.h
printf '#include "dsr_controller.h"\n' >"$out/tu.c"
cppcheck --version
# The addon's dump files go to a build folder under target/, never beside the sources.
mkdir -p "$out/header-build" "$out/examples"
cppcheck --quiet --addon=misra --std=c99 --enable=style --inline-suppr \
  --cppcheck-build-dir="$out/header-build" -I controller-ffi/include "$out/tu.c" >"$out/header.log" 2>&1 || true
# Findings: "FILE:LINE:COL: style: misra violation ... [misra-c2012-R.N]"
grep -E '\[misra-c2012-[0-9]+\.[0-9]+\]' "$out/header.log" >"$out/findings.txt" || true
total=$(wc -l <"$out/findings.txt")
[ "$total" -gt 0 ] || grep -q "misra" "$out/header.log" || {
  # No finding at all is possible, but the addon must have run: its 2.5 findings on an
  # include-only unit are the evidence. Zero lines and no addon output = it did not run.
  echo "misra: the addon produced no output (not installed?)" >&2
  cat "$out/header.log" >&2
  exit 2
}
status=0
while IFS= read -r line; do
  rule=$(grep -oE 'misra-c2012-[0-9]+\.[0-9]+' <<<"$line" | sed 's/misra-c2012-//')
  file=${line%%:*}
  case " $deviations " in
    *" $rule "*) ;;
    *) echo "MISRA C:2012 rule $rule, not a listed deviation: $line"; status=1 ;;
  esac
  [[ $file == *"$header" ]] || { echo "finding outside the header: $line"; status=1; }
done <"$out/findings.txt"
echo "header: $total findings, by rule:"
grep -oE 'misra-c2012-[0-9]+\.[0-9]+' "$out/findings.txt" | sort | uniq -c || true
echo "examples (information only, not the product):"
cppcheck --quiet --addon=misra --std=c99 --enable=style -I controller-ffi/include \
  --cppcheck-build-dir="$out/examples" controller-ffi/examples/cfs/dsr_app.c 2>&1 |
  grep -oE 'misra-c2012-[0-9]+\.[0-9]+' | sort | uniq -c | sort -rn | head -12 || true
echo "misra: status $status (deviations: $deviations)"
exit $status
