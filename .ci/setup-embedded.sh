#!/usr/bin/env bash
# Installs the bare-metal toolchain (Debian's Rust with the standard-library source, so
# that -Zbuild-std can build `core` for Cortex-M) and QEMU (qemu-system-arm: Cortex-M and
# AArch64; qemu-system-misc: RISC-V; qemu-system-sparc: LEON3); GNU ld for 32-bit SPARC (the LEON3 proof link of
# .ci/more-targets.sh: lld has no 32-bit SPARC); clang-22 for the C replay on AArch64 and
# RISC-V (.ci/more-targets.sh). Idempotent; needs root.
# See ../shared/docs/embedded-toolchain.md for why these packages.
set -euo pipefail
need=()
for pkg in rustc-web cargo-web rust-web-src lld-22 qemu-system-arm qemu-system-misc qemu-system-sparc clang-22 binutils-sparc64-linux-gnu; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "setup-embedded: need root to install: ${need[*]}" >&2
    exit 1
  fi
  apt-get update -qq
  # A machine may come with a newer qemu-utils (qemu-img from bookworm-backports, 10.x)
  # that Breaks Debian's qemu-system-common 7.2: apt then refuses the whole install. This
  # project uses no qemu-img; it takes qemu-utils at the version of the QEMU it installs.
  pin=()
  qemu=$(apt-cache policy qemu-system-arm | awk '/Candidate:/ {print $2}')
  have=$(dpkg-query -W -f='${Status} ${Version}' qemu-utils 2>/dev/null | awk '/install ok installed/ {print $4}')
  if [ -n "$have" ] && [ -n "$qemu" ] && [ "$have" != "$qemu" ]; then
    echo "setup-embedded: qemu-utils $have -> $qemu (the version of qemu-system-arm)"
    pin=(--allow-downgrades "qemu-utils=$qemu")
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" "${pin[@]}"
fi
# The host-side decoder of the firmware's defmt log.
if ! command -v defmt-print >/dev/null; then
  cargo install defmt-print --locked --version 1.2.0 --quiet
fi
/usr/bin/rustc --version
