#!/usr/bin/env bash
# Processor in the loop: the firmware (f64 build) on QEMU's Cortex-M4F, closed over its
# emulated UART with the host plant, lockstep, for the first SECONDS of the default
# mission (default 2); then the same in process, and the two traces compared.
# Usage: .ci/pil.sh [SECONDS]. Assumes .ci/setup-embedded.sh has run.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-2}
out=target/pil
mkdir -p "$out/pil" "$out/inproc"
# Lockstep on an emulator: virtual time runs at QEMU's instruction rate while the host
# computes, so the flight default watchdog (5 ms) is widened to 1 s for this build.
(cd firmware && RUSTC_BOOTSTRAP=1 FIRMWARE_WATCHDOG_US=1000000 CARGO_TARGET_DIR=target/pil \
  /usr/bin/cargo build --release --quiet --bin firmware)
elf=firmware/target/pil/thumbv7em-none-eabihf/release/firmware
cargo build -q -p sim-host --bin sim-host
sim=target/debug/sim-host
"$sim" run --quiet --duration "$secs" --out "$out/pil" --link "qemu:$elf" --record-link "$out/link.cap" \
  | grep -v '^stage' | tee "$out/pil.txt"
"$sim" run --quiet --duration "$secs" --out "$out/inproc" > /dev/null
grep -q "0 answers flagged WATCHDOG" "$out/pil.txt" || { echo "PIL: the watchdog tripped"; exit 1; }
# Agreement with the in-process run, within the f32 wire's quantization (docs/PERFORMANCE.md):
# task vector |dX| < 1e-6 (m, rad) and torques |dtau| < 0.5 N m at every step.
paste -d, "$out/inproc/trace.csv" "$out/pil/trace.csv" | awk -F, '
  NR == 1 { n = NF / 2; for (i = 1; i <= n; i++) col[$i] = i; next }
  {
    for (c = 0; c < 4; c++) { i = col["X" (c + 1)]; d = $i - $(i + n); if (d < 0) d = -d; if (d > dx) dx = d }
    for (c = 0; c < 7; c++) { i = col["tau" c]; d = $i - $(i + n); if (d < 0) d = -d; if (d > dt) dt = d }
    rows++
  }
  END {
    printf "PIL vs in-process over %d steps: max |dX| %.3e, max |dtau| %.3e N m\n", rows, dx, dt
    if (rows < 1000 || dx >= 1e-6 || dt >= 0.5) { print "PIL: disagreement beyond the documented bound"; exit 1 }
  }'
