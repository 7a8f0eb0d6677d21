#!/usr/bin/env bash
# Cargo runner: qemu-run.sh <machine> <elf>. Frame files land in ./target/fw-out/ (relative to
# the working directory, which semihosting uses for relative paths).
set -euo pipefail
machine=$1; elf=$2
mkdir -p target/fw-out
extra=()
# Diagnostic builds of the M0 image with more RAM (see m0/build.rs).
if [ "$machine" = microbit ] && [ -n "${FIXEL_FW_M0_RAM_KB:-}" ]; then
  extra=(-global "nrf51-soc.sram-size=$((FIXEL_FW_M0_RAM_KB * 1024))")
fi
exec qemu-system-arm -machine "$machine" "${extra[@]}" -nographic -monitor none \
  -semihosting-config enable=on,target=native \
  -icount shift=0,align=off,sleep=off \
  -kernel "$elf"
