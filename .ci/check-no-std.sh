#!/usr/bin/env bash
# Proves that `controller` (and its adapter `controller-node`, and `hil-protocol`) build as #![no_std] without `alloc`:
# they are compiled for a bare-metal Cortex-M4F target against `core` alone
# (-Zbuild-std=core), where no `std` or `alloc` exists to link by accident.
set -euo pipefail
cd "$(dirname "$0")/.."
export RUSTC_BOOTSTRAP=1 RUSTC=/usr/bin/rustc
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR_EMBEDDED:-target/embedded}"
for crate in controller controller-node hil-protocol; do
  for features in "" "--features defmt"; do
    [ "$crate" != controller ] && [ -n "$features" ] && continue
    echo "no_std build: $crate $features (thumbv7em-none-eabihf, core only)"
    /usr/bin/cargo build --release -p "$crate" $features --target thumbv7em-none-eabihf \
      -Zbuild-std=core,compiler_builtins -Zbuild-std-features=compiler-builtins-mem
  done
done
