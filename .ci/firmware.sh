#!/usr/bin/env bash
# Firmware CI (issue 5): builds the Cortex-M4F firmware (f64 and f32), runs the no-panic
# link proof and its self-test, runs the step-cost harness under QEMU and prints the
# figures. Assumes .ci/setup-embedded.sh has run (Debian rustc-web, rust-web-src, lld,
# qemu-system-arm). Installs `defmt-print` (host decoder of the defmt log) if missing.
#
# No-panic proof: `--features no-panic-proof` makes the panic handler call an undefined
# symbol, so the flight binary links only if no panic path survives optimization. A failed
# proof fails CI and lists every remaining path, attributed to project source
# (tools/panic_sites.py). The self-test checks that a deliberate panic path is caught.
set -euo pipefail
cd "$(dirname "$0")/../firmware"
export RUSTC_BOOTSTRAP=1
CARGO=/usr/bin/cargo
OUT=target/ci
mkdir -p "$OUT"
SECONDS=0
status=0

if ! command -v defmt-print >/dev/null; then
  echo "firmware: installing defmt-print (once per machine)"
  cargo install defmt-print --locked --version 1.2.0 --quiet
fi
size_tool=$(command -v llvm-size || command -v llvm-size-22 || command -v llvm-size-19 || echo size)

build() { # build LABEL FEATURES [cargo args...]
  local label=$1 features=$2
  shift 2
  $CARGO build --release --quiet ${features:+--features "$features"} "$@"
}

# --- 1. Builds ------------------------------------------------------------------------
for scalar in f64 f32; do
  features=""
  [ "$scalar" = f32 ] && features=f32
  echo "== build ($scalar)"
  build "$scalar" "$features"
  for bin in firmware stepcost; do
    cp "target/thumbv7em-none-eabihf/release/$bin" "$OUT/$bin-$scalar.elf"
  done
done
echo "== memory (bytes; text = flash incl. read-only data; data+bss = static RAM; stack separate)"
"$size_tool" -A "$OUT/firmware-f64.elf" | awk 'NR==1 || /^\.(vector_table|text|rodata|data|bss|uninit)/'
"$size_tool" "$OUT"/firmware-*.elf "$OUT"/stepcost-*.elf

# --- 2. No-panic link proof on the flight binary ----------------------------------------
proof_sites() { # proof_sites FEATURES: links the proof build with undefined symbols as warnings
  local features=$1
  $CARGO rustc --release --quiet --bin firmware --features "$features" -- \
    -C link-arg=--warn-unresolved-symbols 2>/dev/null
  python3 tools/panic_sites.py target/thumbv7em-none-eabihf/release/firmware "${@:2}"
}
for scalar in f64 f32; do
  features=no-panic-proof
  [ "$scalar" = f32 ] && features=f32,no-panic-proof
  echo "== no-panic proof ($scalar): link with an undefined panic handler"
  if build proof "$features" --bin firmware 2>"$OUT/proof-$scalar.log"; then
    echo "PROVEN ($scalar): the flight binary links: no reachable panic path"
  else
    grep -m1 -o "undefined symbol: firmware_panic_is_unreachable" "$OUT/proof-$scalar.log" ||
      { cat "$OUT/proof-$scalar.log"; echo "FAIL: proof build broke for another reason"; exit 1; }
    echo "NOT PROVEN ($scalar): panic paths remain; each, attributed to project source:"
    proof_sites "$features" | sort | uniq -c || true
    status=1
  fi
done

# The harness binary (Controller::step over every category, the closure solver, logger,
# clock, stack painting) has no panic path left: its proof must link, strictly.
for scalar in f64 f32; do
  features=no-panic-proof
  [ "$scalar" = f32 ] && features=f32,no-panic-proof
  echo "== no-panic proof ($scalar), stepcost (controller step + harness): must link"
  if build proof "$features" --bin stepcost 2>"$OUT/proof-stepcost-$scalar.log"; then
    echo "PROVEN ($scalar): stepcost links: Controller::step has no reachable panic path"
  else
    grep "undefined symbol" "$OUT/proof-stepcost-$scalar.log" || cat "$OUT/proof-stepcost-$scalar.log"
    echo "FAIL: a panic path is reachable from Controller::step or the harness"
    status=1
  fi
done

# --- 3. The proof's self-test: a deliberate panic path must fail the link ---------------
echo "== proof self-test: prove-panic-detection must FAIL to link"
if build detect no-panic-proof,prove-panic-detection --bin firmware 2>"$OUT/detect.log"; then
  echo "FAIL: the build with a deliberate index-out-of-bounds panic linked"
  status=1
elif ! grep -q "undefined symbol: firmware_panic_is_unreachable" "$OUT/detect.log"; then
  cat "$OUT/detect.log"
  echo "FAIL: the detection build failed for another reason"
  status=1
elif sites=$(proof_sites no-panic-proof,prove-panic-detection) &&
  grep "^firmware/src/lib.rs .*panic_detection_canary" <<<"$sites"; then
  echo "OK: link refused, and the deliberate site above is among the reported ones"
else
  echo "$sites"
  echo "FAIL: the deliberate panic site was not reported"
  status=1
fi

# --- 4. Step cost and stack under QEMU (-icount shift=0) --------------------------------
for scalar in f64 f32; do
  echo "== step-cost harness ($scalar) under QEMU mps2-an386"
  if timeout 240 ./qemu-run.sh "$OUT/stepcost-$scalar.elf" >"$OUT/stepcost-$scalar.txt" 2>&1; then
    grep "STEPCOST" "$OUT/stepcost-$scalar.txt"
  else
    cat "$OUT/stepcost-$scalar.txt"
    echo "FAIL: the step-cost harness ($scalar) failed or timed out"
    status=1
  fi
done
echo "firmware CI: ${SECONDS}s, status $status"
exit $status
