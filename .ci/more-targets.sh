#!/usr/bin/env bash
# The C library (controller-ffi) for the other flight processors, each with the
# link-time no-panic proof (docs/C-API.md, "Targets"):
#   LEON3 (SPARC V8) sparc-unknown-none-elf          -C target-cpu=leon3
#   Cortex-R5F       armv7r-none-eabihf              -C target-cpu=cortex-r5 (VFPv3-D16)
#   AArch64          aarch64-unknown-none            (A53/A72 class, Armv8-A, NEON)
#   RISC-V           riscv32imafc-unknown-none-elf   (RV32IMAFC, single-precision FPU)
# Built with Debian's rustc-web and -Zbuild-std (../shared/docs/embedded-toolchain.md),
# feature no-panic-proof and fat LTO as on the M4F (.ci/c-api.sh). The proof: the library
# linked with --gc-sections and every function of the C API a GC root, so the
# kept code is everything the C API can reach; the panic handler calls the undefined
# dsr_panic_is_unreachable, so the link succeeds only if no panic path is reachable.
# The roots are the functions the header declares (--undefined, then each checked to be
# defined in the output).
# Linker: ld.lld (ARM, AArch64, RISC-V); GNU ld -m elf32_sparc for SPARC (lld has no
# 32-bit SPARC). Self-test on one target per linker (SPARC, AArch64): with
# prove-panic-detection (a reachable out-of-bounds index) the link must fail on
# dsr_panic_is_unreachable. Prints each library's reachable code size.
# Then the LEON3, AArch64 and RISC-V libraries fly the recorded mission windows under QEMU
# (see below). Usage: .ci/more-targets.sh [TRIPLE...]   (default: the four). Assumes
# setup-embedded.sh and setup-c-api.sh have run.
set -euo pipefail
cd "$(dirname "$0")/.."
export RUSTC_BOOTSTRAP=1
out=target/more-targets
mkdir -p "$out"
SECONDS=0
status=0
targets=(sparc-unknown-none-elf armv7r-none-eabihf aarch64-unknown-none riscv32imafc-unknown-none-elf)
[ $# -gt 0 ] && targets=("$@")
if ! command -v sparc64-linux-gnu-ld >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq binutils-sparc64-linux-gnu
fi
lld=$(command -v ld.lld || command -v ld.lld-22)
size=$(command -v llvm-size || command -v llvm-size-22)
nm=$(command -v llvm-nm || command -v llvm-nm-22)

rustflags() { # LEON3: SPARC V8 (hardware multiply and divide; the target's default V7 needs
  # libgcc's .umul/.udiv millicode, which no C library is linked to provide).
  case $1 in
    armv7r-*) echo "-C target-cpu=cortex-r5" ;;
    sparc-*) echo "-C target-cpu=leon3" ;;
    *) echo "" ;;
  esac
}
build() { # build TARGET DIR FEATURES
  CARGO_TARGET_DIR=$2 RUSTC=/usr/bin/rustc RUSTFLAGS="$(rustflags "$1")" \
    CARGO_PROFILE_RELEASE_LTO=fat CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
    /usr/bin/cargo build -q --release -p controller-ffi --lib --features "$3" --target "$1" \
    -Zbuild-std=core,compiler_builtins -Zbuild-std-features=compiler-builtins-mem
}
# The C API: every function the header declares (dsr_fatal_error is the application's).
api=$(grep -oE '^[a-z_ ]*[a-z_0-9]+ \*?dsr_[a-z0-9_]+\(' controller-ffi/include/dsr_controller.h |
  grep -oE 'dsr_[a-z0-9_]+\($' | tr -d '(' | grep -vx dsr_fatal_error | sort -u)
n_api=$(wc -w <<<"$api")
[ "$n_api" -ge 20 ] || { echo "only $n_api functions found in the header" >&2; exit 2; }
link() { # link TARGET LIB ELF [EXTRA_ROOT]: the API's every function a root, unused sections dropped
  local roots=() s
  for s in $api ${4:-}; do roots+=("--undefined=$s"); done
  case $1 in
    sparc-*) sparc64-linux-gnu-ld -m elf32_sparc -static --gc-sections -e dsr_version "${roots[@]}" "$2" -o "$3" ;;
    *) "$lld" -static --gc-sections -e dsr_version "${roots[@]}" "$2" -o "$3" ;;
  esac || return 1
  # Every root must be defined in the output (a missing one would prove nothing about it).
  for s in $api ${4:-}; do
    "$nm" --defined-only "$3" | awk -v s="$s" '$3 == s { f = 1 } END { exit !f }' ||
      { echo "$3: $s not defined" >&2; return 1; }
  done
}

for t in "${targets[@]}"; do
  echo "== $t: build (no-panic-proof, fat LTO$( [ -n "$(rustflags "$t")" ] && echo ", $(rustflags "$t")"))"
  build "$t" target/cross no-panic-proof
  lib=target/cross/$t/release/libcontroller_ffi.a
  if link "$t" "$lib" "$out/$t.elf" 2>"$out/$t-link.log"; then
    echo "PROVEN ($t): the $n_api functions of the C API link with the undefined panic handler: no reachable panic path"
    "$size" "$out/$t.elf" | tail -1 | awk -v t="$t" '{ printf "  code reachable from the API (%s): text %d B, data %d B, bss %d B\n", t, $1, $2, $3 }'
  else
    cat "$out/$t-link.log"
    echo "FAIL ($t): the proof link failed (undefined references above)"
    status=1
  fi
done
# Runs where QEMU has a machine: the replay of the recorded mission windows (the M4F's C
# main, controller-ffi/c/m4f/main.c, with the board's start-up, controller-ffi/c/bare/)
# linked with the proof library above (so the program, too, has no reachable panic), on
# QEMU virt under -icount shift=0, its checksums compared with the host C program's
# (bit-identical results across processors), and its instructions per step counted.
# LEON3 runs on qemu-system-sparc leon3_generic (no instruction counter there); the
# Cortex-R5F is not run (docs/C-API.md).
host_sums=""
board_of() { case $1 in aarch64-*) echo aarch64-virt ;; riscv32*) echo riscv32-virt ;; sparc-*) echo leon3 ;; esac; }
for t in "${targets[@]}"; do
  board=$(board_of "$t")
  [ -n "$board" ] || continue
  if [ -z "$host_sums" ]; then
    cargo build -q --release -p controller-ffi
    make -s -C controller-ffi/c BUILD="$PWD/$out/host" "$PWD/$out/host/dsr_flight_loop"
    for scalar in f64 f32; do
      flag=""
      [ "$scalar" = f32 ] && flag=--f32
      host_sums+="$scalar=$("$out/host/dsr_flight_loop" $flag --rate 0 firmware/data/mission.bin | awk '/^CHECKSUM/ { print $3 }') "
    done
  fi
  echo "== $t: the mission replay on QEMU $board"
  if ! make -s -C controller-ffi/c bare BARE="$board" BARE_LIB="$PWD/target/cross/$t/release/libcontroller_ffi.a" \
    BUILD="$PWD/$out/bare" 2>"$out/$board-build.log"; then
    cat "$out/$board-build.log"
    echo "FAIL ($t): the replay does not build or link (under the no-panic proof)"
    status=1
    continue
  fi
  for scalar in f64 f32; do
    # Console and exit: semihosting (AArch64, RISC-V); LEON3 has none: APBUART on stdio and
    # the "EXIT n" line the program prints before its shutdown (QEMU then exits 0).
    semi=(-serial null -semihosting-config enable=on,target=native)
    case $board in
      aarch64-virt) run=(qemu-system-aarch64 -M virt -cpu cortex-a53 "${semi[@]}") ;;
      riscv32-virt) run=(qemu-system-riscv32 -M virt -bios none -cpu rv32 "${semi[@]}") ;;
      leon3) run=(qemu-system-sparc -M leon3_generic -serial stdio) ;;
    esac
    set +e
    got=$(timeout 900 "${run[@]}" -display none -monitor none -icount shift=0 \
      -kernel "$out/bare/$board-$scalar.elf" 2>&1)
    rc=$?
    set -e
    echo "$got"
    if [ "$board" = leon3 ] && [ $rc = 0 ] && ! grep -qx "EXIT 0" <<<"$got"; then rc=1; fi
    sum=$(awk '/^CHECKSUM/ { print $3 }' <<<"$got")
    want=$(tr ' ' '\n' <<<"$host_sums" | awk -F= -v s="$scalar" '$1 == s { print $2 }')
    if [ $rc = 0 ] && [ -n "$sum" ] && [ "$sum" = "$want" ]; then
      echo "OK ($t, $scalar): checksum $sum = the host C program's"
    else
      echo "FAIL ($t, $scalar): exit $rc, checksum '$sum', host '$want'"
      status=1
    fi
  done
done
# The proof's self-test, after the replays: its library (with a reachable canary) is built
# into the same target directory, replacing the proof library the replays linked.
for t in "${targets[@]}"; do
  case $t in sparc-*|aarch64-*) ;; *) continue ;; esac
  echo "-- proof self-test ($t): a reachable panic (dsr_panic_canary) must fail the link"
  build "$t" target/cross no-panic-proof,prove-panic-detection
  if link "$t" "target/cross/$t/release/libcontroller_ffi.a" "$out/$t-detect.elf" dsr_panic_canary 2>"$out/$t-detect.log"; then
    echo "FAIL ($t): the link with a deliberate panic succeeded: the proof proves nothing"
    status=1
  elif grep -q "dsr_panic_is_unreachable" "$out/$t-detect.log"; then
    echo "OK ($t): link refused: $(grep -m1 -o "undefined [a-z]*[: ]*.dsr_panic_is_unreachable" "$out/$t-detect.log")"
  else
    cat "$out/$t-detect.log"
    echo "FAIL ($t): the detection link failed for another reason"
    status=1
  fi
done
echo "more targets CI: ${SECONDS}s, status $status"
exit $status
