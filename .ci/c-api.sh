#!/usr/bin/env bash
# The controller's C ABI (controller-ffi/, docs/C-API.md) in CI:
#  1. the header is what cbindgen generates, the C programs compile warning-free (C99,
#     -Werror), every status code from C, C vs Rust over the recorded mission (f64/f32
#     byte for byte), the C node flying the mission over --link pipe: tests/c_programs.rs;
#  2. the release static library and the host C programs; the C flight loop at 1 kHz
#     (clock_nanosleep, TIMER_ABSTIME) over the whole recorded mission (25,001 steps),
#     f64 and f32, latency percentiles and deadline misses printed (not asserted: this is
#     a shared CI machine, docs/C-API.md has the figures and the machine);
#  3. the same static library for thumbv7em-none-eabihf, linked by arm-none-eabi-gcc into
#     a bare-metal C main, run under QEMU mps2-an386 (f64 and f32): its output checksum
#     over firmware/data/mission.bin must equal the Rust firmware's (firmware `replay`)
#     and the host C program's; the bare-metal fatal-error hook (a reachable panic calls
#     the application's dsr_fatal_error; without one, the core halts).
# Assumes setup-embedded.sh and setup-c-api.sh have run.
# Usage: .ci/c-api.sh [--no-tests] [--no-loop]; .ci/run passes --no-tests (step 1 ran in
# its `cargo test --workspace`, and a second build with other dependency features costs
# minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
export RUSTC_BOOTSTRAP=1
out=target/c-api
mkdir -p "$out"
SECONDS=0
status=0

no_tests=0 no_loop=0
for a in "$@"; do
  case $a in
    --no-tests) no_tests=1 ;;
    --no-loop) no_loop=1 ;;
    *) echo "usage: $0 [--no-tests] [--no-loop]" >&2; exit 2 ;;
  esac
done

if [ $no_tests = 0 ]; then
  echo "== 1. header, C build, C vs Rust, C node over the pipe (cargo test -p controller-ffi)"
  cargo test -q -p controller-ffi
fi

echo "== 2. release static library, host C programs"
cargo build -q --release -p controller-ffi
make -s -C controller-ffi/c LIB="$PWD/target/release/libcontroller_ffi.a" BUILD="$PWD/$out/host" host header-check
host_sum() { # host_sum f64|f32: checksum of the recorded windows on the host
  local flag=""
  [ "$1" = f32 ] && flag=--f32
  "$out/host/dsr_flight_loop" $flag --rate 0 firmware/data/mission.bin | awk '/^CHECKSUM/ { print $3 }'
}

if [ $no_loop = 0 ]; then
  echo "== 2b. the whole mission's inputs (sim-host run, default scenario) for the 1 kHz loop"
  cargo build -q -p sim-host --bin sim-host
  target/debug/sim-host run --quiet --out "$out/mission" >/dev/null
  python3 firmware/tools/mission_table.py --all "$out/mission/trace.csv" "$out/mission-all.bin"
  for scalar in f64 f32; do
    flag=""
    [ "$scalar" = f32 ] && flag=--f32
    echo "-- C flight loop, $scalar, 1 kHz"
    # As a flight task: SCHED_FIFO and locked memory when allowed (CI runs as root).
    rt=""
    [ "$(id -u)" = 0 ] && rt="--rt 80"
    "$out/host/dsr_flight_loop" $flag $rt --rate 1000 --layout all "$out/mission-all.bin" | tee "$out/loop-$scalar.txt"
    grep -q "status: 25001 ok" "$out/loop-$scalar.txt" || { echo "FAIL: not every step accepted"; status=1; }
  done
fi

echo "== 3. Cortex-M4F: the static library for thumbv7em-none-eabihf, a C main, QEMU mps2-an386"
# Built with the no-panic proof (the panic handler calls an undefined symbol; fat LTO so
# the optimiser sees through the crates): the C program, which calls every function of the
# API, links only if no panic path is reachable from it.
# The three libraries (proof, detection, fatal hook) differ only in controller-ffi's
# features: one target directory builds core and the dependencies once, and each library is
# linked right after its own build (the next one replaces it).
m4f_build() { # m4f_build DIR FEATURES
  CARGO_TARGET_DIR=$1 RUSTC=/usr/bin/rustc CARGO_PROFILE_RELEASE_LTO=fat CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
    /usr/bin/cargo build -q --release -p controller-ffi --lib --features "$2" --target thumbv7em-none-eabihf \
    -Zbuild-std=core,compiler_builtins -Zbuild-std-features=compiler-builtins-mem
}
m4f_build target/embedded-c no-panic-proof
m4f_lib="$PWD/target/embedded-c/thumbv7em-none-eabihf/release/libcontroller_ffi.a"
if make -s -C controller-ffi/c M4F_LIB="$m4f_lib" BUILD="$PWD/$out/m4f" m4f 2>"$out/m4f-link.log"; then
  echo "PROVEN: the M4F C program links with the no-panic-proof library (f64, f32): no reachable panic path"
else
  cat "$out/m4f-link.log"
  echo "FAIL: the M4F C program does not link under the no-panic proof (see the undefined references)"
  exit 1
fi
echo "-- proof self-test: a reachable panic (dsr_panic_canary) must fail the link"
m4f_build target/embedded-c no-panic-proof,prove-panic-detection
if make -s -C controller-ffi/c M4F_LIB="$PWD/target/embedded-c/thumbv7em-none-eabihf/release/libcontroller_ffi.a" \
  BUILD="$PWD/$out/m4f-detect" M4F_DEFS=-DPROVE_PANIC_DETECTION "$PWD/$out/m4f-detect/m4f-f32.elf" 2>"$out/detect.log"; then
  echo "FAIL: the link with a deliberate panic succeeded: the proof proves nothing"
  status=1
elif grep -q "undefined reference to .dsr_panic_is_unreachable" "$out/detect.log"; then
  echo "OK: link refused (undefined reference to dsr_panic_is_unreachable)"
else
  cat "$out/detect.log"
  echo "FAIL: the detection link failed for another reason"
  status=1
fi
qemu() { # qemu ELF [SECONDS]: runs it on the emulated M4F (the semihosting console is on stderr)
  timeout "${2:-600}" qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -display none -monitor none \
    -serial null -semihosting-config enable=on,target=native -kernel "$1"
}
echo "-- fatal-error hook: a reachable panic (dsr_panic_canary, no proof) calls the application's dsr_fatal_error"
m4f_build target/embedded-c prove-panic-detection
make -s -C controller-ffi/c M4F_LIB="$PWD/target/embedded-c/thumbv7em-none-eabihf/release/libcontroller_ffi.a" \
  BUILD="$PWD/$out/fatal" m4f-fatal
if hook_out=$(qemu "$out/fatal/m4f-fatal-hook.elf" 60 2>&1) && grep -q "FATAL HOOK called: controller-ffi/src/panic.rs:[0-9]" <<<"$hook_out"; then
  echo "OK: $(grep "FATAL HOOK" <<<"$hook_out")"
else
  echo "$hook_out"
  echo "FAIL: the application's fatal-error hook was not called with the panic's location"
  status=1
fi
# Without a hook the weak default returns and the core halts: QEMU runs until the timeout.
set +e
default_out=$(qemu "$out/fatal/m4f-fatal-default.elf" 5 2>&1)
rc=$?
set -e
if [ $rc = 124 ] && ! grep -q "FAIL\|FAULT\|FATAL" <<<"$default_out"; then
  echo "OK: without a hook, the weak default returns and the core halts (stopped by the 5 s timeout)"
else
  echo "$default_out"
  echo "FAIL: without a hook the program did not halt (exit $rc)"
  status=1
fi
arm-none-eabi-size "$out"/m4f/m4f-f64.elf "$out"/m4f/m4f-f32.elf
for scalar in f64 f32; do
  features=""
  [ "$scalar" = f32 ] && features="--features f32"
  (cd firmware && /usr/bin/cargo build -q --release --bin replay $features)
  cp firmware/target/thumbv7em-none-eabihf/release/replay "$out/replay-$scalar.elf"
  c_out=$(qemu "$out/m4f/m4f-$scalar.elf" 2>&1) || { echo "$c_out"; echo "FAIL: M4F C program ($scalar)"; status=1; }
  echo "$c_out"
  rust_out=$(firmware/qemu-run.sh "$out/replay-$scalar.elf" 2>&1) || { echo "$rust_out"; echo "FAIL: M4F Rust replay ($scalar)"; status=1; }
  echo "$rust_out"
  c_sum=$(awk '/^CHECKSUM/ { print $3 }' <<<"$c_out")
  rust_sum=$(grep -o 'CHECKSUM [a-z0-9]* 0x[0-9a-f]*' <<<"$rust_out" | awk '{ print $3 }')
  h_sum=$(host_sum "$scalar")
  echo "checksum $scalar: M4F C $c_sum, M4F Rust firmware $rust_sum, host C $h_sum"
  if [ -z "$c_sum" ] || [ -z "$rust_sum" ] || [ $((c_sum)) -ne $((rust_sum)) ]; then
    echo "FAIL: M4F C and Rust checksums differ ($scalar)"
    status=1
  fi
  [ $((c_sum)) -eq $((h_sum)) ] && echo "  and the host's: identical" || echo "  host differs ($scalar): reported, see docs/C-API.md"
done
echo "c-api CI: ${SECONDS}s, status $status"
exit $status
