#!/usr/bin/env bash
# Cargo runner: runs an ELF on QEMU mps2-an386 (Cortex-M4F) and decodes its defmt log.
#   QEMU_MACHINE / QEMU_CPU   other board and core, e.g. mps2-an500 / cortex-m7 (the M7
#                             build: same memory map, FPv5-D16 double-precision FPU)
#   QEMU_PLUGIN               a TCG plugin and its arguments (tools/insn-profile)
#   -icount shift=0   one guest instruction = 1 ns of virtual time (SysTick: 1 tick per 40)
#   semihosting       carries the defmt bytes (stdout) and the exit status
# UART0 goes to TCP port ${FIRMWARE_UART_PORT} when set (the PIL host connects there),
# otherwise nowhere. Decoding needs `defmt-print` (cargo install defmt-print).
set -euo pipefail
elf="$1"
shift
if [ -n "${FIRMWARE_UART_PORT:-}" ]; then
  serial=(-serial "tcp:127.0.0.1:${FIRMWARE_UART_PORT},server=on,wait=on")
else
  serial=(-serial null)
fi
set +e
plugin=()
[ -n "${QEMU_PLUGIN:-}" ] && plugin=(-plugin "$QEMU_PLUGIN")
qemu-system-arm -cpu "${QEMU_CPU:-cortex-m4}" -machine "${QEMU_MACHINE:-mps2-an386}" \
  -display none -monitor none "${plugin[@]}" \
  "${serial[@]}" -icount shift=0 -semihosting-config enable=on,target=native \
  -kernel "$elf" "$@" | defmt-print -e "$elf" --log-format "{L} {s}"
status=${PIPESTATUS[0]}
exit "$status"
