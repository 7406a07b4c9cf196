#!/usr/bin/env bash
# Processor in the loop: the firmware (f64 build) on QEMU's Cortex-M4F, closed over its
# emulated UART with the host plant, lockstep, for the first SECONDS (default 2) of the
# default mission (full state, SensorFrame) and of the flight sensor suite's
# (`flight-nominal.toml`: FlightFrame in, the navigation's estimate back, protocol
# version 4); each then on the host, and the traces compared: the default mission against
# the controller in process, the flight against the node in process on the same f32 wire
# (`--link loopback --inject wire=f32`: the wire rounds the encoders to f32, which moves
# the start transient's torques by tens of N m, so only that reference isolates the
# firmware's arithmetic).
# Usage: .ci/pil.sh [SECONDS]. Assumes .ci/setup-embedded.sh has run.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-2}
out=target/pil
# Lockstep on an emulator: virtual time runs at QEMU's instruction rate while the host
# computes, so the flight default watchdog (5 ms) is widened to 1 s for this build.
(cd firmware && RUSTC_BOOTSTRAP=1 FIRMWARE_WATCHDOG_US=1000000 CARGO_TARGET_DIR=target/pil \
  /usr/bin/cargo build --release --quiet --bin firmware)
elf=firmware/target/pil/thumbv7em-none-eabihf/release/firmware
cargo build -q -p sim-host --bin sim-host
sim=target/debug/sim-host

# pil NAME REFERENCE [RUN OPTIONS...]: the firmware and the REFERENCE link ("" = in
# process) on the same run.
pil() {
  local name=$1 reference=$2
  shift 2
  local dir="$out/$name"
  mkdir -p "$dir/pil" "$dir/inproc"
  "$sim" run --quiet --duration "$secs" --out "$dir/pil" --link "qemu:$elf" \
    --record-link "$dir/link.cap" "$@" | grep -v '^stage' | tee "$dir/pil.txt"
  # shellcheck disable=SC2086 # the reference's options are words
  "$sim" run --quiet --duration "$secs" --out "$dir/inproc" $reference "$@" > /dev/null
  grep -q "0 answers flagged WATCHDOG" "$dir/pil.txt" || { echo "PIL $name: the watchdog tripped"; exit 1; }
  paste -d, "$dir/inproc/trace.csv" "$dir/pil/trace.csv" | awk -F, -v name="$name" '
    NR == 1 { n = NF / 2; for (i = 1; i <= n; i++) col[$i] = i; next }
    {
      for (c = 0; c < 4; c++) { i = col["X" (c + 1)]; d = $i - $(i + n); if (d < 0) d = -d; if (d > dx) dx = d }
      for (c = 0; c < 7; c++) { i = col["tau" c]; d = $i - $(i + n); if (d < 0) d = -d; if (d > dt) dt = d }
      rows++
    }
    END {
      printf "PIL %s vs in-process over %d steps: max |dX| %.3e, max |dtau| %.3e N m\n", name, rows, dx, dt
      if (rows < 1000 || dx >= 1e-6 || dt >= 0.5) { print "PIL: disagreement beyond the documented bound"; exit 1 }
    }'
}

pil default ""
pil flight "--link loopback --inject wire=f32" --scenario sim-host/scenarios/flight-nominal.toml
# The navigation's estimate came back over the UART (one frame per telemetry frame).
grep -Eq "[1-9][0-9]* navigation estimates \(0 missing\)" "$out/flight/pil.txt" \
  || { echo "PIL flight: no navigation estimate on the wire"; exit 1; }
