#!/usr/bin/env bash
# Cargo runner: qemu-run.sh <machine> <elf>. Frame files land in ./target/fw-out/ (relative to
# the working directory, which semihosting uses for relative paths).
set -euo pipefail
machine=$1; elf=$2
mkdir -p target/fw-out
exec qemu-system-arm -machine "$machine" -nographic -monitor none \
  -semihosting-config enable=on,target=native \
  -icount shift=0,align=off,sleep=off \
  -kernel "$elf"
