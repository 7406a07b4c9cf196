#!/usr/bin/env bash
# Firmware CI: builds the firmware for the Cortex-M4F (f64 in software, f32 on the FPU)
# and the Cortex-M7 with the double-precision FPU (f64 and f32), runs the no-panic link
# proof of every build and its self-test, runs the step-cost harness of every build under
# QEMU, profiles the executed instruction mix with a TCG plugin, and writes
# target/stepcost/summary.json (repository root). Assumes .ci/setup-embedded.sh has run
# (Debian rustc-web, rust-web-src, lld, qemu-system-arm). Installs `defmt-print` (host
# decoder of the defmt log) if missing; the TCG plugin needs gcc (skipped without it: the
# cycle estimates are then "not evaluated").
#
# Builds: m4f-f64, m4f-f32 (QEMU mps2-an386, -cpu cortex-m4, -C target-cpu=cortex-m4),
# m7-f64, m7-f32 (QEMU mps2-an500, -cpu cortex-m7, -C target-cpu=cortex-m7
# -C target-feature=+fp64,+fp-armv8d16: FPv5-D16, hardware doubles; target dir target/m7).
#
# No-panic proof: `--features no-panic-proof` makes the panic handler call an undefined
# symbol, so a binary links only if no panic path survives optimization. A failed proof
# fails CI and lists every remaining path, attributed to project source
# (tools/panic_sites.py). The self-test checks that a deliberate panic path is caught.
set -euo pipefail
cd "$(dirname "$0")/../firmware"
export RUSTC_BOOTSTRAP=1
CARGO=/usr/bin/cargo
OUT=target/ci
SUMMARY_DIR=../target/stepcost
mkdir -p "$OUT" "$SUMMARY_DIR"
SECONDS=0
status=0
BUILDS=(m4f-f64 m4f-f32 m7-f64 m7-f32)
M7_RUSTFLAGS="-C link-arg=-Tlink.x -C link-arg=-Tdefmt.x -C target-cpu=cortex-m7 -C target-feature=+fp64,+fp-armv8d16"

if ! command -v defmt-print >/dev/null; then
  echo "firmware: installing defmt-print (once per machine)"
  cargo install defmt-print --locked --version 1.2.0 --quiet
fi
size_tool=$(command -v llvm-size || command -v llvm-size-22 || command -v llvm-size-19 || echo size)

# Per build: target dir, QEMU board and core, scalar feature.
tdir() { case $1 in m7-*) echo target/m7 ;; *) echo target ;; esac; }
machine() { case $1 in m7-*) echo mps2-an500 ;; *) echo mps2-an386 ;; esac; }
cpu() { case $1 in m7-*) echo cortex-m7 ;; *) echo cortex-m4 ;; esac; }
scalar_feature() { case $1 in *-f32) echo f32 ;; *) echo "" ;; esac; }
elf() { echo "$(tdir "$1")/thumbv7em-none-eabihf/release/$2"; }

build() { # build BUILD FEATURES [cargo args...]
  local b=$1 features=$2
  shift 2
  local args=(build --release --quiet --target-dir "$(tdir "$b")" ${features:+--features "$features"} "$@")
  case $b in
    m7-*) RUSTFLAGS="$M7_RUSTFLAGS" $CARGO "${args[@]}" ;;
    *) env -u RUSTFLAGS $CARGO "${args[@]}" ;;
  esac
}
features_with() { # features_with BUILD EXTRA
  local f
  f=$(scalar_feature "$1")
  echo "${f:+$f,}$2"
}

# --- 1. Builds ------------------------------------------------------------------------
for b in "${BUILDS[@]}"; do
  echo "== build ($b)"
  build "$b" "$(scalar_feature "$b")"
  for bin in firmware stepcost; do
    cp "$(elf "$b" "$bin")" "$OUT/$bin-$b.elf"
  done
done
echo "== memory (bytes; text = flash incl. read-only data; data+bss = static RAM; stack separate)"
"$size_tool" -A "$OUT/firmware-m4f-f64.elf" | awk 'NR==1 || /^\.(vector_table|text|rodata|data|bss|uninit)/'
"$size_tool" "$OUT"/firmware-*.elf "$OUT"/stepcost-*.elf | tee "$OUT/size.txt"

# --- 2. No-panic link proof on the flight binary and the harness, every build -----------
proof_sites() { # proof_sites FEATURES: links the proof build with undefined symbols as warnings
  local features=$1
  env -u RUSTFLAGS $CARGO rustc --release --quiet --bin firmware --features "$features" -- \
    -C link-arg=--warn-unresolved-symbols 2>/dev/null
  python3 tools/panic_sites.py target/thumbv7em-none-eabihf/release/firmware "${@:2}"
}
for b in "${BUILDS[@]}"; do
  features=$(features_with "$b" no-panic-proof)
  echo "== no-panic proof ($b): link the flight binary with an undefined panic handler"
  if build "$b" "$features" --bin firmware 2>"$OUT/proof-$b.log"; then
    echo "PROVEN ($b): the flight binary links: no reachable panic path"
  else
    grep -m1 -o "undefined symbol: firmware_panic_is_unreachable" "$OUT/proof-$b.log" ||
      { cat "$OUT/proof-$b.log"; echo "FAIL: proof build broke for another reason"; exit 1; }
    echo "NOT PROVEN ($b): panic paths remain; each, attributed to project source:"
    case $b in m4f-*) proof_sites "$features" | sort | uniq -c || true ;; esac
    status=1
  fi
  # The harness binary (Controller::step over every category, the closure solver, logger,
  # clock, stack painting) has no panic path left: its proof must link, strictly.
  echo "== no-panic proof ($b), stepcost (controller step + harness): must link"
  if build "$b" "$features" --bin stepcost 2>"$OUT/proof-stepcost-$b.log"; then
    echo "PROVEN ($b): stepcost links: Controller::step has no reachable panic path"
  else
    grep "undefined symbol" "$OUT/proof-stepcost-$b.log" || cat "$OUT/proof-stepcost-$b.log"
    echo "FAIL: a panic path is reachable from Controller::step or the harness ($b)"
    status=1
  fi
done

# --- 3. The proof's self-test: a deliberate panic path must fail the link ---------------
echo "== proof self-test: prove-panic-detection must FAIL to link"
if build m4f-f64 no-panic-proof,prove-panic-detection --bin firmware 2>"$OUT/detect.log"; then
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
for b in "${BUILDS[@]}"; do
  echo "== step-cost harness ($b) under QEMU $(machine "$b") -cpu $(cpu "$b")"
  if QEMU_MACHINE=$(machine "$b") QEMU_CPU=$(cpu "$b") timeout 600 \
    ./qemu-run.sh "$OUT/stepcost-$b.elf" >"$OUT/stepcost-$b.txt" 2>&1; then
    grep "STEPCOST" "$OUT/stepcost-$b.txt"
  else
    cat "$OUT/stepcost-$b.txt"
    echo "FAIL: the step-cost harness ($b) failed or timed out"
    status=1
  fi
done

# --- 5. Executed instruction mix (TCG plugin) and the cycle estimate --------------------
plugin=$OUT/libinsnprofile.so
if command -v gcc >/dev/null &&
  gcc -O2 -shared -fPIC -fvisibility=hidden -Wall -Wextra -Werror \
    -o "$plugin" tools/insn-profile/plugin.c; then
  # The builds that can fly 1 ms. m4f-f64 (software double) is left out: its worst step
  # needs more instructions (548k) than 1 ms has cycles at 168 MHz (CPI >= 1), so a cycle
  # estimate changes no verdict, and its profile run executes 5.9 G instructions under
  # the plugin. Its instructions and stack are still measured above.
  for b in m4f-f32 m7-f64 m7-f32; do
    e=$OUT/stepcost-$b.elf
    sym() { llvm-nm "$e" | awk -v s="$1" '$3 == s {print $1}'; }
    begin=$(sym stepcost_profile_begin)
    begin_pd=$(sym stepcost_profile_begin_pd)
    end=$(sym stepcost_profile_end)
    echo "== instruction profile ($b): executed instructions of Controller::step by class and function"
    # One run, two tables: PPC steps (begin) and PD steps (begin2); each law's cycle
    # estimate uses its own mix, the build's line both summed.
    if QEMU_MACHINE=$(machine "$b") QEMU_CPU=$(cpu "$b") \
      QEMU_PLUGIN="$plugin,out=$OUT/insn-$b-ppc.txt,out2=$OUT/insn-$b-pd.txt,begin=0x$begin,begin2=0x$begin_pd,end=0x$end" \
      timeout 900 ./qemu-run.sh "$e" >/dev/null 2>&1; then
      core=m4
      case $b in m7-*) core=m7 ;; esac
      for law in ppc pd; do
        python3 tools/profile.py "$OUT/insn-$b-$law.txt" "$e" --core $core --top 15 \
          --json "$OUT/profile-$b-$law.json" >"$OUT/profile-$b-$law.txt"
        echo "  $law: $(sed -n 2p "$OUT/profile-$b-$law.txt")"
      done
      python3 tools/profile.py "$OUT/insn-$b-ppc.txt,$OUT/insn-$b-pd.txt" "$e" --core $core \
        --top 15 --json "$OUT/profile-$b.json" | tee "$OUT/profile-$b.txt"
    else
      echo "FAIL: the profile run ($b) failed"
      status=1
    fi
  done
else
  echo "SKIPPED: no gcc to build the TCG plugin; cycle estimates not evaluated"
fi

# --- 6. Machine-readable summary ------------------------------------------------------
python3 tools/summary.py "$OUT" "$SUMMARY_DIR/summary.json" "${BUILDS[@]}" || status=1
echo "firmware CI: ${SECONDS}s, status $status"
exit $status
